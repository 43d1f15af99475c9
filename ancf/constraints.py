"""The seven constraints of the luffing boom (eqs. 30-36) and the bending moment (eq. 29).

Both act on two nodes only: A1 (node 0, the paper's e1..e12) and A2 (the paper's e13..e24 when A2
is node 1; here A2's actual node number, BENCHMARK.md section 3). Everything is in fixed-frame
coordinates. Each function returns small dense arrays plus the global indices they act on, so the
solvers can add them to the sparse system without building anything of size N.
"""
from __future__ import annotations

import math

import numpy as np

from .assembly import BoomModel, node_dofs

N_CONSTRAINTS = 7
N_LOCAL = 12                  # A1 r, A1 r_y, A2 r, A2 r_y: all that the constraints and the moment touch
_JACOBIAN_PATTERN = np.zeros((N_CONSTRAINTS, N_LOCAL))
_JACOBIAN_PATTERN[[2, 3, 4, 5, 6], [2, 5, 6, 7, 8]] = 1.0      # eqs. 32-36 are linear


def constraint_dofs(model: BoomModel) -> np.ndarray:
    """Global indices of the coordinates the constraints touch: A1's r and r_y, A2's r (9)."""
    return np.concatenate([node_dofs(0, "r"), node_dofs(0, "r_y"), node_dofs(model.a2_node, "r")])


def pin_position(model: BoomModel, phi: float) -> np.ndarray:
    """A2's prescribed position (eqs. 34, 35): sqrt(|A1A2|^2 + H^2) (cos(phi+chi), sin(phi+chi))."""
    a, H = model.boom.pin_distance, model.boom.hinge_offset
    chi = math.atan(H / a)
    rho = math.hypot(a, H)
    return np.array([rho * math.cos(phi + chi), rho * math.sin(phi + chi)])


def constraints(model: BoomModel, e: np.ndarray, phi: float) -> np.ndarray:
    """C(e, phi) = 0, the seven equations 30-36."""
    r, r_y = e[node_dofs(0, "r")], e[node_dofs(0, "r_y")]
    p = e[node_dofs(model.a2_node, "r")]
    H = model.boom.hinge_offset
    return np.array([
        r[0] * r_y[1] - r[1] * r_y[0],      # eq. 30: r_y at A1 parallel to r at A1 (arm welded)
        r @ r - H**2,                       # eq. 31: |O A1| = H (arm hinged at O)
        r[2],                               # eq. 32: A1 in the plane r3 = 0
        r_y[2],                             # eq. 33: no torsion
        *(p[:2] - pin_position(model, phi)),  # eqs. 34, 35: A2 on its pin
        p[2],                               # eq. 36: A2 in the plane r3 = 0
    ])


def constraint_jacobian(model: BoomModel, e: np.ndarray) -> np.ndarray:
    """C_e restricted to `constraint_dofs` (7 x 9): columns A1 r, A1 r_y, A2 r."""
    r, r_y = e[node_dofs(0, "r")], e[node_dofs(0, "r_y")]
    J = np.zeros((N_CONSTRAINTS, 9))
    J[0, [0, 1, 3, 4]] = [r_y[1], -r_y[0], -r[1], r[0]]
    J[1, 0:3] = 2 * r
    J[2, 2] = 1.0
    J[3, 5] = 1.0
    J[4, 6] = J[5, 7] = J[6, 8] = 1.0
    return J


def constraint_hessian(lam: np.ndarray) -> np.ndarray:
    """sum_k lambda_k d^2 C_k / de^2 on `constraint_dofs` (9 x 9); only eqs. 30 and 31 are curved."""
    Hs = np.zeros((9, 9))
    Hs[0, 4] = Hs[4, 0] = lam[0]          # d^2 (r1 ry2 - r2 ry1) / dr1 dry2
    Hs[1, 3] = Hs[3, 1] = -lam[0]         # ... / dr2 dry1
    Hs[0:3, 0:3] += 2 * lam[1] * np.eye(3)
    return Hs


