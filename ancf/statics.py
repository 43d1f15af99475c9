"""Static equilibrium of the boom at a fixed angle (eq. 37), three ways.

The equations, in fixed-frame coordinates e with Lagrange multipliers lambda:

    r(e, lambda) = K_g(phi) (e - e0(phi)) - Q_g - Q_M(e) + C_e(e)^T lambda = 0      (eq. 37)
    C(e, phi) = 0                                                                 (eqs. 30-36)

Our lambda is minus the paper's (eq. 37 writes + Pi_e lambda on the right side; the sign is ours).
K_g = P K P^T is constant at a given angle (the strain is measured in the rigid, floating frame), so
the only nonlinearities are the constraints and the moment of eq. 29.

* `static_newton` (method "newton"): Newton's method on (e, lambda) with the exact tangent
  (constraint curvature and moment stiffness included), converging quadratically to round-off. It
  runs on eq. 37 condensed onto the coordinates the constraints and the moment touch (ancf.split;
  exact, no approximation): K_R^R, in the floating frame, is factorized once per N for every angle
  and tip mass.
* `split_iteration`: the paper's split iteration of section 2.5 (eqs. 40-57) as printed, parameter p
  in [0, 1), p = 0 the default (ancf.split). An approximation: it does not solve eq. 37 exactly, and
  `StaticSolution.residual` and `constraint_residual` say what it leaves out.
* `partitioned_newton`: a coordinate-partitioned modified Newton of our own making: not the paper's
  split iteration (`split_iteration` is that), though it splits the coordinates by the same index
  sets of eq. 40, into the seven dependent ones e_D and the rest e_i. Each iteration (a) linearizes
  the constraints at the current iterate, which gives B = [I; -C_d^{-1} C_i] with de = B de_i,
  (b) solves B^T K_g B de_i = -B^T r, the moment stiffness and the constraint curvature left out, and
  (c) relaxes the step by its own factor `relaxation` in (0, 2), then returns to C = 0 along e_D and
  takes lambda from the e_D rows. It converges to the solution of eq. 37, linearly.
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass

import numpy as np

from . import constraints as cons
from . import geometric, split, stopping
from .assembly import BoomModel, rotate, unrotate
from problem.boom import check_angle, frame


class ConvergenceError(RuntimeError):
    """A nonlinear solve that did not reach its tolerance; the message carries the residual."""


@dataclass(frozen=True)
class StaticSolution:
    e: np.ndarray               # fixed-frame nodal coordinates at equilibrium
    multipliers: np.ndarray     # lambda of the seven constraints, N (or N m, per equation)
    phi: float                  # boom angle, rad
    tip_deflection: float       # w, m (BENCHMARK.md section 5)
    method: str
    iterations: int
    residual: float             # |r| / (|Q| + | |K| |u| |): force balance, relative
    constraint_residual: float  # max |C_k|, m or m^2
    seconds: float


class _Statics:
    """What every solve at one angle needs: e0, Q_g and the rotation R(phi), computed once.

    The unknown is the displacement u = e - e0 rather than e, so that K_g u carries no cancellation
    (|e| ~ L while |u| ~ mm): the force residual then reaches round-off of the loads.
    """

    def __init__(self, model: BoomModel, phi: float):
        self.model, self.phi = model, check_angle(phi)
        self.R = frame(self.phi)
        self.e0 = model.reference_coordinates(self.phi)
        self.Q = model.gravity_force()
        self.load_scale = max(np.linalg.norm(self.Q), abs(model.boom.bending_moment) / model.boom.length)
        self.local = cons.local_dofs(model)
        self.cons = cons.Constraints.of(model.boom)

    def stiffness_force(self, u):
        """K_g u = P K P^T u, without forming K_g."""
        return rotate(self.model.stiffness @ unrotate(u, self.R), self.R)

    def force_residual(self, u, lam):
        """r(e, lambda) of eq. 37 at e = e0 + u."""
        x = (self.e0 + u)[self.local]
        r = self.stiffness_force(u) - self.Q
        r[self.local] -= self.cons.moment_force(x) - self.cons.jacobian(x).T @ lam
        return r

    def constraints(self, u):
        return self.cons.value((self.e0 + u)[self.local], self.phi)

    def relative_residual(self, r, u):
        """|r| relative to the loads and the internal forces |K| |u| whose round-off it carries."""
        internal = _abs_stiffness(self.model) @ np.abs(unrotate(u, self.R))
        return np.linalg.norm(r) / (self.load_scale + np.linalg.norm(internal))

    def converged(self, r, c, u, tol, at_floor=False):
        """The force residual within tol and C within 1e-14 L (what the paper's boom reaches), or,
        once the iteration has stopped falling at its round-off floor, both within STUCK
        (ancf.stopping: a stiffer or more slender boom's floor is higher)."""
        force, con = self.relative_residual(r, u), np.max(np.abs(c)) / self.model.boom.length
        if force <= tol and con <= 1e-14:
            return True
        return at_floor and force <= stopping.STUCK and con <= stopping.STUCK

    def condensed(self) -> tuple:
        """The condensed eq. 37 at this angle (ancf.split) and the factorization it comes from."""
        c = stiffness_condensation(self.model)
        q = split.at_angle(c, self.R, self.e0[self.local], unrotate(self.Q, self.R), self.phi,
                           self.model.boom)
        return c, q

    def solution(self, u, lam, method, iterations, t0, tol, exact=True, at_floor=False, extra_force=None):
        """The StaticSolution at u; a method that claims to solve eq. 37 (exact) must have done so
        (at_floor: its iteration stopped at round-off, see `converged`). extra_force: a force added to
        eq. 37's residual (the second-order model's K_sigma u)."""
        r, c = self.force_residual(u, lam), self.constraints(u)
        if extra_force is not None:
            r = r + extra_force
        res, c_res = self.relative_residual(r, u), float(np.max(np.abs(c)))
        if exact and not self.converged(r, c, u, tol, at_floor):
            raise ConvergenceError(
                f"{method} did not converge at phi = {np.degrees(self.phi):.6g} deg, "
                f"N = {self.model.n_nodes} after {iterations} iterations: force residual {res:.3e} "
                f"(relative to loads and internal forces), constraint residual {c_res:.3e}; tolerance {tol:.1e}")
        e = self.e0 + u
        return StaticSolution(e=e, multipliers=lam, phi=self.phi,
                              tip_deflection=self.model.tip_deflection(e, self.phi), method=method,
                              iterations=iterations, residual=float(res), constraint_residual=c_res,
                              seconds=time.perf_counter() - t0)


_CONDENSATIONS: dict = {}
_CONDENSATIONS_LOCK = threading.Lock()    # the campaign's threads share the cache


def _key(model: BoomModel):
    return (model.boom.with_(tip_mass=0.0), model.n_nodes, model.element)


def _cached(key, make):
    """_CONDENSATIONS[key], made by make() the first time (64 kept, the oldest dropped), under the lock."""
    with _CONDENSATIONS_LOCK:
        if key not in _CONDENSATIONS:
            if len(_CONDENSATIONS) >= 64:
                _CONDENSATIONS.pop(next(iter(_CONDENSATIONS)))
            _CONDENSATIONS[key] = make()
        return _CONDENSATIONS[key]


def _abs_stiffness(model: BoomModel):
    """|K| elementwise (floating frame), for the residual's scale; once per geometry and N."""
    return _cached(("abs",) + _key(model), lambda: abs(model.stiffness))


def stiffness_condensation(model: BoomModel) -> split.Condensation:
    """K (floating frame) split by eq. 40 with K_R^R factorized: once per boom geometry and N, for
    every angle and tip mass (the tip mass changes M and Q_g, not K)."""
    return _cached(_key(model), lambda: split.condense(model.stiffness, model))


def _full_displacement(st: _Statics, c, q, u_D, X, f_X):
    """u in the fixed frame from the condensed unknowns (e_R by its row of eq. 51)."""
    u = rotate(split.displacement(c, q, u_D, f_X), st.R)
    u[split.forced_rest_dofs(st.model)] = X          # the same up to the tolerance; X is what C saw
    return u


def static_newton(model: BoomModel, phi: float, tol: float = 1e-14, max_iter: int = 25,
                  second_order: bool = False) -> StaticSolution:
    """Newton with the exact tangent on the condensed eq. 37 (ancf.split.condensed_newton), from the rigid boom;
    the solution is checked on the full eq. 37. second_order: with the geometric stiffness of the
    axial force (second_order_newton; not the paper's model)."""
    if second_order:
        return second_order_newton(model, phi, tol)
    t0 = time.perf_counter()
    st = _Statics(model, phi)
    c, q = st.condensed()
    zero7 = np.zeros(split.N_DEPENDENT)
    u_D, X, lam, f_X, it, at_floor = split.condensed_newton(q, zero7, np.zeros(4), np.zeros(cons.N_CONSTRAINTS),
                                                            max_iter)
    return st.solution(_full_displacement(st, c, q, u_D, X, f_X), lam, "newton", it, t0, tol, at_floor=at_floor)


def split_iteration(model: BoomModel, phi: float, p: float = 0.0, tol: float = 1e-13,
                    max_iter: int = 2000) -> StaticSolution:
    """The paper's split iteration (section 2.5, eqs. 51-57; ancf.split.paper_split): an approximate
    solution of eq. 37. `iterations` counts the iterations of eq. 56; `residual` and
    `constraint_residual` are those of eq. 37 and eqs. 30-36 at the result."""
    p = split.check_p(p)
    t0 = time.perf_counter()
    st = _Statics(model, phi)
    c, q = st.condensed()
    u_D, X, lam, f_X, it, settled = split.paper_split(q, p, tol, max_iter)
    if not settled:
        raise ConvergenceError(
            f"split-iteration: the fixed point of eq. 56 did not settle in {max_iter} iterations at "
            f"phi = {np.degrees(st.phi):.6g} deg, N = {model.n_nodes}, p = {p:g}; a p nearer 0 settles faster")
    u = _full_displacement(st, c, q, u_D, X, f_X)
    return st.solution(u, lam, f"split-iteration (p={p:g})", it, t0, tol, exact=False)


# Index sets of eq. 40 as positions within the local coordinates [A1 r, A1 r_y, A2 r, A2 r_y]:
# dependent N1 (ancf.split.D_LOCAL; the paper's e1, e2, e3, e9, e13, e14, e15 when A2 is node 2), and
# A1's r_y1, r_y2, the only independent coordinates in C.
_DEPENDENT = split.D_LOCAL
_COUPLED_INDEPENDENT = split.X_LOCAL[:2]


def _partitioning(st: _Statics, e):
    """Coordinate partitioning at e: dependent dofs d, independent dofs i, and
    B = [I; -C_d^{-1} C_i] with de = B de_i (first-order Taylor expansion of C = 0)."""
    model, local = st.model, st.local
    J = st.cons.jacobian(e[local])
    Cd_inv = np.linalg.inv(J[:, _DEPENDENT])
    d, coupled = local[_DEPENDENT], local[_COUPLED_INDEPENDENT]
    n = model.n_dof
    independent = np.setdiff1d(np.arange(n), d)
    coupling = -Cd_inv @ J[:, _COUPLED_INDEPENDENT]              # d e_d / d e_coupled  (7 x 2)
    coupled_columns = np.searchsorted(independent, coupled)
    rows = np.concatenate([independent, np.repeat(d, coupled.size)])
    cols = np.concatenate([np.arange(independent.size), np.tile(coupled_columns, d.size)])
    vals = np.concatenate([np.ones(independent.size), coupling.ravel()])
    import scipy.sparse as sp           # here, not at the top: Newton and the split iteration need no scipy
    B = sp.csc_matrix((vals, (rows, cols)), shape=(n, independent.size))
    return d, independent, Cd_inv, B


def check_relaxation(relaxation) -> float:
    if (isinstance(relaxation, bool) or not isinstance(relaxation, (int, float, np.floating))
            or not 0.0 < relaxation < 2.0):
        raise ValueError(f"relaxation of the partitioned Newton must be a number in (0, 2) (1 is the full "
                         f"step; it is not the paper's p), got {relaxation!r}")
    return float(relaxation)


def partitioned_newton(model: BoomModel, phi: float, relaxation: float = 1.0, tol: float = 1e-12,
                       max_iter: int = 200) -> StaticSolution:
    """Our coordinate-partitioned modified Newton (see the module doc), step relaxed by a factor in (0, 2).

    Its tolerance is looser than Newton's: lambda comes from the e_D rows, where K u cancels, so the
    force residual can stall above Newton's round-off floor."""
    import scipy.sparse.linalg as spla
    relaxation = check_relaxation(relaxation)
    t0 = time.perf_counter()
    st = _Statics(model, phi)
    K = model.stiffness_global(st.phi)
    n = model.n_dof
    u, lam = np.zeros(n), np.zeros(cons.N_CONSTRAINTS)
    stagnant, at_floor = stopping.Stagnation(), False
    for it in range(max_iter + 1):
        r = st.force_residual(u, lam)                                     # eq. 37: residual
        c = st.constraints(u)
        measure = max(st.relative_residual(r, u), np.abs(c).max() / model.boom.length)
        at_floor = stagnant(measure)
        if st.converged(r, c, u, tol, at_floor) or it == max_iter:
            break
        d, independent, Cd_inv, B = _partitioning(st, st.e0 + u)
        reduced = (B.T @ K @ B).tocsc()                                   # ours: reduced stiffness
        step = B @ (relaxation * spla.splu(reduced).solve(-(B.T @ r)))    # ours: relaxed step
        step[d] -= Cd_inv @ c                                             # back onto C = 0
        u += step
        # the multipliers from the dependent rows, C_d^T lambda = -(r without lambda)_d
        r0 = st.force_residual(u, np.zeros(cons.N_CONSTRAINTS))
        lam = -Cd_inv.T @ r0[d]
    return st.solution(u, lam, "partitioned-newton", it, t0, tol, at_floor=at_floor)


# --- Second order (ancf.geometric; not the paper's model) -------------------------------------------
FIXED_POINT_TOL = 1e-11     # the fixed point on N(x) and K_sigma u stops at this relative change of u
MAX_PASSES = 60
ANDERSON_DEPTH = 3          # passes remembered by the acceleration of the fixed point (`_anderson`)


def second_order_newton(model: BoomModel, phi: float, tol: float = 1e-14, deformed: bool = True,
                        fixed_point_tol: float = FIXED_POINT_TOL, max_passes: int = MAX_PASSES) -> StaticSolution:
    """Second-order statics, (K + K_sigma(N)) u = loads with eq. 37's constraints and moment, N(x) from
    the solution itself (ancf.geometric, docs/geometric_stiffness.md), on the linear model's one condensation of K:

        u_(k+1) = Newton on eq. 37 with the loads Q_g - K_sigma(N_k) u_k,   N_k = N(x) of (u_k, lambda_k),

    from u_0 = 0 (so that the first pass is the linear solution), until max |u_(k+1) - u_k| <=
    fixed_point_tol max |u_(k+1)|. It contracts by about the ratio of the axial force to the buckling
    load each pass, faster with Anderson's acceleration (`_anderson`); each pass is one
    back-substitution and one Newton step on the 18 condensed unknowns. deformed=False keeps the rigid
    tangent e_x(phi) in N (as the dynamics does).
    `iterations` counts the passes; the result is checked on eq. 37 with K + K_sigma."""
    t0 = time.perf_counter()
    st = _Statics(model, phi)
    c, q = st.condensed()                       # the linear model's condensation, once per N
    Q_bar = unrotate(st.Q, st.R)
    u_D, X, lam = np.zeros(split.N_DEPENDENT), np.zeros(4), np.zeros(cons.N_CONSTRAINTS)
    u = np.zeros(model.n_dof)
    N = np.zeros_like(geometric.gauss_points(model))
    outputs, residuals = [], []
    for passes in range(1, max_passes + 1):
        q = split.with_load(c, q, Q_bar - geometric.sigma_force(model, N, unrotate(u, st.R)))
        # one Newton step per pass: the constraints' small curvature converges within the fixed point
        u_D, X, lam, f_X, _, _ = split.condensed_newton(q, u_D, X, lam, 1)
        g = _full_displacement(st, c, q, u_D, X, f_X)
        change = stopping.relative(g - u, g)
        settled = change <= fixed_point_tol
        u = g if settled else _anderson(outputs, residuals, g, g - u)
        N = geometric.axial_force(model, st.e0 + u, lam, st.phi, deformed)
        if settled:
            break
    else:
        raise ConvergenceError(
            f"second-order statics: the fixed point on K_sigma did not settle in {max_passes} passes at "
            f"phi = {np.degrees(st.phi):.6g} deg, N = {model.n_nodes} (last change {change:.1e}); the axial "
            "force may be near the buckling load")
    # checked on eq. 37 with K + K_sigma(N), N of the solution
    return st.solution(u, lam, "newton (second order)", passes, t0, 1e3 * max(tol, fixed_point_tol),
                       extra_force=geometric.sigma_force(model, N, u))


def _anderson(outputs: list, residuals: list, g: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Anderson's acceleration of the fixed point u = G(u) (ours, depth ANDERSON_DEPTH): with the
    outputs g_i = G(u_i) and residuals f_i = g_i - u_i of the last passes, the next u is
    g - dG gamma, gamma the least-squares fit of f by the differences dF. The histories are updated."""
    outputs.append(g)
    residuals.append(f)
    del outputs[:-ANDERSON_DEPTH - 1], residuals[:-ANDERSON_DEPTH - 1]
    if len(outputs) < 2:
        return g
    dF = np.diff(np.array(residuals), axis=0).T
    dG = np.diff(np.array(outputs), axis=0).T
    gamma = np.linalg.lstsq(dF, f, rcond=None)[0]
    return g - dG @ gamma


METHODS = {"newton": static_newton, "split-iteration": split_iteration, "partitioned-newton": partitioned_newton}


def check_method(method) -> str:
    if not isinstance(method, str) or method not in METHODS:
        raise ValueError(f"unknown static method {method!r}; choose one of {', '.join(METHODS)} "
                         "(split-iteration is the paper's method of section 2.5)")
    return method



# --- validity: the small-deformation model's range -------------------------------------------------
# The paper's model is small-deformation: the strain of eqs. 14-16 is linear in the floating frame and
# the loads act on the undeformed boom. What that leaves out grows with the deformation and with the
# axial load; each measure below is bounded where its share of the linear model's error reaches
TARGET_ERROR = 0.05             # five times the benchmark's 1 % criterion: an error of a linear answer we
                                # still call a prediction; the paper's boom lies within it
MAX_SECTION_ROTATION = float(np.sqrt(2.0 * TARGET_ERROR))   # rad: theta^2 / 2 = TARGET_ERROR
TIP_SLOPE_PER_W_OVER_L = 1.5    # theta_tip / (w / L) of a cantilever under a tip load (P L^2/2EI, P L^3/3EI)
MAX_W_OVER_LENGTH = MAX_SECTION_ROTATION / TIP_SLOPE_PER_W_OVER_L
MAX_AXIAL_RATIO = TARGET_ERROR / (1.0 + TARGET_ERROR)        # n / (1 - n) = TARGET_ERROR
# (For the paper's boom at 60 deg the axial ratio predicts 1.1 % (0 kg) and 1.4 % (50 kg) against the
# 1.3 % and 1.7 % by which the total-Lagrangian solid moves w in the campaign: the right size, a little
# low, because the span A1-A2 is compressed too.)


def section_rotations(model: BoomModel, e: np.ndarray, phi: float) -> np.ndarray:
    """The rotation of every node's section about r3 against the rigid boom (rad): the angle of r_y
    from e_y(phi) (eq. 27 at every node)."""
    r_y = unrotate(e, frame(phi)).reshape(model.n_nodes, 4, 3)[:, 2]   # r_y in the floating frame
    return np.arctan2(-r_y[:, 0], r_y[:, 1])


def axial_load_ratio(boom, phi: float) -> float:
    """n = P / P_cr of the overhang A2-tip as a cantilever fixed at A2 under the compressive part of its
    weight and the tip mass's along the boom (0 when they pull, phi < 0): Dunkerley's sum of
    m g sin(phi) / (pi^2 EI / (4 c^2)) and rho A g sin(phi) c / (7.837 EI / c^2) (Greenhill's column
    under its own weight), c the overhang. The deflection under an axial load grows as 1 / (1 - n)."""
    EI, c = boom.youngs_modulus * boom.second_moment, boom.overhang
    axial = boom.gravity * max(np.sin(phi), 0.0)
    return float(axial * (boom.tip_mass / (np.pi ** 2 * EI / (4 * c * c))
                          + boom.density * boom.area * c / (7.837 * EI / (c * c))))


# Far beyond the small-deformation model: where the same two estimates of its error (below) reach 100 %
# instead of TARGET_ERROR. A campaign refuses such a boom before any work (verify/campaign.py check_range).
REFUSED_ERROR = 1.0


def linear_error_estimate(boom, phi: float, w: float) -> tuple[float, str]:
    """(estimate, what) of the small-deformation model's relative error at a tip deflection w (from any
    linear model: beam theory before any work) at angle phi: the larger of the tip section's rotation
    (TIP_SLOPE_PER_W_OVER_L |w| / L)^2 / 2 and the axial load's n / (1 - n) (`axial_load_ratio`; infinite
    at or past buckling), the measures of `small_deformation_warning`; `what` names the figure."""
    ratio, n = abs(w) / boom.length, axial_load_ratio(boom, phi)
    rotation = TIP_SLOPE_PER_W_OVER_L * ratio
    by_rotation = rotation ** 2 / 2
    by_axial = n / (1.0 - n) if n < 1.0 else math.inf
    figures = f"|w| / L = {ratio:.3g}, tip rotation about {rotation:.3g} rad, axial load {n:.3g} of buckling"
    return max(by_rotation, by_axial), figures


def small_deformation_warning(model: BoomModel, e: np.ndarray, phi: float) -> str | None:
    """None if the static solution e at phi lies where the small-deformation model holds, else a
    plain-language warning. Three measures, each bounded where its share of the linear model's error
    reaches TARGET_ERROR:

    * the largest section rotation theta: small-rotation kinematics drop terms of relative size
      theta^2 / 2 against the ones kept (cos theta = 1 - theta^2 / 2 + ...);
    * |w| / L, the same bound carried to the tip through a cantilever's tip slope (1.5 |w| / L); it
      catches a deflection that the nodes' rotations miss between them;
    * the axial load ratio n (`axial_load_ratio`): the load along the deflected boom (P-delta), which
      the linear model leaves out, moves w by about n / (1 - n); it grows as the boom steepens.
    """
    boom = model.boom
    w = model.tip_deflection(e, phi)
    ratio, n = abs(w) / boom.length, axial_load_ratio(boom, phi)
    rotation = float(np.abs(section_rotations(model, e, phi)).max())
    if ratio <= MAX_W_OVER_LENGTH and rotation <= MAX_SECTION_ROTATION and n <= MAX_AXIAL_RATIO:
        return None
    return (f"w = {w:.3g} m on a {boom.length:g} m boom (|w| / L = {ratio:.2g}, largest section rotation "
            f"{rotation:.2g} rad, axial load {n:.2g} of the buckling load) is beyond the small-deformation "
            f"model (the paper's), which holds to {100 * TARGET_ERROR:g} % only for "
            f"|w| / L <= {MAX_W_OVER_LENGTH:.2g}, "
            f"rotations <= {MAX_SECTION_ROTATION:.2g} rad and axial loads <= {MAX_AXIAL_RATIO:.2g} of buckling: "
            "this w is not a prediction; stiffen the boom or use a nonlinear model")
