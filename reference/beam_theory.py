"""Closed-form beam theory for the luffing boom: the third, independent static reference.

Euler-Bernoulli and Timoshenko beams (Cowper's shear coefficient of the section, the rectangle's or the
thin-walled box's: problem/section.py), small deformations, statics at a
fixed boom angle phi in the boom frame (BENCHMARK.md sections 1, 2, 5, 6): the hinge arm A1-O, the pin
at A2, self-weight, the tip mass and the couple M_B, solved in closed form by the force method (one
redundant, the hinge's axial force). The derivation: docs/beam_theory.md. Out of the plane (not in the paper):
lateral bending on the span pinned at A1 and A2 with its overhang, and the twist of a shaft fixed at A1.

CLI: python -m reference.beam_theory  prints the tip deflections of the paper's cases in mm.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from problem.boom import PAPER, PAPER_ANGLES_DEG, PAPER_TIP_MASSES, Boom, ProblemError, check_angle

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
    k = boom.cross_section.shear_coefficient(nu) if shear_coefficient is None else float(shear_coefficient)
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


# --- Out of the luffing plane (not in the paper; issue 33) -----------------------------------------------
# What the seven constraints (BENCHMARK.md sec. 2) restrain out of the plane: A1's r3 (constraint 3) and A2's r3
# (constraint 7), so that laterally the boom is a span A1-A2, pinned at both, with the overhang to the tip (no
# constraint holds A1's lateral slope); and A1's twist (constraint 4: the r3 part of r_y), so that in torsion it is
# a shaft fixed at A1 and free elsewhere (A2's pin holds the axis, not the twist).

def lateral_stiffness(boom: Boom, theory: str = "euler-bernoulli", nu: float | None = None) -> Stiffness:
    """EA, E I_y and 1/(k_z G A) for bending about y (out of the plane): the section turned a quarter turn, so that
    its height is the width and Cowper's coefficient is that of shear along z (a box's flanges carry it)."""
    s = boom.cross_section
    turned = boom.with_(height=s.width, width=s.height, web_thickness=s.flange_thickness,
                        flange_thickness=s.web_thickness)
    return section_stiffness(turned, theory, nu)


def lateral_tip_deflection(boom: Boom, P_z: float = 0.0, q_z: float = 0.0, theory: str = "euler-bernoulli",
                           nu: float | None = None) -> float:
    """v(L), m along +r3: a lateral tip force P_z (N) and a uniform lateral load q_z (N/m) over the whole length, on
    the span pinned at A1 and A2 and its overhang (above); the in-plane step 4 with no moment at A1."""
    st = lateral_stiffness(boom, theory, nu)
    a, c = boom.pin_distance, boom.overhang
    M_a = q_z * c ** 2 / 2.0 + P_z * c                      # the overhang's moment at A2 (pin_moment, no couple)
    theta_a = pin_rotation(a, st, q_z, 0.0, M_a)
    return float(overhang_deflection(c, c, st, q_z, P_z, theta_a))


def tip_twist(boom: Boom, torque: float, nu: float | None = None) -> float:
    """The tip section's twist (rad, about +x) under a tip torque (N m) about the boom axis: G J of St. Venant's
    J (problem/section.py) over the shaft fixed at A1, theta = T L / (G J); nu defaults to the boom's."""
    nu = boom.poisson_ratio if nu is None else float(nu)
    if not -1.0 < nu < 0.5:
        raise ProblemError(f"nu must lie in (-1, 0.5), got {nu!r}")
    G = boom.youngs_modulus / (2.0 * (1.0 + nu))
    return torque * boom.length / (G * boom.cross_section.torsion_constant)


# --- Natural frequencies (not closed form: a converged frame model; not in the paper) -----------------