def constraint_velocity(model: BoomModel, phi: float, phi_dot: float) -> np.ndarray:
    """-dC/dt at fixed e: the right-hand side of C_e v = -C_t (only eqs. 34, 35 depend on time)."""
    a, H = model.boom.pin_distance, model.boom.hinge_offset
    chi, rho = math.atan(H / a), math.hypot(a, H)
    c_t = np.zeros(N_CONSTRAINTS)
    c_t[4:6] = rho * phi_dot * np.array([-math.sin(phi + chi), math.cos(phi + chi)])
    return c_t


def moment_dofs(model: BoomModel) -> np.ndarray:
    """A2's r_y: where the bending moment acts."""
    return node_dofs(model.a2_node, "r_y")


def moment_force(model: BoomModel, e: np.ndarray) -> np.ndarray:
    """Generalized force of M_B on A2's r_y (eq. 29), and nothing else.

    The section at A2 turns by theta = atan2(-r_y1, r_y2) about +r3 (theta = phi for the rigid boom),
    so the virtual work M_B delta theta gives Q = M_B / (r_y1^2 + r_y2^2) (-r_y2, r_y1, 0).
    """
    a, b = e[moment_dofs(model)][:2]
    return model.boom.bending_moment / (a * a + b * b) * np.array([-b, a, 0.0])


def moment_stiffness(model: BoomModel, e: np.ndarray) -> np.ndarray:
    """dQ_M / d r_y at A2 (3 x 3, symmetric: Q_M is the gradient of M_B theta)."""
    a, b = e[moment_dofs(model)][:2]
    M, n2 = model.boom.bending_moment, a * a + b * b
    d = np.zeros((3, 3))
    d[0, 0] = 2 * M * a * b / n2**2
    d[0, 1] = d[1, 0] = M * (b * b - a * a) / n2**2
    d[1, 1] = -2 * M * a * b / n2**2
    return d


def local_dofs(model: BoomModel) -> np.ndarray:
    """E: the 12 coordinates the constraints and the moment touch (`constraint_dofs`, then A2's r_y)."""
    return np.concatenate([constraint_dofs(model), moment_dofs(model)])


def local_terms(x, lam, H, pin, moment, exact):
    """Eqs. 29-36 on the 12 local coordinates x = [A1 r, A1 r_y, A2 r, A2 r_y] (fixed frame).

    Returns C (7), C_e (7 x 12), g = E^T (Q_M - C_e^T lambda) (12) and, if exact, dg/dx (12 x 12:
    minus the constraint curvature, plus the moment stiffness). The same formulas as ancf.constraints,
    written out on 12 numbers because every iteration of every step evaluates them
    (tests/test_dynamics.py checks that the two agree)."""
    r0, r1, r2, s0, s1, s2, p0, p1, p2, q0, q1, _ = x.tolist()   # r, r_y at A1; r, r_y at A2
    l0, l1, l2, l3, l4, l5, l6 = lam.tolist()
    C = np.array([r0 * s1 - r1 * s0, r0 * r0 + r1 * r1 + r2 * r2 - H * H, r2, s2,
                  p0 - pin[0], p1 - pin[1], p2])                                  # eqs. 30-36
    J = _JACOBIAN_PATTERN.copy()                                                  # eqs. 32-36: 1
    J[0, 0], J[0, 1], J[0, 3], J[0, 4] = s1, -s0, -r1, r0                         # eq. 30
    J[1, 0], J[1, 1], J[1, 2] = 2 * r0, 2 * r1, 2 * r2                            # eq. 31
    n2 = q0 * q0 + q1 * q1
    g = np.array([-(l0 * s1 + 2 * l1 * r0), l0 * s0 - 2 * l1 * r1, -(2 * l1 * r2 + l2),
                  l0 * r1, -l0 * r0, -l3, -l4, -l5, -l6,
                  -moment * q1 / n2, moment * q0 / n2, 0.0])                      # eq. 29
    if not exact:
        return C, J, g, None
    G = np.zeros((N_LOCAL, N_LOCAL))
    G[0, 4] = G[4, 0] = -l0
    G[1, 3] = G[3, 1] = l0
    G[0, 0] = G[1, 1] = G[2, 2] = -2.0 * l1
    k = moment / (n2 * n2)
    G[9, 9], G[10, 10] = 2 * k * q0 * q1, -2 * k * q0 * q1
    G[9, 10] = G[10, 9] = k * (q1 * q1 - q0 * q0)
    return C, J, g, G
