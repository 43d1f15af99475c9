"""Closed-form beam theory for the luffing boom: the third, independent static reference.

BENCHMARK.md sections 1, 2, 5, 6. Euler-Bernoulli and Timoshenko beams, small deformations,
statics at a fixed boom angle phi, solved in closed form by the force method: cut the one
redundant reaction, compute the released structure's displacement by the unit-load method,
close with compatibility.

Frame and signs (the boom frame of BENCHMARK.md sec. 2): x along the neutral axis, A1 at x = 0,
A2 at x = a = |A1A2|, the tip at x = L; y along the section height (up at phi = 0); moments and
rotations counter-clockwise about +z. Displacements of the neutral axis: u along x, v along y;
theta is the rotation of the cross-section. The tip deflection is w = v(L) (negative toward the
ground).

Structure
    A1 (x = 0): the section is welded to a rigid arm A1-O of length H, perpendicular to the boom,
        hinged at O = (0, -H). A small arm rotation theta(0) moves A1 by theta(0) e_z x (A1 - O)
        = theta(0) e_z x (0, H) = (-H theta(0), 0), so v(0) = 0 and u(0) = -H theta(0).
        The hinge transmits a force (O_x, O_y) and no moment about O.
    A2 (x = a): pinned on the neutral axis, u(a) = v(a) = 0, rotation free; reaction (A2_x, A2_y).
Loads (boom frame; the gravity direction -r2 is (-sin phi, -cos phi) in it)
    q_x = -rho A g sin(phi), q_y = -rho A g cos(phi)   per unit length on 0 < x < L,
    P = -m g (sin phi, cos phi)                          the tip mass, at (L, 0),
    M_B                                                  a couple on the section x = a.

Internal forces. N, V, M are the force along x, the force along y and the moment about z that
the part beyond x exerts on the part before x. With the Timoshenko field (u - y theta, v):
    N = EA u',   M = EI theta',   V = kGA (v' - theta),
and equilibrium of a slice: N' = -q_x, V' = -q_y, M' = -V. Euler-Bernoulli is kGA -> infinity
(theta = v'), which gives EI v'''' = q_y.

Step 1, the overhang a < x < L (statically determinate; free body [x, L], s = L - x):
    N = q_x s + P_x,   V = q_y s + P_y,   M = q_y s^2/2 + P_y s.
Step 2, the span 0 < x < a. The arm carries the hinge force to A1 as the same force plus the
    couple (O - A1) x (O_x, O_y) = (0, -H) x (O_x, O_y) = H O_x. Four reactions, three equations
    of equilibrium: one redundant, X = O_x (the axial force the hinge takes). Free body [0, x]:
        N = -X - q_x x,   M = -H X + O_y x + q_y x^2/2.
    For x > a the free body also holds A2's reaction and the couple, so M(a-) = M(a+) + M_B:
        M_a := M(a-) = q_y c^2/2 + P_y c + M_B,   c = L - a (the overhang).
    Eliminating O_y with M(a-) = M_a (and M(0) = M_0 := -H X):
        O_y = (M_a + H X - q_y a^2/2) / a,
        M = M_0 (1 - x/a) + M_a x/a + q_y x (x - a)/2,
        V = -M' = (M_0 - M_a)/a - q_y (x - a/2).
Step 3, compatibility. Released structure: O on a roller sliding along x (X = 0). The cut must
    close: u_O = u(0) + H theta(0) = 0 (O moves with the arm, which turns with the section).
    Unit-load method with a unit force along +x at O on the released structure; its internal
    forces (step 2 with X = 1 and no load) are n = -1, m = -H (1 - x/a), v = -H/a on the span and
    zero on the overhang. With the integrals over (0, a)
        int (1 - x/a)^2 = a/3,  int (1 - x/a) x/a = a/6,  int (1 - x/a) x (x - a)/2 = -a^3/24,
        int (M_a/a + q_y (x - a/2)) = M_a,
    u_O = int (N n/EA + M m/EI + V v/kGA) dx = delta_0 + f X with
        f       = a/EA + H^2 a/(3 EI) + H^2/(a kGA),
        delta_0 = q_x a^2/(2 EA) - H (M_a a/6 - q_y a^3/24)/EI + H M_a/(a kGA),
    so X = -delta_0 / f.
Step 4, the deflection curve. On the span v' = theta + V/kGA and theta' = M/EI give
    v'' = M/EI - q_y/kGA with v(0) = v(a) = 0; integrating the three terms of M,
        v = [M_0 (x^2/2 - x^3/(6a) - a x/3) + M_a (x^3/(6a) - a x/6)
             + q_y x (x^3 - 2 a x^2 + a^3)/24] / EI  -  q_y x (x - a) / (2 kGA).
    The section rotation at A2, theta_a = v'(a-) - V(a-)/kGA:
        theta_a = (M_0 a/6 + M_a a/3 - q_y a^3/24)/EI + (M_a - M_0)/(a kGA).
    theta is continuous at A2 (EI theta' = M is finite); on the overhang, xi = x - a, integrate
    theta' = M/EI and v' = theta + V/kGA from A2 (v(a) = 0, theta(a) = theta_a):
        v = theta_a xi + [q_y xi^2 (6c^2 - 4c xi + xi^2)/24 + P_y xi^2 (3c - xi)/6] / EI
            + [q_y (c xi - xi^2/2) + P_y xi] / kGA,
    and at the tip (xi = c)
        w = theta_a c + (q_y c^4/8 + P_y c^3/3)/EI + (q_y c^2/2 + P_y c)/kGA.
    (The unit-load method with a unit tip force on the released structure gives the same w.)

Shear coefficient: Cowper's for a rectangle, k = 10 (1 + nu)/(12 + 11 nu) (G. R. Cowper, "The
shear coefficient in Timoshenko's beam theory", J. Appl. Mech. 33 (1966) 335-340, Table 1);
it is 5/6 at nu = 0. G = E/(2 (1 + nu)).

CLI: python -m reference.beam_theory  prints the tip deflections of the paper's cases in mm.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from problem.boom import (PAPER, PAPER_ANGLES_DEG, PAPER_TIP_MASSES, Boom, ProblemError, check_angle,
                          cowper_shear_coefficient)

THEORIES = ("euler-bernoulli", "timoshenko")


class Loads(NamedTuple):
    """The loads in the boom frame at angle phi (SI)."""
    q_x: float   # N/m, self-weight along the axis
    q_y: float   # N/m, self-weight along the height
    P_x: float   # N, tip-mass weight along the axis
    P_y: float   # N, tip-mass weight along the height
    M_B: float   # N m, couple on the section of A2, counter-clockwise


class Stiffness(NamedTuple):
    """Section stiffnesses; shear_flexibility = 1/(k G A), zero for Euler-Bernoulli."""
    EA: float
    EI: float
    shear_flexibility: float


class Reactions(NamedTuple):
    """Support forces on the structure in the boom frame, N."""
    O_x: float    # hinge O, along the boom axis (the redundant X)
    O_y: float    # hinge O, along the height
    A2_x: float   # pin A2, along the boom axis
    A2_y: float   # pin A2, along the height


def boom_loads(boom: Boom, phi: float) -> Loads:
    """Self-weight, tip-mass weight and M_B in the boom frame: gravity -g r2 is -g (sin phi, cos phi)."""
    s, c = math.sin(phi), math.cos(phi)
    weight = boom.density * boom.area * boom.gravity
    tip_weight = boom.tip_mass * boom.gravity
    return Loads(-weight * s, -weight * c, -tip_weight * s, -tip_weight * c, boom.bending_moment)


def section_stiffness(boom: Boom, theory: str, nu: float | None = None,
                      shear_coefficient: float | None = None) -> Stiffness:
    """EA, EI and 1/(kGA) of the theory; nu defaults to boom.poisson_ratio, k to Cowper's."""
    if theory not in THEORIES:
        raise ProblemError(f"theory must be one of {', '.join(THEORIES)}, got {theory!r}")
    EA, EI = boom.youngs_modulus * boom.area, boom.youngs_modulus * boom.second_moment
    if theory == "euler-bernoulli":
        return Stiffness(EA, EI, 0.0)
    nu = boom.poisson_ratio if nu is None else float(nu)
    if not -1.0 < nu < 0.5:
        raise ProblemError(f"nu must lie in (-1, 0.5), got {nu!r}")
    k = cowper_shear_coefficient(nu) if shear_coefficient is None else float(shear_coefficient)
    if not (k > 0.0 and math.isfinite(k)):
        raise ProblemError(f"shear_coefficient must be a positive number, got {shear_coefficient!r}")
    G = boom.youngs_modulus / (2.0 * (1.0 + nu))
    return Stiffness(EA, EI, 1.0 / (k * G * boom.area))


