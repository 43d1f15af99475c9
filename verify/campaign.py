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
import math
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from problem.boom import Boom, ProblemError, boom_from_dict, check_angle_deg, check_nodes
from ancf.split import check_p
from ancf.statics import check_method
from reference import beam_theory

from . import ancf_cases, paraview, second_order, solid_process, split_study
from .provenance import provenance
from .dynamic import load_dynamic, run_dynamic
from .progress import Progress, Timings
from .cache import ResultCache, case_key, code_digest
from .config import CampaignError, element_names, fraction, numbers, read_campaign_file, slug, text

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
                                    # (verify/second_order.py)
    judged_by: str
    gated_nodes: int
    tolerance: float
    reference_error_target: float
    support_target: float
    dynamic_tolerances: dict         # [acceptance] dynamic: frequency, starting, luffing_amplitude (fractions)
    dynamic: object = None          # verify.dynamic.DynamicCampaign, from the [dynamic] table
    ranks: int = 1                  # [reference] ranks: MPI ranks of each solid subprocess
    quick: bool = False
    split_study: dict | None = None  # verify.split_study settings, from the [split_study] table
    second_order: bool = False      # [static] second_order: run the second-order part (verify/second_order.py)
    elements: tuple = ("paper",)    # [static] elements: the element formulations run on every case; the
                                    # first is the one the static, second-order and dynamic rows judge
    element_row: dict | None = None  # [acceptance] element_row: the gate row of another element formulation
    paraview: bool = True           # [campaign] paraview (default on; [quick] paraview, default off): the
                                    # ParaView files of the report (verify/paraview.py)

    @property
    def element(self) -> str:
        """The element formulation the static, second-order and dynamic gate rows judge."""
        return self.elements[0]

    def cases(self):
        return [(a, m) for m in self.tip_masses for a in self.angles_deg]


def load_campaign(path, quick: bool = False) -> Campaign:
    """Read and check a campaign file; with quick=True its [quick] table overrides the rest."""
    path = Path(path)
    data = read_campaign_file(path)
    src = str(path)
    head, static = data.get("campaign", {}), dict(data.get("static", {}))
    ref, acc = dict(data.get("reference", {})), data.get("acceptance", {})
    dynamic = dict(data.get("dynamic", {}))
    if quick:
        overrides = data.get("quick", {})
        for key in ("angles_deg", "tip_masses", "node_counts"):
            static.update({key: overrides[key]} if key in overrides else {})
        for key in ("solid_levels", "nonlinear_levels", "check_support"):
            ref.update({key: overrides[key]} if key in overrides else {})
        dynamic.update({k[len("dynamic_"):]: v for k, v in overrides.items() if k.startswith("dynamic_")})
    try:
        boom = boom_from_dict(data.get("boom", {}), source=src)
    except ProblemError as err:
        raise CampaignError(str(err)) from None
    node_counts = numbers(static, "node_counts", src, int, name="[static] node_counts")
    try:
        for n in node_counts:
            check_nodes(n)
    except ProblemError as err:
        raise CampaignError(f"{src}: node_counts: {err}") from None
    angles = numbers(static, "angles_deg", src, name="[static] angles_deg")
    try:
        for a in angles:
            check_angle_deg(a, "angles_deg entry")
    except ProblemError as err:
        raise CampaignError(f"{src}: {err}") from None
    masses = numbers(static, "tip_masses", src, default=[0.0], name="[static] tip_masses")
    if any(m < 0 for m in masses):
        raise CampaignError(f"{src}: [static] tip_masses must be zero or positive (kg), got {list(masses)}")
    levels = _levels(ref, "solid_levels", src)
    from meshes.boom_mesh import LEVELS
    if "nonlinear_level" in ref:
        raise CampaignError(f"{src}: [reference] nonlinear_level is gone: nonlinear_levels = [...] lists the "
                            "levels of the nonlinear solid (Richardson-extrapolated like solid_levels), run when "
                            "[static] second_order = true")
    nonlinear_levels = _levels(ref, "nonlinear_levels", src)
    second = static.get("second_order", False)
    if not isinstance(second, bool):
        raise CampaignError(f"{src}: [static] second_order must be true or false, got {second!r}")
    for level in levels + nonlinear_levels:
        if level not in LEVELS:
            raise CampaignError(f"{src}: unknown mesh level {level!r}; levels are {', '.join(LEVELS)}")
    judged_by = ref.get("judged_by", "extrapolated")
    if judged_by != "extrapolated" and judged_by not in levels:
        raise CampaignError(f"{src}: judged_by must be 'extrapolated' or one of solid_levels, got {judged_by!r}")
    try:
        method = check_method(static.get("method", "newton"))
        p = check_p(static.get("p", 0.0))
    except ValueError as err:
        raise CampaignError(f"{src}: [static] {err}") from None
    if "split_p" in static:
        raise CampaignError(f"{src}: [static] split_p is gone: p is now the paper's splitting parameter in "
                            "[0, 1) (p = 0 the default), and method = \"split-iteration\" selects the paper's method")
    gated = acc.get("gated_nodes", max(node_counts))
    if isinstance(gated, bool) or not isinstance(gated, int) or gated not in node_counts:
        raise CampaignError(f"{src}: [acceptance] gated_nodes = {gated!r} is not among node_counts {node_counts} "
                            "(a whole number)")
    tol = fraction(acc, "tolerance", src, 0.01, "[acceptance]")
    reference_error_target = fraction(acc, "reference_error_target", src, 0.001, "[acceptance]")
    support_target = fraction(acc, "support_target", src, 0.001, "[acceptance]")
    from reference import SUPPORTS
    support, check_support = ref.get("support", "rigid-arm"), ref.get("check_support", "")
    for key, value, allowed in (("support", support, SUPPORTS), ("check_support", check_support, ("",) + SUPPORTS)):
        if not isinstance(value, str) or value not in allowed:
            raise CampaignError(f"{src}: [reference] {key} must be one of {', '.join(repr(a) for a in allowed)}, "
                                f"got {value!r}")
    paraview = (data.get("quick", {}).get("paraview", False) if quick else head.get("paraview", True))
    if not isinstance(paraview, bool):
        raise CampaignError(f"{src}: [{'quick' if quick else 'campaign'}] paraview must be true or false, "
                            f"got {paraview!r}")
    name = slug(head.get("name", path.stem), src)
    title = text(head.get("title", path.stem), src, "[campaign] title")
    dynamic_tolerances = _dynamic_tolerances(acc, src)
    ranks = _ranks(ref, src)
    elements = element_names(static, "elements", src, name="[static] elements")
    dynamic_settings = load_dynamic(dynamic, src, ranks=ranks, elements=elements)
    element_row = _element_row(acc, src, elements, node_counts, dynamic_settings)
    return Campaign(
        name=name + ("-quick" if quick else ""), title=title,
        source=src, boom=boom, angles_deg=angles, tip_masses=masses, node_counts=node_counts,
        method=method, p=p, solid_levels=levels, support=support, check_support=check_support,
        nonlinear_levels=nonlinear_levels if second else (), judged_by=judged_by, gated_nodes=gated,
        tolerance=tol, reference_error_target=reference_error_target,
        support_target=support_target, dynamic_tolerances=dynamic_tolerances,
        dynamic=dynamic_settings, ranks=ranks, quick=quick,
        split_study=_split_study_settings(data, quick, src), second_order=second, elements=elements,
        element_row=element_row, paraview=paraview)


