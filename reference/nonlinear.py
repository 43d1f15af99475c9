"""The geometrically nonlinear 3D reference: total-Lagrangian St. Venant-Kirchhoff, every case of a
level on one factorization of K and one of a tangent (BENCHMARK.md sec. 6, "geometric nonlinearity
as a second reference").

The residual, for u on the admissible space of the supports and every admissible v,

    R(u; v) = int P(u) : grad v dX - l(v) = 0,    P = F S, S = lambda tr(E) I + 2 mu E, E = (F^T F - I) / 2

(reference/solid.first_piola), with the dead loads of the linear reference (reference/solid.case_load:
self-weight, the tip mass's weight, the traction of M_B on the A2 section) on the same model: the
symmetric half (reference/solid.Model, half=True; every load is in the luffing plane, so the nonlinear
solution is symmetric too) with the "rigid-arm" supports of reference/supports.py.

Newton with a frozen tangent, ours: the linear solution u_1 = K^{-1} l first (K: the linear stiffness on the
admissible space, supports.Supported, factorized once per level for every angle and tip mass: the supported
solves' MUMPS Cholesky with QAMD), then u_(k+1) = u_k + T^{-1} (-R(u_k)) with T the tangent at u_1 with the linear
stress (`tangent_ufl`), assembled and factorized once for every case (below), on the same admissible space
(Supported with the tangent's form: it is symmetric, dead loads on a hyperelastic solid). The linear K alone
would not do: a slender boom's sections turn by about w / L, whose square in E_xx is an axial strain that the
bending-free K answers with a large axial force, and the iteration with K diverges (the tangent's
axial-bending coupling, of relative size E A (w / L)^2 / (E I / L^2) here, is far from small). T at u_1
differs from the tangent at the solution by a change of about the nonlinear effect itself, so the iteration
contracts fast (the exact tangent at u_1 would not: its stress S(u_1) holds that spurious axial force). The
linear w on the same mesh, supports and load is returned beside (w_linear: the change linear -> nonlinear is
the solid's own). Stop when max |du| <= tol max |u|. Load steps: the load in `load_steps` equal increments
(each from the last state plus K^{-1} times the load increment, iterated to the tolerance); an elastic
problem with one equilibrium does not depend on them, and `check` (the step halved, the tolerance tightened
to CHECK_TOLERANCE, on the case the nonlinearity moves most: where stepping and tolerance matter most)
shows it. One step is the default:
started from the linear solution, the iteration converges on every case of the campaign, and the
check moves w far below the reference's own error (tests/test_second_order.py holds it below 1e-4 of w;
the report shows it).

Adaptive load steps, for booms of other proportions (a slender boom, a heavy tip mass, where the
nonlinearity is tens of per cent and one step is too much): a load step that does not converge, on the
shared tangent and then on its own, or blows up (non-finite values; a failure of the linear algebra on a
tangent near singular) starts again from the last converged state with half the step, down to
SMALLEST_STEP of the load; after GROW_AFTER easy steps in a row (EASY_ITERATIONS) the step is doubled
again, up to 1 / load_steps. Each step's tangent is the same as an equal step's: at the step's start, with
the stress of the linear solution at the step's load factor s, u_s = s u_1. Where the first attempt
converges, as on every case of the campaign, nothing of this happens and the iterates are those of the
equal steps, bit for bit. Where even the smallest step does not converge, the case is a finding, not an
error: a limit point at the largest load factor reached, and w there (`NonlinearSolid.solve`). Near a
buckling load (a steep boom under a heavy tip mass) the frozen-tangent iteration contracts ever more slowly
as the deflection's amplification grows, and stops within its iterations short of that load: the slender
boom of tests/test_second_order.py at 89 deg with 10 t stops at 0.066 of its load, about 0.6 of its
buckling load (about 0.107 of the load, from the amplification of w), and at 0.086 with 200 iterations a
step. At exactly 90 deg (no transverse load but M_B) it may instead converge on the straight, unstable
equilibrium past the buckling load.

What a case costs, and why one tangent serves every case: a tangent's assembly and factorization cost
many residuals and solves, so the first case's T (at its first load step) is factorized once and kept
for every later case and load step. T depends on the case through that same coupling (linear in the
case's w / L), which differs much between the campaign's cases: the plain frozen iteration on another
case's T diverges, but Anderson-accelerated (`anderson_step`, depth ANDERSON_DEPTH, on every iteration)
it converges, in several times the iterations that the case's own T needs and in less time than that
T's assembly and factorization (docs/design.md). A load step that does not reach
the tolerance in SHARED_MAX_ITERATIONS on the shared T starts again from its start on a T of its own,
re-assembled into the same matrices and factorized again in the same KSP (Supported.update: MUMPS's
analysis kept), which is then kept for the cases after it. Either way the fixed point is R(u) = 0 itself:
the tangent changes how fast the iteration gets there, not where (tests/test_second_order.py holds a case
solved on another case's T to the w of a fresh solid that solves it on its own). w_linear comes from K's
Cholesky (supports.FACTORIZATION) and agrees with an LU of K to the round-off of this slender boom's
ill-conditioned K.

The supports are those of the linear reference, and as there the arm's rotation theta is linearized
(u = theta e_z x (X - O) on the A1 face): the finite rotation moves the A1 face by theta^2 |X - O| / 2 more;
`theta` is returned per case so that this can be judged (the ANCF constraint of eq. 31 is exact).
"""
from __future__ import annotations