def frame_model(boom: Boom, st: Stiffness, x: np.ndarray):
    """The frame on the nodes x (0 = A1 .. L, |A1A2| among them), dofs (u, v, theta) a node: K of the bar
    and the exact two-node Timoshenko/Hermite bending element (Przemieniecki, Phi = 12 EI / (kGA l^2), 0 for
    Euler-Bernoulli), M of the bar's and the Hermite beam's consistent masses (the section's rotary inertia
    left out, as in the beam theory above) with the tip mass on the tip's u and v, and the supports' rows C
    (C d = 0): the rigid arm turns about O, u(0) + H theta(0) = 0 and v(0) = 0; the pin, u(a) = v(a) = 0.
    K, M as scipy.sparse CSR, C dense (4 x 3 n)."""
    import scipy.sparse
    n = 3 * len(x)
    mu = boom.density * boom.area                                            # kg/m
    rows, cols, k_vals, m_vals = [], [], [], []
    for e, l in enumerate(np.diff(x)):
        Phi = 12 * st.EI * st.shear_flexibility / l ** 2
        bend, axial = [3 * e + 1, 3 * e + 2, 3 * e + 4, 3 * e + 5], [3 * e, 3 * e + 3]
        blocks = [(bend, st.EI / ((1 + Phi) * l ** 3) * np.array([
                      [12, 6 * l, -12, 6 * l], [6 * l, (4 + Phi) * l ** 2, -6 * l, (2 - Phi) * l ** 2],
                      [-12, -6 * l, 12, -6 * l], [6 * l, (2 - Phi) * l ** 2, -6 * l, (4 + Phi) * l ** 2]]),
                   mu * l / 420 * np.array([
                       [156, 22 * l, 54, -13 * l], [22 * l, 4 * l ** 2, 13 * l, -3 * l ** 2],
                       [54, 13 * l, 156, -22 * l], [-13 * l, -3 * l ** 2, -22 * l, 4 * l ** 2]])),
                  (axial, st.EA / l * np.array([[1, -1], [-1, 1]]), mu * l / 6 * np.array([[2, 1], [1, 2]]))]
        for dofs, k, m in blocks:
            rows += np.repeat(dofs, len(dofs)).tolist()
            cols += np.tile(dofs, len(dofs)).tolist()
            k_vals += k.ravel().tolist()
            m_vals += m.ravel().tolist()
    tip = 3 * (len(x) - 1)
    rows, cols, m_vals = rows + [tip, tip + 1], cols + [tip, tip + 1], m_vals + [boom.tip_mass] * 2
    K = scipy.sparse.csr_matrix((k_vals, (rows[:len(k_vals)], cols[:len(k_vals)])), shape=(n, n))
    M = scipy.sparse.csr_matrix((m_vals, (rows, cols)), shape=(n, n))
    pin = 3 * int(np.argmin(np.abs(x - boom.pin_distance)))
    C = np.zeros((4, n))
    C[0, 0], C[0, 2], C[1, 1] = 1.0, boom.hinge_offset, 1.0
    C[2, pin], C[3, pin + 1] = 1.0, 1.0
    return K, M, C


def _eliminated(C: np.ndarray):
    """T (sparse, n x (n - rows)) with C T = 0 spanning its null space, for rows that each solve for their
    first nonzero dof, no such dof in another row (frame_model's supports): d = T d_free."""
    import scipy.sparse
    n = C.shape[1]
    solved = [int(np.flatnonzero(row)[0]) for row in C]
    free = [j for j in range(n) if j not in set(solved)]
    column = {j: i for i, j in enumerate(free)}
    rows, cols, vals = [], [], []
    for j in free:
        rows.append(j), cols.append(column[j]), vals.append(1.0)
    for row, s in zip(C, solved):
        for j in np.flatnonzero(row):
            if j != s:
                rows.append(s), cols.append(column[int(j)]), vals.append(-row[j] / row[s])
    return scipy.sparse.csr_matrix((vals, (rows, cols)), shape=(n, len(free)))


def natural_frequencies(boom: Boom, theory: str = "euler-bernoulli", count: int = 3, elements: int = 160,
                        nu: float | None = None, shear_coefficient: float | None = None) -> np.ndarray:
    """The first `count` in-plane natural frequencies (Hz) of the beam on the boom's supports, at rest
    (not closed form: `frame_model` on `elements` elements; not in the paper). Gravity's prestress is left
    out (as in ANCF-FFR's linear stiffness, eq. 21). The frequencies converge at order 4 in the element
    length (tests/test_beam_theory.py measures the default's distance to twice the elements)."""
    import scipy.linalg
    st = section_stiffness(boom, theory, nu, shear_coefficient)
    L, a = boom.length, boom.pin_distance
    n_span = max(1, round(elements * a / L))
    x = np.concatenate([np.linspace(0, a, n_span + 1), np.linspace(a, L, elements - n_span + 1)[1:]])
    K, M, C = frame_model(boom, st, x)
    T = _eliminated(C)
    # the largest mu = 1 / omega^2 of M v = mu K v: the lowest frequencies to round-off of mu_max, where the
    # smallest omega^2 of K v = omega^2 M v would carry the round-off of the bar's axial ones
    K_r, M_r = (T.T @ K @ T).toarray(), (T.T @ M @ T).toarray()
    mu = scipy.linalg.eigh(M_r, K_r, eigvals_only=True, subset_by_index=[K_r.shape[0] - count, K_r.shape[0] - 1])
    return 1.0 / np.sqrt(mu[::-1]) / (2 * math.pi)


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