# The dynamic gate's tolerances when [acceptance] dynamic does not set them (verify/verdict.py says how
# each is measured): the first in-plane frequency, the starting stage's max error as a fraction of the
# swing (before phase accumulates), the luffing stage's amplitude.
DYNAMIC_TOLERANCES = {"frequency": 0.005, "starting": 0.02, "luffing_amplitude": 0.02}


def _dynamic_tolerances(acc: dict, src: str) -> dict:
    table = acc.get("dynamic", {})
    if not isinstance(table, dict) or set(table) - set(DYNAMIC_TOLERANCES):
        raise CampaignError(f"{src}: [acceptance] dynamic takes {', '.join(DYNAMIC_TOLERANCES)} (fractions), "
                            f"got {table!r}")
    out = DYNAMIC_TOLERANCES | table
    for key, value in out.items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 < value < 1:
            raise CampaignError(f"{src}: [acceptance] dynamic.{key} must be a fraction in (0, 1), got {value!r}")
    return {k: float(v) for k, v in out.items()}


ELEMENT_ROW = {"element": "the element formulation it judges", "static_nodes": "N of its static criterion",
               "dynamic_nodes": "N of its dynamic criterion",
               "stages": "every stage's max error of the swing, a fraction"}


def _element_row(acc: dict, src: str, elements: tuple, node_counts: tuple, dynamic) -> dict | None:
    """[acceptance] element_row = { element, static_nodes, dynamic_nodes, stages }: the gate row of an
    element formulation beside the judged one (verify/verdict.py element_verdict), checked."""
    row = acc.get("element_row")
    if row is None:
        return None
    where = f"{src}: [acceptance] element_row"
    if not isinstance(row, dict) or set(row) != set(ELEMENT_ROW):
        raise CampaignError(f"{where} takes exactly " + ", ".join(f"{k} ({v})" for k, v in ELEMENT_ROW.items())
                            + f"; got {row!r}")
    if row["element"] not in elements[1:]:
        raise CampaignError(f"{where}: element = {row['element']!r} is not among the other elements of "
                            f"[static] elements {list(elements[1:])}")
    if row["static_nodes"] not in node_counts or isinstance(row["static_nodes"], bool):
        raise CampaignError(f"{where}: static_nodes = {row['static_nodes']!r} is not among node_counts {node_counts}")
    nodes = row["dynamic_nodes"]
    if dynamic is not None and (isinstance(nodes, bool) or nodes not in dynamic.node_counts
                                or row["element"] not in dynamic.elements):
        raise CampaignError(f"{where}: dynamic_nodes = {nodes!r} and element {row['element']!r} must be among "
                            f"[dynamic] node_counts {dynamic.node_counts} and elements {dynamic.elements}")
    stages = row["stages"]
    if isinstance(stages, bool) or not isinstance(stages, (int, float)) or not 0 < stages < 1:
        raise CampaignError(f"{where}: stages must be a fraction in (0, 1), got {stages!r}")
    return {"element": row["element"], "static_nodes": int(row["static_nodes"]),
            "dynamic_nodes": int(row["dynamic_nodes"]), "stages": float(stages)}