import math
import time
from fractions import Fraction

import numpy as np
import ufl
from mpi4py import MPI               # before dolfinx and PETSc: reference/fenicsx.py, "MPI first"
from dolfinx import fem
from petsc4py import PETSc

from meshes.boom_mesh import A1, level_cells
from problem.boom import PAPER_ANGLES_DEG, PAPER_TIP_MASSES, Boom, ProblemError
from reference import fenicsx, solid
from reference.load_cases import check_cases
from reference.supports import Supported

SUPPORT = "rigid-arm"
TOLERANCE = 1e-10          # max |du| <= TOLERANCE max |u|
CHECK_TOLERANCE = 1e-12    # the check: the tolerance tightened
MAX_ITERATIONS = 30        # on a load step's own tangent
SHARED_MAX_ITERATIONS = 40  # on the shared tangent, before a load step gets its own
ANDERSON_DEPTH = 5          # the increments Anderson's step combines
SMALLEST_STEP = 1 / 256     # adaptive load stepping: the smallest step tried, a fraction of the load
GROW_AFTER = 2              # easy steps in a row after which a halved step is doubled again:
EASY_ITERATIONS = 20        # a step that converged in at most these iterations (both tangents') is easy


def tangent_ufl(u, u_linear, model, nu):
    """T(du, v) = int [grad du S_lin + F C[dE]] : grad v dX at u (dE = sym(F^T grad du), F = I + grad u):
    the tangent of R with the second Piola stress S(u) replaced by the linear stress S_lin = C[eps(u_lin)]
    of the linear solution u_lin at the same load. This is the tangent at the solution up to the
    nonlinear change itself, while S(u_1) at the linear solution carries the spurious axial stress of
    the sections' rotation squared (module doc).
    Symmetric: the first term by S_lin's symmetry, the second is C[dE(du)] : dE(v)."""
    lam, mu = solid.lame(model.E, nu)
    du, v = ufl.TrialFunction(model.V), ufl.TestFunction(model.V)
    F = ufl.Identity(3) + ufl.grad(u)
    dE = ufl.sym(F.T * ufl.grad(du))
    hooke = lambda e: lam * ufl.tr(e) * ufl.Identity(3) + 2 * mu * e
    return ufl.inner(ufl.grad(du) * hooke(solid.epsilon(u_linear)) + F * hooke(dE), ufl.grad(v)) * model.dx


def anderson_step(x, f, history: list, comm, depth: int = ANDERSON_DEPTH):
    """The next iterate of the fixed point x = x + f(x) by Anderson's mixing (type II; not in the paper):
    with dX, dF the differences of the last depth + 1 iterates and of their increments (`history`, the
    (x, f) pairs so far, updated in place), x + f - (dX + dF) gamma, gamma the least-squares solution of
    dF gamma = f by its normal equations, summed over the ranks (owned values).

    Never raises: None when x, f or the normal equations are not finite (the iteration blew up: the
    caller gives up this load step, `NonlinearSolid.solve` halves it), and the plain step x + f where the
    least-squares solve fails (np.linalg.LinAlgError; numpy 1.24 on Debian's OpenBLAS reports LAPACK's
    illegal-value error as a SystemError instead)."""
    history.append((x, f))
    del history[:-depth - 1]
    with np.errstate(all="ignore"):
        finite = bool(np.isfinite(x).all() and np.isfinite(f).all())
        if not comm.allreduce(finite, op=MPI.LAND):
            return None
        if len(history) == 1:
            return x + f
        dX = np.column_stack([b[0] - a[0] for a, b in zip(history, history[1:])])
        dF = np.column_stack([b[1] - a[1] for a, b in zip(history, history[1:])])
        gram = comm.allreduce(dF.T @ dF, op=MPI.SUM)
        rhs = comm.allreduce(dF.T @ f, op=MPI.SUM)
        if not (np.isfinite(gram).all() and np.isfinite(rhs).all()):
            return None
        try:
            gamma = np.linalg.lstsq(gram, rhs, rcond=1e-14)[0]
        except (np.linalg.LinAlgError, ValueError, SystemError):
            return x + f
        step = x + f - (dX + dF) @ gamma
    return step if comm.allreduce(bool(np.isfinite(step).all()), op=MPI.LAND) else None


