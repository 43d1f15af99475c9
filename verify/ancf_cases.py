"""The ANCF-FFR side of the campaign: the records of its static cases and of its luffing runs.

Static: w_newton is exact Newton, w_split the paper's split iteration of section 2.5 (an
approximation; its p is the paper's), w_partitioned our coordinate-partitioned Newton; w_ancf is the
campaign's chosen method, the one the reference judges.

Dynamic: w(t) and phi(t) of ancf.dynamics.simulate every RECORD_EVERY-th time level, the first
natural frequencies at phi = 0 (`sparse_modes`), and for the runs that `keeps_shape` the nodes'
deflections every SHAPE_EVERY-th level (the report's animation and the ParaView time series; read
back with `shape_of`). The dynamic campaign and the ANCF convergence study share these records
(`dynamic_unit`: one kind, one set of inputs), so a run both need is run once.
"""
from __future__ import annotations

import base64
import math
import time

import numpy as np

from ancf import dynamics, modes

from problem import luffing
from ancf.assembly import DEFAULT_ELEMENT, assemble, node_dofs
from problem.boom import Boom, boom_record
from ancf.split import check_p
from ancf.statics import check_method, partitioned_newton, small_deformation_warning, split_iteration, static_newton

from .cache import code_digest

CODE = ("verify.ancf_cases",)     # the code behind this module's records (verify.cache.code_digest)
RECORD_EVERY = 5          # store every 5th time level (5 ms at dt = 1 ms); metrics use the stored series
SHAPE_EVERY = 10          # the nodes' deflections at every 10th time level, for the runs that keep_shape


SHORT = {"newton": "newton", "split-iteration": "split", "partitioned-newton": "partitioned"}   # column prefixes
ALL_METHODS = tuple(SHORT)


def case_record(model, angle_deg: float, method: str = "newton", p: float = 0.0,
                assembly_seconds: float = 0.0, methods=ALL_METHODS) -> dict:
    """One (N, angle, mass) case of an assembled model by `methods` (the campaign's: all three; the
    method judged among them): w by each, the differences from exact Newton where it ran, iterations,
    residuals, times. constraint_residual is the exact methods' largest, split_constraint_residual
    the split iteration's."""
    phi = math.radians(angle_deg)
    solvers = {"newton": lambda: static_newton(model, phi), "split-iteration": lambda: split_iteration(model, phi, p=p),
               "partitioned-newton": lambda: partitioned_newton(model, phi)}
    runs = {name: solvers[name]() for name in ALL_METHODS if name in methods or name == method}
    chosen, newton = runs[method], runs.get("newton")
    record = {
        "n_nodes": model.n_nodes, "angle_deg": angle_deg, "tip_mass": model.boom.tip_mass,
        "element": model.element, "method": method, "p": p, "w_ancf": chosen.tip_deflection,
        "w_over_length": abs(chosen.tip_deflection) / model.boom.length,
        "small_deformation_warning": small_deformation_warning(model, chosen.e, phi),
    }
    for name, run in runs.items():
        record[f"w_{SHORT[name]}"] = run.tip_deflection
        if newton is not None and name != "newton":
            record[f"{SHORT[name]}_minus_newton"] = run.tip_deflection - newton.tip_deflection
    for field in ("iterations", "residual"):
        record |= {f"{SHORT[name]}_{field}": getattr(run, field) for name, run in runs.items()}
    exact = [run.constraint_residual for name, run in runs.items() if name != "split-iteration"]
    if exact:
        record["constraint_residual"] = max(exact)
    if "split-iteration" in runs:
        record["split_constraint_residual"] = runs["split-iteration"].constraint_residual
    record["assembly_seconds"] = assembly_seconds
    record |= {f"{SHORT[name]}_seconds": run.seconds for name, run in runs.items()}
    return record


def static_case(boom: Boom, n_nodes: int, angle_deg: float, method: str = "newton", p: float = 0.0,
                element: str = DEFAULT_ELEMENT) -> dict:
    method, p = check_method(method), check_p(p)
    t0 = time.perf_counter()
    model = assemble(boom, n_nodes, element)
    return case_record(model, angle_deg, method, p, time.perf_counter() - t0)


# --- Dynamics --------------------------------------------------------------------------------------

def series(t, w, phi=None) -> dict:
    """A history as stored in a record: every RECORD_EVERY-th time level."""
    out = {"t": np.asarray(t)[::RECORD_EVERY].tolist(), "w": np.asarray(w)[::RECORD_EVERY].tolist()}
    if phi is not None:
        out["phi"] = np.asarray(phi)[::RECORD_EVERY].tolist()
    return out


ARPACK_SEED = 20180101          # the start vector of sparse_modes' Lanczos iteration


