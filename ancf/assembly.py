"""The boom as N nodes of ANCF beam elements: node placement and the constant system matrices.

Node i carries coordinates 12 i ... 12 i + 11 (r, r_x, r_y, r_z). Node 0 is A1, node `a2_node` is A2,
node N - 1 is the tip. Following BENCHMARK.md section 3: n1 = max(1, round((N - 1) |A1A2| / L))
equal elements on A1-A2 and N - 1 - n1 equal elements on A2-tip.

Matrices are assembled in the floating frame (the rigid boom at angle phi). The mass matrix has the
form m (x) I_3 on every 3-vector, so it is the same in every frame; the stiffness matrix K is constant
in the floating frame and is turned into the fixed frame by K_g(phi) = P K P^T, P = I (x) R(phi).
Both are banded (ancf.band); `mass_matrix`, `rotation` and `stiffness_global` give them as scipy matrices.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import assumed_shear, band, element
from problem.boom import Boom, ProblemError, check_nodes, check_solvable, frame

N_NODE = element.N_NODE

# The element formulations, by name: each gives the element stiffness matrix (24 x 24, floating frame)
# of an element of length l of the boom; the coordinates, M, Q_g, the moment and the constraints are
# the same for all. "paper" is eq. 21 as printed (ancf/element.py); "assumed-shear" does not lock
# (ancf/assumed_shear.py; not the paper's).
ELEMENTS = {
    "paper": lambda l, b: element.stiffness_matrix(l, b.cross_section, b.youngs_modulus),
    assumed_shear.NAME: lambda l, b: assumed_shear.stiffness_matrix(l, b.cross_section, b.youngs_modulus,
                                                                    b.poisson_ratio),
}
DEFAULT_ELEMENT = "paper"


def check_element(name) -> str:
    """An element formulation's name, checked."""
    if not isinstance(name, str) or name not in ELEMENTS:
        raise ProblemError(f"unknown element formulation {name!r}; choose one of {', '.join(ELEMENTS)} "
                           f"(paper is eq. 21 as printed, {assumed_shear.NAME} the one that does not lock)")
    return name


def node_positions(boom: Boom, n_nodes: int):
    """Axial positions x_i of the nodes (m, from A1) and the index of A2's node."""
    n_nodes = check_nodes(n_nodes)
    n_elements = n_nodes - 1
    n1 = max(1, round(n_elements * boom.pin_distance / boom.length))
    n1 = min(n1, n_elements - 1)          # at least one element on the overhang
    inner = np.linspace(0.0, boom.pin_distance, n1 + 1)
    outer = np.linspace(boom.pin_distance, boom.length, n_elements - n1 + 1)
    return np.concatenate([inner, outer[1:]]), n1


def node_dofs(node: int, part: str = "r") -> np.ndarray:
    """Global indices of one node's r, r_x, r_y or r_z."""
    start = {"r": 0, "r_x": 3, "r_y": 6, "r_z": 9}[part]
    return 12 * node + start + np.arange(3)


@dataclass(frozen=True)
class BoomModel:
    """The constant matrices of the discretized boom (eqs. 12, 21, 25), assembled once per (boom, N)."""

    boom: Boom
    n_nodes: int
    x: np.ndarray               # node positions along the axis from A1, m
    a2_node: int                # node index of A2
    mass_scalar: band.Band      # m with M = m (x) I_3, size 4N, tip mass included
    stiffness: band.Band        # K in the floating frame, size 12N
    weight_scalar: np.ndarray   # q with Q_g = q (x) g, size 4N, tip mass included
    element: str = DEFAULT_ELEMENT   # the element formulation of K (ELEMENTS)

    @property
    def n_dof(self) -> int:
        return N_NODE * self.n_nodes

    @property
    def tip_node(self) -> int:
        return self.n_nodes - 1

    @property
    def mass_band(self) -> band.Band:
        """M (eq. 12) plus the lumped tip mass on the tip's r: the same in every frame."""
        return self.mass_scalar.kron_identity(3)

    @property
    def mass_matrix(self):
        """M as a scipy matrix (csc)."""
        return self.mass_band.tocsc()

    def rotation(self, phi: float):
        """P = I (x) R(phi) as a scipy matrix (csc): floating-frame coordinates to fixed-frame ones, e = P e_bar."""
        import scipy.sparse as sp
        return sp.kron(sp.eye(4 * self.n_nodes), frame(phi), format="csc")

    def stiffness_global(self, phi: float):
        """K_g(phi) = P K P^T as a scipy matrix (csc): the floating-frame stiffness in the fixed frame (eq. 21)."""
        P = self.rotation(phi)
        return (P @ self.stiffness.tocsc() @ P.T).tocsc()

    def reference_coordinates(self, phi: float) -> np.ndarray:
        """e0(phi): the rigid, straight boom at angle phi in fixed-frame coordinates.

        In the floating frame, with origin at the hinge O, node i sits at (x_i, H, 0) with gradients
        e_x, e_y, e_z (A1 = H e_y, BENCHMARK.md section 2).
        """
        R = frame(phi)
        e0 = np.empty((self.n_nodes, 12))
        e0[:, :3] = np.outer(self.x, R[:, 0]) + self.boom.hinge_offset * R[:, 1]
        e0[:, 3:] = R.T.ravel()                           # columns of R: e_x, e_y, e_z
        return e0.ravel()

    def gravity_force(self) -> np.ndarray:
        """Q_g (eq. 25) with the tip mass's weight, gravity g along -r2 in the fixed frame."""
        return np.kron(self.weight_scalar, [0.0, -self.boom.gravity, 0.0])

    def tip_deflection(self, e: np.ndarray, phi: float) -> float:
        """w: displacement of the neutral-axis end from its rigid position, along e_y(phi) (sec. 5)."""
        tip = node_dofs(self.tip_node)
        return float(frame(phi)[:, 1] @ (e[tip] - self.reference_coordinates(phi)[tip]))