class NonlinearSolid:
    """R(u; v) compiled once and K factorized once for one (boom, level); `solve` per load, one tangent
    for every load (`tangent`; module doc); `destroy` frees both factorizations."""

    def __init__(self, boom: Boom, level: str, support: str = SUPPORT):
        self.model = solid.Model(boom, level, support)
        self.linear = solid.LinearSolid(self.model)
        self.u = fem.Function(self.model.V)
        v = ufl.TestFunction(self.model.V)
        P = solid.first_piola(self.u, self.model.E, boom.poisson_ratio)
        residual = ufl.inner(P, ufl.grad(v)) * self.model.dx - self.model.l_ufl
        self.residual_form = fem.form(residual)
        self.u_t = fem.Function(self.model.V)     # where the tangent is taken
        self.u_s = fem.Function(self.model.V)     # the linear solution at that load: its stress
        self.tangent_form = fem.form(tangent_ufl(self.u_t, self.u_s, self.model, boom.poisson_ratio))
        self.du = self.linear.supported.new_vector()
        self._tangent = None                      # one Supported for every case's tangent (`tangent`)

    def residual(self) -> PETSc.Vec:
        return fenicsx.assemble_vector(self.residual_form)

    def tangent(self) -> "Supported":
        """T (`tangent_ufl`) at u_t with the stress of u_s, factorized on the admissible space of the
        supports: the first call builds it (Cholesky, T is symmetric), every later one re-assembles it in
        the same matrices and factorizes it again in the same KSP (MUMPS's analysis kept)."""
        if self._tangent is None:
            self._tangent = Supported(self.model, self.tangent_form)
        else:
            self._tangent.update()
        return self._tangent

    def destroy(self) -> None:
        """Free the tangent's and K's factorizations."""
        if self._tangent is not None:
            self._tangent.destroy()
            self._tangent = None
        self.linear.supported.destroy()

    def iterate(self, tangent, tol: float, max_iter: int) -> tuple[int, bool]:
        """u from the current u to R(u) = 0 by u <- u + T^{-1} (-R(u)), Anderson-accelerated
        (`anderson_step`), until max |du| <= tol max |u| (du the last increment T^{-1} (-R), added);
        (the iterations, whether it got there within max_iter without blowing up: non-finite values)."""
        u = self.u
        owned = self.du.getLocalSize()
        comm = self.model.comm
        x = u.x.array[:owned].copy()
        history = []
        for it in range(1, max_iter + 1):
            R = self.residual()
            R.scale(-1.0)
            tangent.solve(R, self.du)
            R.destroy()
            f = self.du.array_r.copy()
            big_f = comm.allreduce(float(np.abs(f).max(initial=0.0)), op=MPI.MAX)
            big_x = comm.allreduce(float(np.abs(x).max(initial=0.0)), op=MPI.MAX)
            ratio = big_f / big_x if big_x > 0.0 else (0.0 if big_f == 0.0 else math.inf)  # u = 0: no load
            if not math.isfinite(ratio):
                return it, False
            with np.errstate(all="ignore"):
                x = x + f if ratio <= tol else anderson_step(x, f, history, comm)
            if x is None:                        # blown up (anderson_step)
                return it, False
            u.x.array[:owned] = x
            u.x.scatter_forward()
            if ratio <= tol:
                return it, True
        return max_iter, False

    def _attempt(self, tangent, tol: float, max_iter: int) -> tuple[int, bool]:
        """`iterate` on `tangent` (a callable that gives it: the own tangent is assembled and factorized
        here), a failure of the linear algebra on the way (a singular or indefinite tangent past a limit
        point, non-finite values: a ProblemError of Supported's solves, PETSc's or numpy's errors) counted
        as not converged: the caller halves the step."""
        try:
            with np.errstate(all="ignore"):
                return self.iterate(tangent(), tol, max_iter)
        except (ProblemError, PETSc.Error, np.linalg.LinAlgError, FloatingPointError):
            return 0, False

    def solve(self, load: solid.Load, load_steps: int = 1, tol: float = TOLERANCE) -> dict:
        """w of the nonlinear and the linear solid for one load; iterations, arm rotation theta, and
        own_tangent: the load steps that needed a tangent of their own (module doc).

        Load steps, adaptive: `load_steps` equal steps first; a step that does not converge (on the shared
        tangent, then on its own) or blows up starts again from the last converged state with half the
        step, down to SMALLEST_STEP of the load, and after GROW_AFTER easy steps in a row (converged in at
        most EASY_ITERATIONS) the step is doubled again, never above 1 / load_steps. The load factors are
        whole multiples n / D of the finest step so far (D = load_steps 2^j), and the predictor, the load
        and the tangent's linear solution u_s = (n / D) u_1 are formed as the equal steps form them: where
        every step converges at once, the iterates are those of `load_steps` equal steps, bit for bit, and
        the record has today's keys only. After a halving it also carries steps_taken (the converged
        steps), halvings and smallest_step (the smallest step tried, a fraction of the load).

        Where the smallest step does not converge either, no equilibrium was found beyond the last
        converged load factor (a limit point, or a deflection beyond the models' range): that is returned,
        not raised: converged False, w and theta None, load_factor (the largest load factor reached),
        w_at_load_factor and theta_at_load_factor there, and limit_point (the finding in words)."""
        if isinstance(load_steps, bool) or not isinstance(load_steps, int) or load_steps < 1:
            raise ProblemError(f"load_steps must be a whole number >= 1, got {load_steps!r}")
        if not 0.0 < tol < 1e-3:
            raise ProblemError(f"the Newton tolerance must lie in (0, 1e-3), got {tol!r}")
        F = self.linear.load_vector(load)
        u1 = self.linear.solve(F)
        w_linear = self.model.tip_deflection(u1)
        F.destroy()
        u_lin = u1.x.array
        D, n, k = load_steps, 0, 1                  # reached n / D of the load; the step k / D
        du1 = u_lin / D                             # K^{-1} of the load increment 1 / D (the solve is linear)
        self.u.x.array[:] = 0.0
        iterations = own_tangent = steps = halvings = in_a_row = 0
        smallest = Fraction(1, load_steps)
        smallest_step = Fraction(SMALLEST_STEP)
        while n < D:
            step = min(k, D - n)
            target = n + step                       # the load factor target / D
            self.model.set_load(load.scaled(target / D))
            converged_u = self.u.x.array.copy()
            self.u.x.array[:] += du1 if step == 1 else step * du1
            start = self.u.x.array.copy()
            shared = self._tangent is not None
            it, converged = self._attempt(lambda: self._tangent, tol, SHARED_MAX_ITERATIONS) if shared else (0, False)
            iterations += it
            step_iterations = it
            if not converged:                        # this step's own tangent, kept for the steps after it
                self.u.x.array[:] = start
                self.u_t.x.array[:] = start
                self.u_s.x.array[:] = target * du1
                own_tangent += shared
                it, converged = self._attempt(self.tangent, tol, MAX_ITERATIONS)
                iterations += it
                step_iterations += it
            if converged:
                n, steps = target, steps + 1
                in_a_row = in_a_row + 1 if step_iterations <= EASY_ITERATIONS else 0
                if halvings and in_a_row >= GROW_AFTER and 2 * k * load_steps <= D:
                    k, in_a_row = 2 * k, 0
                continue
            self.u.x.array[:] = converged_u         # back to the last converged state
            in_a_row = 0
            if Fraction(step, 2 * D) < smallest_step:
                return self._limit_point(w_linear, iterations, own_tangent, n / D, Fraction(step, D),
                                         steps, halvings)
            if step % 2 == 0:
                k = step // 2
            else:                                    # a finer unit: n / D = 2n / 2D
                D, n, k = 2 * D, 2 * n, step
                du1 = u_lin / D
            halvings += 1
            smallest = min(smallest, Fraction(k, D))
        theta = self._arm_rotation()
        out = {"w": self.model.tip_deflection(self.u), "w_linear": w_linear, "iterations": iterations,
               "own_tangent": own_tangent, "theta": theta}
        if halvings:
            out |= {"steps_taken": steps, "halvings": halvings, "smallest_step": float(smallest)}
        return out

    def _limit_point(self, w_linear, iterations, own_tangent, load_factor, step, steps, halvings) -> dict:
        """The record of a load that the smallest step could not get beyond load_factor (`solve`); u is the
        last converged state."""
        m = self.model
        smallest = f"1/{step.denominator}" if step.numerator == 1 else f"{float(step):.3g}"
        return {"w": None, "w_linear": w_linear, "iterations": iterations, "own_tangent": own_tangent,
                "theta": None, "converged": False, "load_factor": load_factor,
                "w_at_load_factor": m.tip_deflection(self.u), "theta_at_load_factor": self._arm_rotation(),
                "steps_taken": steps, "halvings": halvings, "smallest_step": float(step),
                "limit_point": f"the nonlinear solid reached {load_factor:.4g} of the load on level {m.level!r}; "
                               f"beyond it no equilibrium was found with steps down to {smallest} of the load: a "
                               "limit (buckling) load, or a deflection far beyond the range of the models, is near "
                               "(the frozen-tangent iteration stops converging on the way to either)"}

    def _arm_rotation(self) -> float:
        """theta of the arm: the A1 face's mean u_x over its mean -(y + H) (u = theta (-(y + H), x, 0))."""
        m = self.model
        y = ufl.SpatialCoordinate(m.mesh)[1]
        num = m.scalar(self.u[0] * m.ds(A1))
        den = m.scalar(-(y + m.boom.hinge_offset) * m.ds(A1))
        return num / den