def pin_moment(loads: Loads, c: float) -> float:
    """M_a = M(a-): the overhang's moment at A2 plus the couple M_B (step 2)."""
    return loads.q_y * c ** 2 / 2.0 + loads.P_y * c + loads.M_B


def hinge_axial_force(a: float, H: float, st: Stiffness, loads: Loads, M_a: float) -> float:
    """The redundant X = O_x from compatibility u_O = delta_0 + f X = 0 (step 3)."""
    f = a / st.EA + H ** 2 * a / (3.0 * st.EI) + H ** 2 * st.shear_flexibility / a
    delta_0 = (loads.q_x * a ** 2 / (2.0 * st.EA)
               - H * (M_a * a / 6.0 - loads.q_y * a ** 3 / 24.0) / st.EI
               + H * M_a * st.shear_flexibility / a)
    return -delta_0 / f


def _solve(boom: Boom, phi: float, theory: str, nu, shear_coefficient):
    """Geometry, stiffness, loads, M_a and the redundant X of one case."""
    phi = check_angle(phi)
    st = section_stiffness(boom, theory, nu, shear_coefficient)
    loads = boom_loads(boom, phi)
    a, H = boom.pin_distance, boom.hinge_offset
    M_a = pin_moment(loads, boom.overhang)
    return a, H, st, loads, M_a, hinge_axial_force(a, H, st, loads, M_a)