def rotate(x: np.ndarray, R: np.ndarray) -> np.ndarray:
    """P x with P = I (x) R: floating-frame 3-vectors (nodal coordinates) to fixed-frame ones."""
    return (x.reshape(-1, 3) @ R.T).reshape(x.shape)


def unrotate(x: np.ndarray, R: np.ndarray) -> np.ndarray:
    """P^T x: fixed-frame nodal coordinates to floating-frame ones."""
    return (x.reshape(-1, 3) @ R).reshape(x.shape)


def line_matrices(boom: Boom, x: np.ndarray, formulation: str = DEFAULT_ELEMENT):
    """m (scalar mass, 4 per node), K (12 per node, of the element formulation) and q (scalar weight)
    of a straight line of elements through the axial positions x; element matrices are computed once
    per length."""
    lengths = np.round(np.diff(x), 12)
    b = boom
    stiffness = ELEMENTS[check_element(formulation)]
    K = band.from_blocks([stiffness(l, b) for l in lengths], x.size, N_NODE)
    m = band.from_blocks([element.scalar_mass(l, b.cross_section, b.density) for l in lengths], x.size, 4)
    q = np.zeros(4 * x.size)
    for k, l in enumerate(lengths):
        q[4 * k:4 * k + 8] += element.scalar_weight(l, b.cross_section, b.density)
    return m, K, q


@lru_cache(maxsize=32)
def _boom_line(boom: Boom, n_nodes: int, element: str, stiffness):
    """line_matrices of the boom without its tip mass (the table's and the campaign's cases share them
    across tip masses), keyed by the formulation's function too (ELEMENTS[element]); read-only, shared
    by every model made from them."""
    x, a2 = node_positions(boom, n_nodes)
    m, K, q = line_matrices(boom, x, element)
    for a in (x, m.lower, K.lower, q):
        a.setflags(write=False)
    return x, a2, m, K, q


def assemble(boom: Boom, n_nodes: int, element: str = DEFAULT_ELEMENT) -> BoomModel:
    """Assemble M, K and Q_g for the boom of N nodes, the lumped tip mass included; K of the element
    formulation (ELEMENTS)."""
    element = check_element(element)
    check_solvable(boom)
    x, a2, m, K, q = _boom_line(boom.with_(tip_mass=0.0), check_nodes(n_nodes), element, ELEMENTS[element])
    tip_r = 4 * (n_nodes - 1)                # the tip's r in the scalar (4 per node) numbering
    q, m = q.copy(), m.lower.copy()
    m[0, tip_r] += boom.tip_mass
    q[tip_r] += boom.tip_mass
    return BoomModel(boom=boom, n_nodes=n_nodes, x=x, a2_node=a2, mass_scalar=band.Band(m),
                     stiffness=K, weight_scalar=q, element=element)


def centre_line(model: BoomModel, e: np.ndarray, points_per_element: int = 8) -> np.ndarray:
    """Points r(x, 0, 0) = S(x, 0, 0) e of the neutral axis (eq. 10), shape (n, 3), fixed frame."""
    xi = np.linspace(0.0, 1.0, points_per_element + 1)[:-1]
    points = []
    for k, l in enumerate(np.diff(model.x)):
        s = element.shape_functions(xi, 0.0, 0.0, l)[0]                    # (n, 8)
        nodal = e[12 * k:12 * k + 24].reshape(8, 3)                         # r_A, r_xA, ..., r_zB
        points.append(s @ nodal)
    points.append(e[node_dofs(model.tip_node)][None, :])
    return np.vstack(points)
