"""The solver's command line (`python -m ancf`): one luffing run to a CSV of w(t), or `--benchmark`, the time
loop's wall times and the first frequencies (printed, not a test).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

from problem import luffing
from problem.boom import Boom
from problem.files import write_text_atomic

from . import api
from . import constraints as cons
from . import geometric
from .assembly import DEFAULT_ELEMENT, ELEMENTS, BoomModel, assemble
from .dynamics import DynamicResult, initial_state, newmark, restart, simulate
from .loop import METHODS, loop as _loop
from .modes import natural_modes
from .statics import ConvergenceError


def write_csv(result: DynamicResult, path) -> None:
    """w(t) as CSV, written atomically (problem/files.py)."""
    lines = [f"# ANCF-FFR, N = {result.n_nodes}, element {result.element}, profile {result.profile}, "
             f"dt = {result.dt:g} s, {result.method}",
             "t,phi,w,constraint_residual,iterations"]
    columns = (result.t, result.phi, result.tip_deflection, result.constraint_residual, result.iterations)
    lines += ["%.9g,%.12g,%.12e,%.3e,%d" % row for row in zip(*(c.tolist() for c in columns))]
    write_text_atomic(path, "\n".join(lines) + "\n")


def _loop_seconds_per_step(model: BoomModel, steps: int = 1000, repeat: int = 5, sigma=None,
                           method: str = "newton") -> tuple[float, float]:
    """The compiled loop's wall time per step (best of `repeat` runs of the paper profile's first `steps`
    steps at dt = 1 ms, by the method) and the factorization's (newmark: Cholesky of A, Z)."""
    t0 = time.perf_counter()
    nm = newmark(model, 1e-3)
    factorization = time.perf_counter() - t0
    start = restart(model, initial_state(model, luffing.PAPER, sigma is not None), luffing.PAPER, sigma)
    loop = _loop(nm, method, 1e-14, 50, sigma, 0.0)
    t = np.arange(steps + 1) * nm.dt
    phi = np.array([luffing.PAPER(tk)[0] for tk in t])
    best = math.inf
    for _ in range(repeat):
        e, v, a, lam = (np.array(x, dtype=float) for x in (start.e, start.v, start.a, start.multipliers))
        w, res, mult = np.zeros(steps + 1), np.zeros(steps + 1), np.zeros((steps + 1, cons.N_CONSTRAINTS))
        its = np.zeros(steps + 1, dtype=np.int64)
        t1 = time.perf_counter()
        loop.run(t, phi, e, v, a, lam, w, res, its, mult)
        best = min(best, time.perf_counter() - t1)
    return best / steps, factorization