def reactions(boom: Boom, phi_rad: float, theory: str = "euler-bernoulli", nu: float | None = None,
              shear_coefficient: float | None = None) -> Reactions:
    """Hinge and pin forces on the structure, boom frame (step 2 for O_y, global equilibrium for A2)."""
    a, H, st, loads, M_a, X = _solve(boom, phi_rad, theory, nu, shear_coefficient)
    L = boom.length
    O_y = (M_a + H * X - loads.q_y * a ** 2 / 2.0) / a
    return Reactions(X, O_y, -X - loads.q_x * L - loads.P_x, -O_y - loads.q_y * L - loads.P_y)


def pin_rotation(a: float, st: Stiffness, q_y: float, M_0: float, M_a: float) -> float:
    """theta_a, the section rotation at A2 (step 4)."""
    return ((M_0 * a / 6.0 + M_a * a / 3.0 - q_y * a ** 3 / 24.0) / st.EI
            + (M_a - M_0) * st.shear_flexibility / a)


def span_deflection(x, a: float, st: Stiffness, q_y: float, M_0: float, M_a: float):
    """v(x) on 0 <= x <= a (step 4)."""
    bending = (M_0 * (x ** 2 / 2.0 - x ** 3 / (6.0 * a) - a * x / 3.0)
               + M_a * (x ** 3 / (6.0 * a) - a * x / 6.0)
               + q_y * x * (x ** 3 - 2.0 * a * x ** 2 + a ** 3) / 24.0)
    return bending / st.EI - q_y * x * (x - a) * st.shear_flexibility / 2.0


def overhang_deflection(xi, c: float, st: Stiffness, q_y: float, P_y: float, theta_a: float):
    """v at xi = x - a on the overhang, 0 <= xi <= c (step 4)."""
    bending = (q_y * xi ** 2 * (6.0 * c ** 2 - 4.0 * c * xi + xi ** 2) / 24.0
               + P_y * xi ** 2 * (3.0 * c - xi) / 6.0)
    shear = q_y * (c * xi - xi ** 2 / 2.0) + P_y * xi
    return theta_a * xi + bending / st.EI + shear * st.shear_flexibility


def deflection_curve(boom: Boom, phi_rad: float, x, theory: str = "euler-bernoulli",
                     nu: float | None = None, shear_coefficient: float | None = None) -> np.ndarray:
    """v(x) in metres along local y, for boom-frame positions 0 <= x <= L."""
    x = np.asarray(x, dtype=float)
    L = boom.length
    if np.any(x < 0.0) or np.any(x > L):
        raise ProblemError(f"x must lie in [0, L] = [0, {L}] m")
    a, H, st, loads, M_a, X = _solve(boom, phi_rad, theory, nu, shear_coefficient)
    M_0 = -H * X
    theta_a = pin_rotation(a, st, loads.q_y, M_0, M_a)
    return np.where(x <= a,
                    span_deflection(np.minimum(x, a), a, st, loads.q_y, M_0, M_a),
                    overhang_deflection(np.maximum(x - a, 0.0), L - a, st, loads.q_y, loads.P_y, theta_a))


def tip_deflection(boom: Boom, phi_rad: float, theory: str = "euler-bernoulli", nu: float | None = None,
                   shear_coefficient: float | None = None) -> float:
    """w = v(L), metres, negative toward the ground (BENCHMARK.md sec. 5).

    theory: "euler-bernoulli" or "timoshenko"; for Timoshenko nu defaults to boom.poisson_ratio and
    shear_coefficient to Cowper's 10 (1 + nu)/(12 + 11 nu); both are ignored for Euler-Bernoulli.
    """
    return float(deflection_curve(boom, phi_rad, boom.length, theory, nu, shear_coefficient))


def table(boom: Boom = PAPER) -> list[tuple[float, float, float, float, float]]:
    """Rows (phi deg, m kg, w EB, w Timoshenko nu = 0.3, w Timoshenko nu = 0), w in mm."""
    rows = []
    for m in PAPER_TIP_MASSES:
        case = boom.with_(tip_mass=m)
        for deg in PAPER_ANGLES_DEG:
            phi = math.radians(deg)
            rows.append((deg, m, 1e3 * tip_deflection(case, phi),
                         1e3 * tip_deflection(case, phi, "timoshenko", nu=0.3),
                         1e3 * tip_deflection(case, phi, "timoshenko", nu=0.0)))
    return rows


def main() -> None:
    print("Beam-theory tip deflection w (mm, along local y, negative toward the ground)")
    print("Timoshenko with Cowper's k = 10(1+nu)/(12+11nu): 0.8497 at nu = 0.3, 5/6 at nu = 0")
    print(f"{'phi deg':>8} {'m kg':>6} {'Euler-Bernoulli':>16} {'Timo nu=0.3':>12} {'Timo nu=0':>12}")
    for deg, m, eb, t3, t0 in table():
        print(f"{deg:8.0f} {m:6.0f} {eb:16.4f} {t3:12.4f} {t0:12.4f}")


if __name__ == "__main__":
    main()
