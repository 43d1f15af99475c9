"""The natural vibrations of the ANCF-FFR boom about its rigid configuration at an angle phi: K_g x = omega^2 M x on
the null space of the constraints' Jacobian (not in the paper, which gives no frequencies; the dynamic study
compares them with the solid's and beam theory's).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import constraints as cons
from .assembly import BoomModel, node_dofs


@dataclass(frozen=True)
class Modes:
    """Natural vibrations about the rigid boom at angle phi."""

    frequencies: np.ndarray          # Hz, ascending
    shapes: np.ndarray               # 12N x count, M-orthonormal, satisfying C_e x = 0
    in_plane_fraction: np.ndarray    # share of the nodes' position motion in the luffing plane


def constraint_null_basis(model: BoomModel, phi: float = 0.0):
    """An orthonormal basis T of the null space of C_e at e0(phi) (scipy csc, 12 N x (12 N - 7)): the
    identity on the coordinates the constraints do not touch, a dense null-space basis of the 7 x 12
    block on the local coordinates."""
    import scipy.linalg as sla           # here, not at the top: a simulation needs no scipy
    import scipy.sparse as sp
    n = model.n_dof
    cdofs = cons.local_dofs(model)
    N9 = sla.null_space(cons.Constraints.of(model.boom).jacobian(model.reference_coordinates(phi)[cdofs]))
    free = np.setdiff1d(np.arange(n), cdofs)
    rows = np.concatenate([free, np.repeat(cdofs, N9.shape[1])])
    cols = np.concatenate([np.arange(free.size), free.size + np.tile(np.arange(N9.shape[1]), cdofs.size)])
    return sp.csc_matrix((np.concatenate([np.ones(free.size), N9.ravel()]), (rows, cols)),
                         shape=(n, free.size + N9.shape[1]))


def natural_modes(model: BoomModel, phi: float = 0.0, count: int = 3) -> Modes:
    """K_g x = omega^2 M x on the null space of C_e at the rigid configuration e0(phi).

    C_e touches only the 12 local coordinates (ancf.constraints); an orthonormal basis T of its null
    space is the identity on all other coordinates and an orthonormal null-space basis of the 7 x 12
    block on those. The
    projected problem T^T K_g T z = omega^2 T^T M T z is solved densely (scipy.linalg.eigh)."""
    import scipy.linalg as sla
    T = constraint_null_basis(model, phi)
    K = (T.T @ model.stiffness_global(phi) @ T).toarray()
    M = (T.T @ model.mass_matrix @ T).toarray()
    omega2, z = sla.eigh(0.5 * (K + K.T), 0.5 * (M + M.T), subset_by_index=[0, count - 1])
    shapes = T @ z
    r = shapes[np.concatenate([node_dofs(i) for i in range(model.n_nodes)])].reshape(-1, 3, count)
    in_plane = np.sum(r[:, :2] ** 2, axis=(0, 1)) / np.sum(r**2, axis=(0, 1))
    return Modes(frequencies=np.sqrt(np.maximum(omega2, 0.0)) / (2 * math.pi), shapes=shapes,
                 in_plane_fraction=in_plane)


def natural_frequencies(model: BoomModel, phi: float = 0.0, count: int = 3) -> np.ndarray:
    """The first `count` natural frequencies, Hz."""
    return natural_modes(model, phi, count).frequencies