def benchmark(out=sys.stdout) -> None:
    """Wall times of the time loop and the first frequencies (not a test: prints only)."""
    model = assemble(Boom(), 28)
    result = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0)
    print(f"N = 28, paper profile, 10 s at dt = 1 ms ({result.t.size - 1} steps, Newton): "
          f"{result.seconds:.3f} s wall (static start and restarts included), "
          f"{result.iterations[1:].mean():.2f} iterations/step, "
          f"max |C| = {result.constraint_residual.max():.1e}", file=out)
    swing = np.ptp(result.tip_deflection)
    for method in ("frozen-tangent", "split-iteration"):
        other = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0, method=method)
        print(f"{method:>32}: {other.seconds:.3f} s wall, {other.iterations[1:].mean():.2f} iterations/step, "
              f"max |w - w_newton| = {np.max(np.abs(other.tip_deflection - result.tip_deflection)):.1e} m "
              f"({np.max(np.abs(other.tip_deflection - result.tip_deflection)) / swing:.1e} of the swing)",
              file=out)
    second = simulate(model, luffing.PAPER, dt=1e-3, t_end=10.0, second_order=True)
    print(f"{'second order (ancf.geometric)':>32}: {second.seconds:.3f} s wall ({second.seconds / result.seconds:.2f} "
          f"x the linear run), max |w - w_linear| = "
          f"{np.max(np.abs(second.tip_deflection - result.tip_deflection)) / swing:.1e} "
          "of the swing", file=out)
    per_step = {method: _loop_seconds_per_step(model, method=method)[0] for method in METHODS}
    print("the compiled loop's time per step at N = 28 (the paper profile's first 1000 steps at dt = 1 ms, best "
          "of 5): " + ", ".join(f"{method} {1e6 * t:.1f} us" for method, t in per_step.items()), file=out)
    print("the compiled loop's time per step against N (Newton, the paper profile's first 1000 steps at "
          "dt = 1 ms, best of 5; linear, second order):", file=out)
    for n_nodes in (4, 10, 16, 22, 28, 50, 100, 200):
        m = assemble(Boom(), n_nodes)
        linear, factorization = _loop_seconds_per_step(m)
        second_order, _ = _loop_seconds_per_step(m, sigma=geometric.DynamicSigma(m))
        print(f"  N = {n_nodes:3d}: {1e6 * linear:7.1f} us/step, {1e6 * second_order:7.1f} us/step "
              f"(factorization and Z: {1e3 * factorization:.1f} ms)", file=out)
    modes = natural_modes(model, 0.0, 3)
    kinds = ["in-plane" if f > 0.5 else "out-of-plane" for f in modes.in_plane_fraction]
    print("first frequencies of the N = 28 boom at phi = 0: "
          + ", ".join(f"{f:.4f} Hz ({k})" for f, k in zip(modes.frequencies, kinds)), file=out)


def main(argv=None) -> int:
    from . import dynamics
    parser = argparse.ArgumentParser(prog="python -m ancf", description=dynamics.__doc__.splitlines()[0])
    parser.add_argument("--benchmark", action="store_true", help="print wall times and frequencies")
    parser.add_argument("--nodes", type=int, default=28)
    parser.add_argument("--tip-mass", type=float, default=0.0, help="kg")
    parser.add_argument("--profile", choices=sorted(luffing.PROFILES), default="paper")
    parser.add_argument("--dt", type=float, default=1e-3, help="s")
    parser.add_argument("--t-end", type=float, default=10.0, help="s")
    parser.add_argument("--method", choices=METHODS, default="newton",
                        help="split-iteration is the paper's method of section 2.5")
    parser.add_argument("--p", type=float, default=0.0,
                        help="the paper's splitting parameter in [0, 1) (eqs. 52-56; split-iteration only)")
    parser.add_argument("--element", default=DEFAULT_ELEMENT,
                        help=f"element formulation: {', '.join(ELEMENTS)} (paper: eq. 21 as printed)")
    parser.add_argument("--output", type=Path, help="CSV file for w(t)")
    parser.add_argument("--second-order", action="store_true",
                        help="with the geometric stiffness of the axial force (ancf.geometric; not the paper's)")
    args = parser.parse_args(argv)
    if args.benchmark:
        benchmark()
        return 0
    if args.output is None:
        parser.error("--output is required unless --benchmark is given")
    if args.output.is_dir():
        print(f"error: {args.output}: is a folder, not a file for w(t)", file=sys.stderr)
        return 3
    try:
        result = api.luffing(Boom(tip_mass=args.tip_mass), args.nodes, args.profile, args.dt, args.t_end,
                             args.element, args.method, args.p, args.second_order)
    except (ValueError, ConvergenceError) as err:      # ProblemError is a ValueError
        print(f"error: {err}", file=sys.stderr)
        return 2
    try:
        write_csv(result, args.output)
    except OSError as err:
        print(f"error: {err.filename or args.output}: {err.strerror or err} (the file system refused it)",
              file=sys.stderr)
        return 3
    print(f"{args.output}: {result.t.size} rows, {result.seconds:.2f} s, "
          f"max |C| = {result.constraint_residual.max():.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
