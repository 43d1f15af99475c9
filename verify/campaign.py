"""The verification campaign: every model on every case of a campaign file, cached and resumable.

A campaign file (verify/campaigns/*.toml) states the inputs, the reference and the tolerance. Each
unit of work (an ANCF case, a solid level's unit load cases, a nonlinear solve) is cached under
reports/cache/ by a hash of its inputs and of the source of the code that computes it, written
atomically when it finishes: a rerun reuses what is done, an interrupted run keeps what finished,
and `force` recomputes everything.
"""
from __future__ import annotations

import concurrent.futures
import time
from pathlib import Path

from . import solid_process
from problem.boom import boom_record

from .cache import ResultCache
from .config import merge_keys, read_campaign_file
from .provenance import provenance
from .runner import Runner
from .solid_process import UnitFailed
from .studies import STUDIES

DEFAULT_CAMPAIGN = Path(__file__).resolve().parent / "campaigns" / "paper.toml"


# The schema of a campaign file: every study's tables and keys (verify/config.py check_schema).
SCHEMA = merge_keys(*(study.KEYS for study in STUDIES))


class Campaign:
    """A campaign's settings: the fields its studies' `load` returned (verify/studies/), read as
    attributes (c.tolerance, c.gated_nodes, c.dynamic); read-only, `with_` gives a changed copy."""

    def __init__(self, fields: dict):
        object.__setattr__(self, "_fields", dict(fields))

    def __getattr__(self, name):
        try:
            return self.__dict__["_fields"][name]
        except KeyError:
            raise AttributeError(f"a campaign has no setting {name!r}") from None

    def __setattr__(self, name, value):
        raise AttributeError("a campaign's settings are read-only: use with_(name=value)")

    def with_(self, **changes) -> Campaign:
        unknown = set(changes) - set(self._fields)
        if unknown:
            raise AttributeError(f"a campaign has no setting {', '.join(sorted(unknown))}")
        return Campaign(self._fields | changes)

    def as_dict(self) -> dict:
        return dict(self._fields)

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
    data = read_campaign_file(path, SCHEMA)
    fields: dict = {}
    for study in STUDIES:
        fields |= study.load(data, str(path), quick, fields)
    return Campaign(fields)


def study_name(study) -> str:
    """A study's name in the verdict and the report: its module's (verify/studies/NAME.py)."""
    return study.__name__.rsplit(".", 1)[-1]


def _run_studies(studies, c: Campaign, runner, failed: list) -> dict:
    """The studies' parts of the results; a study one of whose units could not be computed (UnitFailed)
    leaves no part and a line in `failed` (its name, the unit, why), and the others go on."""
    parts: dict = {}
    for study in studies:
        try:
            parts |= study.run(c, runner)
        except UnitFailed as err:
            failed.append({"study": study_name(study), "unit": err.label, "kind": err.kind, "error": err.message})
            runner.progress(f"      study {study_name(study)} is incomplete: {err.label} could not be computed; "
                            "the campaign goes on without it")
    return parts


def run_campaign(c: Campaign, force: bool = False, progress=print, cache: ResultCache | None = None) -> dict:
    """All results of a campaign as plain data (JSON-ready); see verify/report.py for their use.

    The studies whose units are the static solid's subprocesses (SIDE "solid") run one after another in
    a thread beside the others (the ANCF runs, the 3D picture, the dynamics with its own modal solid)."""
    runner = Runner(cache or ResultCache(), force, progress)
    started = time.time()
    failed: list = []
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool, solid_process.stop_all_on_error():
            solid_side = pool.submit(_run_studies, [s for s in STUDIES if s.SIDE == "solid"], c, runner, failed)
            parts = _run_studies([s for s in STUDIES if s.SIDE == "ancf"], c, runner, failed)
            parts |= solid_side.result()
    finally:
        solid_process.STOPPING.clear()          # every thread has ended: a later campaign may run
    results = {"campaign": {k: v for k, v in c.as_dict().items() if k not in ("boom", "dynamic")}
               | {"boom": boom_record(c.boom)}, **parts,
               "incomplete": sorted(failed, key=lambda f: [study_name(s) for s in STUDIES].index(f["study"])),
               "run": {"started": started, "wall_seconds": time.time() - started, "steps": runner.steps,
                       "reused": runner.reused, "peak_memory_bytes": _peak_memory(),
                       "slowest_steps": runner.slowest(10)}}
    results["provenance"] = provenance(results)
    return results


def _peak_memory() -> dict:
    """Peak resident memory of this process and of its largest finished subprocess (bytes)."""
    import resource
    return {"campaign_process": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
            "largest_subprocess": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024}