def tip_deflections(boom: Boom, level: str, angles_deg=PAPER_ANGLES_DEG, tip_masses=PAPER_TIP_MASSES,
                    load_steps: int = 1, tol: float = TOLERANCE, check: bool = False) -> dict:
    """Every (angle, mass) case of one level on one factorization of K (and one of each case's tangent, in
    the same matrices); with check, the converged case of the largest change |w - w_linear| / |w_linear|
    again with the load step halved and the tolerance tightened (CHECK_TOLERANCE): its w_check (None, with
    check_load_factor and check_limit_point, if that run found a limit point). A case whose load has no
    equilibrium found (NonlinearSolid.solve: a limit point) is in the list as found, w None, the others
    as ever."""
    angles, masses = check_cases(angles_deg, tip_masses)
    level_cells(level)
    start = time.perf_counter()
    nl = NonlinearSolid(boom, level)
    set_up = time.perf_counter() - start
    cases = []
    try:
        for a in angles:
            for m in masses:
                t0 = time.perf_counter()
                case = {"angle_deg": a, "tip_mass": m, **nl.solve(solid.case_load(boom, math.radians(a), m),
                                                                  load_steps, tol)}
                case["seconds"] = time.perf_counter() - t0
                if "limit_point" in case:
                    case["limit_point"] = f"at {a:g} deg and {m:g} kg, {case['limit_point']}"
                cases.append(case)
        converged = [c for c in cases if c["w"] is not None]
        if check and converged:
            case = max(converged, key=lambda c: abs(c["w"] - c["w_linear"]) / abs(c["w_linear"]))
            t0 = time.perf_counter()
            again = nl.solve(solid.case_load(boom, math.radians(case["angle_deg"]), case["tip_mass"]),
                             2 * load_steps, min(tol, CHECK_TOLERANCE))
            case |= {"w_check": again["w"], "check_iterations": again["iterations"],
                     "check_seconds": time.perf_counter() - t0}
            if again["w"] is None:
                case |= {"check_load_factor": again["load_factor"], "check_limit_point": again["limit_point"]}
    finally:
        nl.destroy()
    return {"level": level, "support": nl.model.support, "half": nl.model.half, "dofs": nl.model.dofs,
            "ranks": MPI.COMM_WORLD.size, "mesh": nl.model.mesh_path.name, "load_steps": load_steps,
            "tol": tol, "check": check, "check_tol": min(tol, CHECK_TOLERANCE) if check else None,
            "set_up_seconds": set_up, "wall_time": time.perf_counter() - start, "cases": cases}
