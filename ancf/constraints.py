"""The seven constraints of the luffing boom (eqs. 30-36) and the bending moment (eqs. 26-29).

Their formulas are defined once, in C (ancf/constraints.c), which the compiled Newmark loop calls in
every iteration and this module calls for every other solver; here are their parameters, A2's
prescribed position and the time derivatives. Both act on 12 coordinates only, the local
coordinates x = E^T e: A1's r and r_y (node 0, the paper's e1..e3, e7..e9) and A2's r and r_y (the
paper's e13..e15, e19..e21 when A2 is node 1; here A2's actual node number, BENCHMARK.md section 3).
Everything is in fixed-frame coordinates. `Constraints` gives the value, the Jacobian, the curvature
(the Hessian's action on the multipliers) and the first and second time derivatives of C(x, phi(t));
the moment's generalized force and its stiffness. Every solver (statics, the split iteration, the
Newmark step, impulses and restarts) calls it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import compiled
from .assembly import BoomModel, node_dofs
from problem.boom import Boom

N_CONSTRAINTS = compiled.N_CONS   # the seven constraints, eqs. 30-36 (ancf/layout.h, checked at load)
N_LOCAL = compiled.N_LOCAL        # A1 r, A1 r_y, A2 r, A2 r_y: all that the constraints and the moment touch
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

    def pin(self, phi) -> np.ndarray:
        """A2's prescribed position (eqs. 34, 35): rho (cos(phi + chi), sin(phi + chi)); C's rows 4, 5
        are A2's r1, r2 minus it. For an array of angles, one column each."""
        return self.pin_radius * np.array([np.cos(phi + self.pin_angle), np.sin(phi + self.pin_angle)])

    def value(self, x: np.ndarray, phi: float) -> np.ndarray:
        """C(x, phi), the seven equations."""
        x, C = _f64(x), np.empty(N_CONSTRAINTS)
        px, py = self.pin(phi)
        compiled.library().constraint_value(x.ctypes.data, self.hinge_offset, px, py, C.ctypes.data)
        return C

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """C_x (7 x 12); it does not depend on phi."""
        x, J = _f64(x), np.empty((N_CONSTRAINTS, N_LOCAL))
        compiled.library().constraint_jacobian(x.ctypes.data, J.ctypes.data)
        return J

    def curvature(self, lam: np.ndarray) -> np.ndarray:
        """sum_k lambda_k d^2 C_k / dx^2 (12 x 12, constant): only eqs. 30 and 31 are curved."""
        lam, H = _f64(lam), np.zeros((N_LOCAL, N_LOCAL))
        compiled.library().add_constraint_curvature(lam.ctypes.data, 1.0, H.ctypes.data)
        return H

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
        x, Q = _f64(x), np.zeros(N_LOCAL)
        compiled.library().add_moment_force(x.ctypes.data, self.moment, Q.ctypes.data)
        return Q

    def moment_stiffness(self, x: np.ndarray) -> np.ndarray:
        """dQ_M / dx (12 x 12, symmetric: Q_M is the gradient of M_B theta)."""
        x, D = _f64(x), np.zeros((N_LOCAL, N_LOCAL))
        compiled.library().add_moment_stiffness(x.ctypes.data, self.moment, D.ctypes.data)
        return D

    def terms(self, x, lam, phi: float, exact: bool = True):
        """What a Newton iteration needs: C, C_x, the local force g = Q_M - C_x^T lambda and, if
        exact, its derivative G = dg/dx = dQ_M/dx - sum_k lambda_k C_k,xx (else None)."""
        x, lam = _f64(x), _f64(lam)
        C, J, g = np.empty(N_CONSTRAINTS), np.empty((N_CONSTRAINTS, N_LOCAL)), np.empty(N_LOCAL)
        G = np.empty((N_LOCAL, N_LOCAL)) if exact else None
        px, py = self.pin(phi)
        compiled.library().constraint_terms(x.ctypes.data, lam.ctypes.data, self.hinge_offset, self.moment, px, py,
                                            C.ctypes.data, J.ctypes.data, g.ctypes.data,
                                            None if G is None else G.ctypes.data)
        return C, J, g, G


def _f64(x) -> np.ndarray:
    """x as contiguous float64 values for the C functions (held by the caller until the call returns)."""
    return np.ascontiguousarray(x, dtype=np.float64)