def _split_study_settings(data: dict, quick: bool, src: str) -> dict | None:
    """[split_study], with [quick]'s split_study_* keys over it in a quick run; None without the table."""
    if "split_study" not in data:
        return None
    table = dict(data["split_study"])
    if quick:
        table.update({k[len("split_study_"):]: v for k, v in data.get("quick", {}).items()
                      if k.startswith("split_study_")})
    return split_study.load_study(table, src)


def _levels(ref: dict, key: str, src: str) -> tuple:
    value = ref.get(key, [])
    if not isinstance(value, list) or any(not isinstance(v, str) for v in value) or len(set(value)) < len(value):
        raise CampaignError(f"{src}: [reference] {key} must be a list of mesh level names without repeats, "
                            f"got {value!r}")
    return tuple(value)


def _ranks(ref: dict, src: str) -> int:
    ranks = ref.get("ranks", 1)
    if isinstance(ranks, bool) or not isinstance(ranks, int) or not 1 <= ranks <= 64:
        raise CampaignError(f"{src}: [reference] ranks must be a whole number of MPI ranks from 1 to 64 "
                            f"(each solid subprocess runs under mpirun -n ranks), got {ranks!r}")
    return ranks


class Runner:
    """Runs units of work through the cache, with progress lines and their times (thread-safe: the
    solid's subprocesses run in a thread beside the ANCF runs)."""

    def __init__(self, cache: ResultCache, force: bool, progress):
        self.cache, self.force = cache, force
        self.steps, self.reused = 0, 0
        self._lock = threading.Lock()
        # lines, and the running steps' elapsed time and estimate (a bar on a terminal): verify/progress.py
        self.tracker = Progress(progress, timings=Timings(Path(cache.directory) / "timings.json"))

    def progress(self, text: str) -> None:
        self.tracker.line(text)

    def __call__(self, label: str, kind: str, inputs: dict, code: str, compute):
        key = case_key(kind, inputs, code)
        solid_process.check_not_stopping()
        with self._lock:
            self.steps += 1
            step = self.steps
        record, state = (None, "forced") if self.force else self.cache.load(key)
        if record is None:
            with self.cache.lock(key):         # another campaign on this cache may be computing it
                if not self.force:
                    record, state = self.cache.load(key)
                if record is None:
                    return self._compute(step, label, kind, key, state, compute)
        with self._lock:
            self.reused += 1
        self.progress(f"[{step:3d}] {label}: cached")
        return record

    def _compute(self, step, label, kind, key, state, compute):
        if state == "damaged":
            self.progress(f"[{step:3d}] {label}: the cached record {key}.json is damaged; recomputed ...")
        else:
            self.progress(f"[{step:3d}] {label} ...")
        t0 = time.perf_counter()
        token = self.tracker.start(label, kind)
        try:
            record = compute()
        except BaseException:
            self.tracker.finish(token, record_time=False)
            raise
        self.tracker.finish(token)
        record["seconds"] = record.get("seconds", time.perf_counter() - t0)
        record = self.cache.put(key, record)
        self.progress(f"      [{step:3d}] done in {time.perf_counter() - t0:.1f} s")
        return record




def _solid_side(c: Campaign, runner, boom_inputs: dict, solid_code: str) -> dict:
    """The static solid's units, each a subprocess, one after another: the levels, their ParaView
    fields, the second support realization and the second-order part (whose nonlinear solid is most
    of it). run_campaign runs this beside the ANCF side, on the other core."""
    solid_levels = {}
    for level in c.solid_levels:
        inputs = {"boom": boom_inputs, "level": level, "support": c.support}
        solid_levels[level] = runner(f"solid {level} ({c.support})", "solid-units", inputs, solid_code,
                                     lambda: solid_process.static_units(c.boom, level, c.support, c.ranks))
    fields = paraview.collect(c, runner) if c.paraview else None     # the ParaView files' data
    support_check = None
    if c.check_support and c.solid_levels:
        level = "paper" if "paper" in c.solid_levels else c.solid_levels[-1]
        inputs = {"boom": boom_inputs, "level": level, "support": c.check_support}
        support_check = runner(f"solid {level} ({c.check_support})", "solid-units", inputs, solid_code,
                               lambda: solid_process.static_units(c.boom, level, c.check_support, c.ranks))
    second = (second_order.run(c, runner, boom_inputs, code_digest) if c.second_order else None)
    return {"solid_levels": solid_levels, "paraview": fields, "support_check": support_check,
            "second_order": second}