def sparse_modes(model, phi: float = 0.0, count: int = 4):
    """ancf.modes.natural_modes' problem (K_g x = omega^2 M x on the null space of C_e) by sparse
    shift-invert Lanczos instead of a dense eigh: at N = 400 (4800 unknowns) the dense solve costs
    most of a minute, this a fraction of a second. Returns (Hz ascending, in-plane shares). Its start vector
    is fixed (uniform in [-1, 1], as ARPACK draws its own, from a seed of its own): ARPACK's own generator
    goes on from call to call in a process, so that without it a result depended, in its last digits, on
    how many such solves the process had done before (a family's member run after another, or alone)."""
    import scipy.sparse.linalg as spla
    T = modes.constraint_null_basis(model, phi)
    K = (T.T @ model.stiffness_global(phi) @ T).tocsc()
    M = (T.T @ model.mass_matrix @ T).tocsc()
    K, M = 0.5 * (K + K.T), 0.5 * (M + M.T)
    v0 = np.random.default_rng(ARPACK_SEED).uniform(-1.0, 1.0, K.shape[0])
    omega2, z = spla.eigsh(K, k=count, M=M, sigma=0.0, which="LM", v0=v0)
    order = np.argsort(omega2)
    omega2, shapes = omega2[order], T @ z[:, order]
    r = shapes[np.concatenate([node_dofs(i) for i in range(model.n_nodes)])].reshape(-1, 3, count)
    share = np.sum(r[:, :2] ** 2, axis=(0, 1)) / np.sum(r ** 2, axis=(0, 1))
    return np.sqrt(np.maximum(omega2, 0.0)) / (2 * math.pi), share


def first_in_plane(freqs, shares) -> float | None:
    """The first frequency whose mode is mostly in the luffing plane (in-plane share > 0.5)."""
    return next((float(f) for f, share in zip(freqs, shares) if share > 0.5), None)


def first_in_plane_frequency(model, count: int = 4) -> float | None:
    """The first in-plane natural frequency (Hz) at phi = 0 (`sparse_modes`)."""
    return first_in_plane(*sparse_modes(model, 0.0, count))


def keeps_shape(n_nodes: int, dt: float, campaign) -> bool:
    """Whether a run keeps its shape: the compared N of a dynamic campaign at its own dt."""
    return n_nodes in campaign.compared_nodes and dt == campaign.dt


def dynamic_run(boom: Boom, n_nodes: int, profile: str, dt: float, t_end: float, keep_shape: bool = False,
                element: str = DEFAULT_ELEMENT) -> dict:
    """One luffing run's record: w(t), phi(t), cost, constraint residual, first natural frequencies;
    with keep_shape the nodes' deflections from the rigid boom every SHAPE_EVERY-th level ("shape")."""
    model = assemble(boom, n_nodes, element)
    prof = luffing.PROFILES[profile]
    times, deflections = [], []

    def keep(k, state):
        times.append(state.t)
        deflections.append((state.e - model.reference_coordinates(prof(state.t)[0])).reshape(-1, 12)[:, :3])
    result = dynamics.simulate(model, prof, dt=dt, t_end=t_end, observe=keep if keep_shape else None,
                               observe_every=SHAPE_EVERY)
    freqs, shares = sparse_modes(model, 0.0, count=4)
    shape = {"shape": {"t": times, "nodes": n_nodes, "deflection_float32": base64.b64encode(
        np.asarray(deflections, dtype="<f4").tobytes()).decode()}} if keep_shape else {}
    return {**series(result.t, result.tip_deflection, result.phi), "element": element,
            "seconds": result.seconds, **shape,
            "iterations_per_step": float(np.mean(result.iterations[1:])),
            "max_constraint_residual": float(np.max(result.constraint_residual)),
            "frequencies": [float(f) for f in freqs], "in_plane_fraction": [float(x) for x in shares],
            "first_in_plane_frequency": first_in_plane(freqs, shares)}


def shape_of(run: dict, boom: Boom) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, r, d) of a run's kept shape: times (s), the nodes' positions r and their deflections d from
    the rigid boom at phi(t) (m, fixed frame, hinge O at the origin; shape (times, N, 3)). The
    deflections are stored as float32 (about 1e-8 m at the paper's deflections), the rigid boom exactly."""
    shape = run["shape"]
    t = np.asarray(shape["t"], dtype=float)
    d = np.frombuffer(base64.b64decode(shape["deflection_float32"]), dtype="<f4").astype(float)
    d = d.reshape(len(t), shape["nodes"], 3)
    model = assemble(boom.with_(tip_mass=run["tip_mass"]), shape["nodes"])
    prof = luffing.PROFILES[run["profile"]]
    rigid = np.array([model.reference_coordinates(prof(tk)[0]).reshape(-1, 12)[:, :3] for tk in t])
    return t, rigid + d, d


def dynamic_unit(runner, boom: Boom, n_nodes: int, profile: str, dt: float, t_end: float,
                 keep_shape: bool = False, label: str = "", element: str = DEFAULT_ELEMENT) -> dict:
    """dynamic_run through the campaign's Runner (boom carries the tip mass), labelled."""
    inputs = {"boom": boom_record(boom), "n_nodes": n_nodes, "profile": profile, "dt": dt,
              "t_end": t_end, "every": RECORD_EVERY, "shape_every": SHAPE_EVERY if keep_shape else None,
              "element": element}
    label = label or (f"ANCF dynamics N={n_nodes:3d} dt={dt:g} s m={boom.tip_mass:g} kg {profile}"
                      + ("" if element == DEFAULT_ELEMENT else f" {element}"))
    return runner(label, "ancf-dynamic", inputs, code_digest(*CODE),
                  lambda: dynamic_run(boom, n_nodes, profile, dt, t_end, keep_shape, element))
