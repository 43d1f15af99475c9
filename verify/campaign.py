"""The verification campaign: every model on every case of a campaign file, cached and resumable.

A campaign file (verify/campaigns/*.toml) states the inputs, the reference and the tolerance. Each
unit of work (an ANCF case, a solid level's unit load cases, a nonlinear solve) is cached under
reports/cache/ by a hash of its inputs and of the source of the code that computes it, written
atomically when it finishes: a rerun reuses what is done, an interrupted run keeps what finished,
and `force` recomputes everything.
"""
from __future__ import annotations

import concurrent.futures
import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path

from problem.boom import Boom

from . import solid_process
from .cache import ResultCache, library_versions
from .config import read_campaign_file
from .provenance import provenance
from .runner import Runner
from .studies import STUDIES

DEFAULT_CAMPAIGN = Path(__file__).resolve().parent / "campaigns" / "paper.toml"


@dataclass(frozen=True)
class Campaign:
    name: str
    title: str
    source: str
    boom: Boom
    angles_deg: tuple
    tip_masses: tuple
    node_counts: tuple
    method: str                     # the static method whose w is judged (ancf.statics.METHODS)
    p: float                        # the paper's splitting parameter in [0, 1) (eqs. 52-56)
    solid_levels: tuple
    support: str
    check_support: str
    nonlinear_levels: tuple         # [reference] nonlinear_levels: the nonlinear solid's levels
                                    # (verify/studies/second_order.py)
    judged_by: str
    gated_nodes: int
    tolerance: float
    reference_error_target: float
    support_target: float
    dynamic_tolerances: dict         # [acceptance] dynamic: frequency, starting, luffing_amplitude (fractions)
    dynamic: object = None          # verify.studies.dynamics.DynamicCampaign, from the [dynamic] table
    ranks: int = 1                  # [reference] ranks: MPI ranks of each solid subprocess
    quick: bool = False
    split_study: dict | None = None  # verify.studies.split_iteration settings, from the [split_study] table
    second_order: bool = False      # [static] second_order: run the second-order part (verify/studies/second_order.py)
    elements: tuple = ("paper",)    # [static] elements: the element formulations run on every case; the
                                    # first is the one the static, second-order and dynamic rows judge
    element_row: dict | None = None  # [acceptance] element_row: the gate row of another element formulation
    paraview: bool = True           # [campaign] paraview (default on; [quick] paraview, default off): the
                                    # ParaView files of the report (verify/studies/paraview.py)

    @property
    def element(self) -> str:
        """The element formulation the static, second-order and dynamic gate rows judge."""
        return self.elements[0]

    def cases(self):
        return [(a, m) for m in self.tip_masses for a in self.angles_deg]


def load_campaign(path, quick: bool = False) -> Campaign:
    """Read and check a campaign file, each study its own tables (verify/studies/); with quick=True its
    [quick] table overrides the rest."""
    path = Path(path)
    data = read_campaign_file(path)
    fields: dict = {}
    for study in STUDIES:
        fields |= study.load(data, str(path), quick, fields)
    return Campaign(**fields)


def _run_studies(studies, c: Campaign, runner) -> dict:
    parts: dict = {}
    for study in studies:
        parts |= study.run(c, runner)
    return parts


def run_campaign(c: Campaign, force: bool = False, progress=print, cache: ResultCache | None = None) -> dict:
    """All results of a campaign as plain data (JSON-ready); see verify/report.py for their use.

    The studies whose units are the static solid's subprocesses (SIDE "solid") run one after another in
    a thread beside the others (the ANCF runs, the 3D picture, the dynamics with its own modal solid)."""
    runner = Runner(cache or ResultCache(), force, progress)
    started = time.time()
    library_versions()          # part of every key; read here, on the main thread: importing gmsh sets a signal handler
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool, solid_process.stop_all_on_error():
            solid_side = pool.submit(_run_studies, [s for s in STUDIES if s.SIDE == "solid"], c, runner)
            parts = _run_studies([s for s in STUDIES if s.SIDE == "ancf"], c, runner)
            parts |= solid_side.result()
    finally:
        solid_process.STOPPING.clear()          # every thread has ended: a later campaign may run
    results = {"campaign": {k: v for k, v in dataclasses.asdict(c).items() if k not in ("boom", "dynamic")}
               | {"boom": dataclasses.asdict(c.boom)}, **parts,
               "run": {"started": started, "wall_seconds": time.time() - started, "steps": runner.steps,
                       "reused": runner.reused, "peak_memory_bytes": _peak_memory()}}
    results["provenance"] = provenance(results)
    return results


def _peak_memory() -> dict:
    """Peak resident memory of this process and of its largest finished subprocess (bytes)."""
    import resource
    return {"campaign_process": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
            "largest_subprocess": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024}
