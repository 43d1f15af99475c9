"""The seven constraints of the luffing boom (eqs. 30-36) and the bending moment (eqs. 26-29), in one place.

Both act on 12 coordinates only, the local coordinates x = E^T e: A1's r and r_y (node 0, the paper's
e1..e3, e7..e9) and A2's r and r_y (the paper's e13..e15, e19..e21 when A2 is node 1; here A2's actual
node number, BENCHMARK.md section 3). Everything is in fixed-frame coordinates. `Constraints` gives
the value, the Jacobian, the curvature (the Hessian's action on the multipliers) and the first and
second time derivatives of C(x, phi(t)); the moment's generalized force and its stiffness. Every
solver (statics, the split iteration, the Newmark step, impulses and restarts) calls it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .assembly import BoomModel, node_dofs
from problem.boom import Boom

N_CONSTRAINTS = 7
N_LOCAL = 12                  # A1 r, A1 r_y, A2 r, A2 r_y: all that the constraints and the moment touch
A2_R_Y = slice(9, 12)         # A2's r_y within the local coordinates: where the moment acts


def local_dofs(model: BoomModel) -> np.ndarray:
    """E: global indices of the 12 local coordinates [A1 r, A1 r_y, A2 r, A2 r_y]."""
    return np.concatenate([node_dofs(0, "r"), node_dofs(0, "r_y"),
                           node_dofs(model.a2_node, "r"), node_dofs(model.a2_node, "r_y")])


@dataclass(frozen=True)
class Constraints:
    """C(x, phi) = 0 (eqs. 30-36) and the moment M_B (eq. 29) on the local coordinates x (12).

    Our lambda is minus the paper's: the constraint force on x is -C_x^T lambda."""

    hinge_offset: float       # H = |O A1| (eq. 31)
    pin_radius: float         # sqrt(|A1A2|^2 + H^2) (eqs. 34, 35)
    pin_angle: float          # chi = atan(H / |A1A2|)
    moment: float             # M_B (eq. 29)

    @staticmethod
    def of(boom: Boom) -> "Constraints":
        a, H = boom.pin_distance, boom.hinge_offset
        return Constraints(hinge_offset=H, pin_radius=math.hypot(a, H), pin_angle=math.atan(H / a),
                           moment=boom.bending_moment)

    def pin(self, phi: float) -> np.ndarray:
        """A2's prescribed position (eqs. 34, 35): rho (cos(phi + chi), sin(phi + chi)); C's rows 4, 5
        are A2's r1, r2 minus it."""
        return self.pin_radius * np.array([math.cos(phi + self.pin_angle), math.sin(phi + self.pin_angle)])

    def value(self, x: np.ndarray, phi: float) -> np.ndarray:
        """C(x, phi), the seven equations."""
        return self._value(x.tolist(), phi)

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """C_x (7 x 12); it does not depend on phi."""
        return self._jacobian(x.tolist())

    def curvature(self, lam: np.ndarray) -> np.ndarray:
        """sum_k lambda_k d^2 C_k / dx^2 (12 x 12, constant): only eqs. 30 and 31 are curved."""
        H = np.zeros((N_LOCAL, N_LOCAL))
        _set_curvature(H, float(lam[0]), float(lam[1]))
        return H

    # The formulas, on Python floats (every iteration of every step evaluates them).
    def _value(self, x, phi):
        r0, r1, r2, s0, s1, s2, p0, p1, p2 = x[:9]                  # A1 r, A1 r_y, A2 r
        angle = phi + self.pin_angle
        return np.array([r0 * s1 - r1 * s0,                          # eq. 30: r_y at A1 parallel to r
                         r0 * r0 + r1 * r1 + r2 * r2 - self.hinge_offset ** 2,   # eq. 31: |O A1| = H
                         r2,                                         # eq. 32: A1 in the plane r3 = 0
                         s2,                                         # eq. 33: no torsion
                         p0 - self.pin_radius * math.cos(angle),     # eqs. 34, 35: A2 on its pin
                         p1 - self.pin_radius * math.sin(angle),
                         p2])                                        # eq. 36: A2 in the plane r3 = 0

    @staticmethod
    def _jacobian(x):
        r0, r1, r2, s0, s1 = x[:5]
        J = np.zeros((N_CONSTRAINTS, N_LOCAL))
        J[0, 0], J[0, 1], J[0, 3], J[0, 4] = s1, -s0, -r1, r0        # eq. 30
        J[1, 0], J[1, 1], J[1, 2] = 2 * r0, 2 * r1, 2 * r2           # eq. 31
        J[2, 2] = J[3, 5] = J[4, 6] = J[5, 7] = J[6, 8] = 1.0        # eqs. 32-36: linear
        return J

    def _pin_rate(self, phi: float) -> np.ndarray:
        """d (pin) / d phi."""
        return self.pin_radius * np.array([-math.sin(phi + self.pin_angle), math.cos(phi + self.pin_angle)])

    def velocity(self, x, v, phi: float, phi_dot: float) -> np.ndarray:
        """dC/dt = C_x v + C_t along x(t), phi(t) (only eqs. 34, 35 depend on t)."""
        c = self.jacobian(x) @ v
        c[4:6] -= self._pin_rate(phi) * phi_dot
        return c

    def acceleration(self, x, v, a, phi: float, phi_dot: float, phi_ddot: float) -> np.ndarray:
        """d^2 C / dt^2 = C_x a + (v^T C_k,xx v)_k + C_tt along x(t), phi(t) (C_xt = 0)."""
        H = [self.curvature(np.eye(N_CONSTRAINTS)[k]) for k in range(2)]     # eqs. 30, 31
        c = self.jacobian(x) @ a
        c[0] += v @ H[0] @ v
        c[1] += v @ H[1] @ v
        c[4:6] += self.pin(phi) * phi_dot ** 2 - self._pin_rate(phi) * phi_ddot
        return c

    def moment_force(self, x: np.ndarray) -> np.ndarray:
        """Q_M on the local coordinates (eq. 29): M_B / (r_y1^2 + r_y2^2) (-r_y2, r_y1, 0) on A2's r_y.

        The section at A2 turns by theta = atan2(-r_y1, r_y2) about +r3 (eq. 27; theta = phi for the
        rigid boom), and Q_M is the gradient of the virtual work M_B delta theta (eqs. 26, 28)."""
        Q = np.zeros(N_LOCAL)
        self._add_moment_force(Q, float(x[9]), float(x[10]))
        return Q

    def moment_stiffness(self, x: np.ndarray) -> np.ndarray:
        """dQ_M / dx (12 x 12, symmetric: Q_M is the gradient of M_B theta)."""
        D = np.zeros((N_LOCAL, N_LOCAL))
        self._set_moment_stiffness(D, float(x[9]), float(x[10]))
        return D

    def _add_moment_force(self, Q, q0, q1):
        k = self.moment / (q0 * q0 + q1 * q1)
        Q[9] += -k * q1
        Q[10] += k * q0

    def _set_moment_stiffness(self, D, q0, q1):
        """Write dQ_M/dx into rows and columns 9, 10 of D."""
        k = self.moment / (q0 * q0 + q1 * q1) ** 2
        D[9, 9], D[10, 10] = 2 * k * q0 * q1, -2 * k * q0 * q1
        D[9, 10] = D[10, 9] = k * (q1 * q1 - q0 * q0)

    def terms(self, x, lam, phi: float, exact: bool = True):
        """What a Newton iteration needs: C, C_x, the local force g = Q_M - C_x^T lambda and, if
        exact, its derivative G = dg/dx = dQ_M/dx - sum_k lambda_k C_k,xx (else None)."""
        xs = x.tolist()
        J = self._jacobian(xs)
        g = -(lam @ J)
        self._add_moment_force(g, xs[9], xs[10])
        G = None
        if exact:
            G = np.zeros((N_LOCAL, N_LOCAL))
            self._set_moment_stiffness(G, xs[9], xs[10])
            _set_curvature(G, -float(lam[0]), -float(lam[1]))       # rows 0-4: no overlap with Q_M's
        return self._value(xs, phi), J, g, G


def _set_curvature(H, l0, l1):
    """Write sum_k lambda_k d^2 C_k / dx^2 into rows and columns 0-4 of H (eqs. 30, 31; the others
    are linear)."""
    H[0, 4] = H[4, 0] = l0                                           # eq. 30: d^2 / dr1 dry2
    H[1, 3] = H[3, 1] = -l0                                          #         d^2 / dr2 dry1
    H[0, 0] = H[1, 1] = H[2, 2] = 2.0 * l1                           # eq. 31
