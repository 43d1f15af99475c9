"""The verification campaign: every model on every case of a campaign file, cached and resumable.

A campaign file (verify/campaigns/*.toml) states the inputs, the reference and the tolerance. Each
unit of work (an ANCF case, a solid level's unit load cases, a nonlinear solve) is cached under
reports/cache/ by a hash of its inputs and of the source of the code that computes it, written
atomically when it finishes: a rerun reuses what is done, an interrupted run keeps what finished,
and `force` recomputes everything.
"""
from __future__ import annotations

import concurrent.futures
import math
import resource
import time
from pathlib import Path

from ancf.statics import REFUSED_ERROR, TARGET_ERROR, linear_error_estimate
from meshes.boom_mesh import check_level_size
from problem.boom import ProblemError, boom_record
from problem.luffing import PROFILES
from reference.beam_theory import tip_deflection

from . import solid_process
from .cache import ResultCache
from .config import CampaignError, check_schema, merge_keys, read_campaign_file
from .provenance import provenance
from .runner import Runner
from .solid_process import UnitFailed
from .studies import STUDIES, study_name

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

    @property
    def launch(self) -> solid_process.Launch:
        """How its solid subprocesses start: [reference] ranks and launcher."""
        return solid_process.Launch(self.ranks, self.launcher)

    def cases(self):
        return [(a, m) for m in self.tip_masses for a in self.angles_deg]


def load_campaign(path, quick: bool = False) -> Campaign:
    """Read and check a campaign file, each study its own tables (verify/studies/); with quick=True its
    [quick] table overrides the rest. A boom whose loads lie far beyond the models' range is refused here,
    before any work (check_range)."""
    path = Path(path)
    return campaign_from_data(read_campaign_file(path, SCHEMA), str(path), quick)


def campaign_from_data(data: dict, source: str, quick: bool = False) -> Campaign:
    """A campaign from a campaign file's tables (checked against SCHEMA here too); source names them in
    messages (a file, or a member of verify/campaigns/family.toml)."""
    check_schema(data, source, SCHEMA)
    fields: dict = {}
    for study in STUDIES:
        fields |= study.load(data, source, quick, fields)
    check_sizes(fields, source)
    return Campaign(fields | {"range_notes": check_range(fields, source)})


def check_sizes(fields: dict, source: str) -> None:
    """Every solid level the campaign asks for within the cells a level may have (meshes/boom_mesh.py
    check_level_size), before any work: CampaignError naming the level and its cells."""
    dyn = fields.get("dynamic")
    levels = [*fields.get("solid_levels", ()), *fields.get("nonlinear_levels", ()), *(dyn.levels if dyn else ())]
    for level in dict.fromkeys(levels):
        try:
            check_level_size(level, fields["boom"])
        except ProblemError as err:
            raise CampaignError(f"{source}: {err}") from None


def check_range(fields: dict, source: str) -> list[str]:
    """Where the campaign's cases lie against the range of the small-deformation models (the paper's ANCF
    and the linear solid), estimated before any work from Euler-Bernoulli's tip deflection
    (reference/beam_theory.py) by ancf.statics.linear_error_estimate: CampaignError when a case lies far
    beyond it (the estimate reaches REFUSED_ERROR: no linear answer there is a prediction, and the nonlinear
    solid may find no equilibrium), else the notes of the cases past TARGET_ERROR (the report shows them)."""
    boom, dyn = fields["boom"], fields.get("dynamic")
    cases = {(a, m) for a in fields["angles_deg"] for m in fields["tip_masses"]}
    if dyn:
        top = max(math.degrees(PROFILES[p](dyn.t_end * k / 100)[0]) for p in dyn.profiles for k in range(101))
        cases |= {(a, m) for a in (0.0, top) for m in dyn.tip_masses}
    notes, worst = [], (0.0, None)
    for a, m in sorted(cases):
        phi = math.radians(a)
        w = tip_deflection(boom.with_(tip_mass=m), phi)
        estimate, figures = linear_error_estimate(boom.with_(tip_mass=m), phi, w)
        if estimate > worst[0]:
            worst = (estimate, f"phi = {a:g} deg, tip mass {m:g} kg: {figures}")
        if estimate > TARGET_ERROR:
            notes.append(f"phi = {a:g} deg, tip mass {m:g} kg: beam theory's w = {w:.4g} m ({figures}) puts the "
                         f"small-deformation models' error at about {100 * min(estimate, 9.99):.0f} %, beyond the "
                         f"{100 * TARGET_ERROR:g} % of their range")
    if worst[0] >= REFUSED_ERROR:
        raise CampaignError(
            f"{source}: the boom and its loads lie far beyond the range of the models ({worst[1]}; beam theory, "
            f"before any work): the small-deformation models' error would be {100 * REFUSED_ERROR:g} % or more, "
            "and the nonlinear solid may find no equilibrium. Lower the tip masses or the angles, or stiffen "
            "the boom ([boom] height, width, walls)")
    return notes


def _run_studies(studies, c: Campaign, runner, failed: list) -> dict:
    """The studies' parts of the results; a study one of whose units could not be computed (UnitFailed)
    leaves no part and a line in `failed` (its name, the unit, why), and the others go on."""
    parts: dict = {}
    for study in studies:
        runner.in_study(study_name(study))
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
               "incomplete": sorted(failed + runner.partial,
                                    key=lambda f: [study_name(s) for s in STUDIES].index(f["study"])),
               "run": {"started": started, "wall_seconds": time.time() - started, "steps": runner.steps,
                       "reused": runner.reused, "peak_memory_bytes": _peak_memory(),
                       "slowest_steps": runner.slowest(10)}}
    results["provenance"] = provenance(results)
    return results


def _peak_memory() -> dict:
    """Peak resident memory of this process and of its largest finished subprocess (bytes)."""
    return {"campaign_process": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
            "largest_subprocess": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024}