def run_campaign(c: Campaign, force: bool = False, progress=print, cache: ResultCache | None = None) -> dict:
    """All results of a campaign as plain data (JSON-ready); see verify/report.py for their use.

    The static solid's subprocesses (`_solid_side`) run in a thread beside the ANCF runs, the 3D
    picture and the dynamic part (which runs its modal solid beside its own ANCF runs)."""
    runner = Runner(cache or ResultCache(), force, progress)
    boom_inputs = dataclasses.asdict(c.boom)
    ancf_code, solid_code = code_digest(*ancf_cases.CODE), code_digest(*solid_process.STATIC_CODE)
    started = time.time()

    ancf = []
    for element in c.elements:
        for m in c.tip_masses:
            for n in c.node_counts:
                for a in c.angles_deg:
                    inputs = {"boom": boom_inputs, "tip_mass": m, "n_nodes": n, "angle_deg": a, "p": c.p,
                              "method": c.method, "element": element}
                    ancf.append(runner(f"ANCF N={n:3d} phi={a:4.1f} deg m={m:g} kg {element}", "ancf-static",
                                       inputs, ancf_code,
                                       lambda: ancf_cases.static_case(c.boom.with_(tip_mass=m), n, a, c.method,
                                                                      c.p, element)))
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool, solid_process.stop_all_on_error():
            solid_future = pool.submit(_solid_side, c, runner, boom_inputs, solid_code)
            ancf_side = _ancf_side(c, runner, boom_inputs, progress)
            solid = solid_future.result()
    finally:
        solid_process.STOPPING.clear()          # every thread has ended: a later campaign may run
    results = {"campaign": {k: v for k, v in dataclasses.asdict(c).items() if k not in ("boom", "dynamic")}
               | {"boom": boom_inputs}, "ancf": ancf, **solid, **ancf_side,
               "code": {"ancf": ancf_code, "solid": solid_code},
               "run": {"started": started, "wall_seconds": time.time() - started, "steps": runner.steps,
                       "reused": runner.reused, "peak_memory_bytes": _peak_memory()}}
    results["provenance"] = provenance(results)
    return results


def _ancf_side(c: Campaign, runner, boom_inputs: dict, progress) -> dict:
    """Beam theory, the 3D picture, the dynamic part and the split-iteration study (run_campaign)."""
    beam = [{"angle_deg": a, "tip_mass": m,
             "euler_bernoulli": beam_theory.tip_deflection(c.boom.with_(tip_mass=m), math.radians(a)),
             "timoshenko": beam_theory.tip_deflection(c.boom.with_(tip_mass=m), math.radians(a), "timoshenko"),
             "timoshenko_ancf": beam_theory.tip_deflection(c.boom.with_(tip_mass=m), math.radians(a),
                                                           "timoshenko", nu=0.0, shear_coefficient=1.0)}
            for a, m in c.cases()]
    render = None
    if c.solid_levels:
        from .render import picture
        case = (max(c.angles_deg) / 2, max(c.tip_masses))
        inputs = {"boom": boom_inputs, "level": c.solid_levels[0], "case": case, "n": c.gated_nodes}
        try:
            render = runner(f"3D picture ({c.solid_levels[0]} level)", "render", inputs,
                            code_digest("verify.render"),
                            lambda: picture(c.boom, c.solid_levels[0], *case, n_nodes=c.gated_nodes))
        except RuntimeError as err:          # a figure is not worth the campaign: say so, go on
            progress(f"      {err}")
            render = {"error": str(err)}
    dynamic = None
    if c.dynamic:
        t_dyn = time.time()
        dynamic = run_dynamic(c.dynamic, c.boom, runner, runner.progress)
        dynamic["wall_seconds"] = time.time() - t_dyn
    study = (split_study.run_study(c.split_study, c, runner, boom_inputs,
                                   code_digest("verify.split_study"))
             if c.split_study else None)
    return {"beam_theory": beam, "render": render, "dynamic": dynamic, "split_study": study}


def _peak_memory() -> dict:
    """Peak resident memory of this process and of its largest finished subprocess (bytes)."""
    import resource
    return {"campaign_process": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
            "largest_subprocess": resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024}
