"""The boom as structured 27-node hexahedra (gmsh element type 12), in the boom frame.

Boom frame (BENCHMARK.md sec. 2 and 6): x along the neutral axis from A1 (x = 0) to the tip (x = L),
y along the height h, z along the width w, the section centred on the axis. The box is split at the
A2 cross-section (x = |A1A2|) so that it is a mesh plane; the cells along x are shared between the two
parts in proportion to their lengths.

With `arm=True` the mesh also holds the stiff arm of the "stiff-arm" support (reference/solid.py): a
block x in [-h, 0], y in [-H, h/2] welded to the A1 end face, whose edge x = 0, y = -H is the hinge O.

Physical groups: volumes BOOM and ARM; facets A1 (end face), A2 (interior cross-section), TIP.
Meshes are cached under meshes/cache/ (or the folder named by the environment variable
BOOMCHECK_MESH_CACHE), keyed by a hash of everything that shapes them. The key does not hold gmsh's
version: another gmsh (the Debian 13 chroot's, .ci/debian13) is given its own folder by that variable.
"""
from __future__ import annotations

import contextlib
import hashlib
import inspect
import json
import math
import os
from pathlib import Path

from problem.files import atomic_path
from problem.boom import PAPER, Boom, ProblemError

GENERATOR_VERSION = 1
CACHE = Path(os.environ.get("BOOMCHECK_MESH_CACHE") or Path(__file__).resolve().parent / "cache")

# A level is a refinement step k of one family of cells defined relative to the boom, so that a level
# means the same resolution on any boom: 2 k cells across the section height h, cells along the axis
# about CELL_ASPECT times as long as they are high, and across the width w 2 k times the whole number
# nearest to w / h (at least 1; even, for the symmetric half). Every count is k times that of level 1,
# so the cell size is proportional to 1 / k, which is what the Richardson extrapolation of
# reference/solid.py assumes. For the paper's boom (L = 7.791 m, h = w = 0.1 m) the levels are
# 131 x 2 x 2, 262 x 4 x 4 (4192 cells, the paper's ABAQUS count) and 393 x 6 x 6.
LEVELS = {"coarse": 1, "paper": 2, "fine": 3}      # level name -> refinement step k
CELLS_PER_HEIGHT = 2                               # cells across the section height at k = 1
CELL_ASPECT = 1.19                                 # cell length along the axis / cell height

# Physical group tags.
BOOM, ARM = 1, 2
A1, A2, TIP = 1, 2, 3


def level_cells(level: str, boom: Boom | None = None) -> tuple[int, int, int]:
    """Cell counts (nx, ny, nz) of a named level for `boom` (the paper's boom by default)."""
    if level not in LEVELS:
        raise ProblemError(f"unknown mesh level {level!r}; valid levels are {', '.join(LEVELS)}")
    if boom is None:
        boom = PAPER
    k = LEVELS[level]
    nx = max(2, round(CELLS_PER_HEIGHT * boom.length / (CELL_ASPECT * boom.height)))
    nz = CELLS_PER_HEIGHT * max(1, round(boom.width / boom.height))
    return k * nx, k * CELLS_PER_HEIGHT, k * nz


def split_cells(nx: int, boom: Boom) -> tuple[int, int]:
    """Cells on A1-A2 and on A2-tip, in proportion to the two lengths, at least one each."""
    n1 = min(max(1, round(nx * boom.pin_distance / boom.length)), nx - 1)
    return n1, nx - n1


def arm_cells(ny: int, boom: Boom) -> tuple[int, int]:
    """Cells of the arm: along x (its thickness h) and along y below the boom (H - h/2)."""
    cell = boom.height / ny
    return ny, max(1, math.ceil((boom.hinge_offset - boom.height / 2) / cell))


def mesh_parameters(level: str, boom: Boom, arm: bool, half: bool = False) -> dict:
    """Everything that shapes the mesh file; its hash names the cache entry."""
    nx, ny, nz = level_cells(level, boom)
    if half:
        if arm:
            raise ProblemError("the symmetric half mesh (z >= 0) has no meshed arm")
        if nz % 2:
            raise ProblemError(f"level {level!r} has {nz} cells across the width: the symmetric half "
                               "needs an even count (a mesh plane at z = 0)")
        nz //= 2
    if arm and boom.hinge_offset <= boom.height / 2:
        raise ProblemError(
            f"hinge_offset ({boom.hinge_offset} m) must exceed half the height ({boom.height / 2} m) "
            "for a meshed arm: the hinge O lies below the section")
    return {"version": GENERATOR_VERSION, "level": level, "cells": [nx, ny, nz],
            "length": boom.length, "height": boom.height, "width": boom.width,
            "pin_distance": boom.pin_distance, "hinge_offset": boom.hinge_offset if arm else None,
            "arm": arm} | ({"half": True} if half else {})


def mesh_file(level: str, boom: Boom, arm: bool = False, half: bool = False) -> Path:
    """Path of the .msh file of `level` for `boom`, generated on rank 0 if it is not cached.

    half: only z >= 0 (the level's cells across the width halved), for the symmetric half model of
    reference/solid.py (every load and support of the rigid-arm boom is symmetric about z = 0)."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    params = mesh_parameters(level, boom, arm, half)
    key = hashlib.sha1(json.dumps(params, sort_keys=True).encode()).hexdigest()[:12]
    nx, ny, nz = params["cells"]
    path = CACHE / f"boom-{level}-{nx}x{ny}x{nz}{'-arm' if arm else ''}{'-half' if half else ''}-{key}.msh"
    error = None
    if comm.rank == 0 and not path.exists():
        try:
            _generate(path, boom, (nx, ny, nz), arm, half)
        except Exception as err:  # reported on every rank below
            error = f"mesh generation for level {level!r} failed: {err}"
    error = comm.bcast(error, root=0)
    if error:
        raise ProblemError(error)
    return path


@contextlib.contextmanager
def gmsh_session():
    """gmsh initialized (quiet, no configuration files) for the block and finalized after it, leaving the
    process's Ctrl-C handler alone.

    gmsh 4.13 (Debian 13) sets SIGINT to SIG_DFL in initialize(interruptible=True), its default, and its
    finalize never restores it (it restores a module variable that initialize assigns only locally), so
    after the first mesh a Ctrl-C killed the process instead of raising KeyboardInterrupt (the campaign's
    clean stop, tests/test_hostile.py): interruptible=False where gmsh has it. gmsh 4.8 (Debian 12) has
    no such argument; it sets SIG_DFL when imported and restores the handler of that moment in finalize."""
    import gmsh

    quiet = {"interruptible": False} if "interruptible" in inspect.signature(gmsh.initialize).parameters else {}
    gmsh.initialize(["-noenv"], readConfigFiles=False, **quiet)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        yield gmsh
    finally:
        gmsh.finalize()


def _generate(path: Path, boom: Boom, cells: tuple[int, int, int], arm: bool, half: bool = False) -> None:
    """Build the boxes, fragment them into one conforming model, mesh transfinitely, write atomically."""
    nx, ny, nz = cells
    L, h, w, x2, H = boom.length, boom.height, boom.width, boom.pin_distance, boom.hinge_offset
    n1, n2 = split_cells(nx, boom)
    na, nh = arm_cells(ny, boom)
    with gmsh_session() as gmsh:
        gmsh.model.add("boom")
        occ = gmsh.model.occ
        z0, wz = (0.0, w / 2) if half else (-w / 2, w)          # the width spanned: z0 .. z0 + wz
        boxes = [occ.addBox(0, -h / 2, z0, x2, h, wz), occ.addBox(x2, -h / 2, z0, L - x2, h, wz)]
        if arm:
            boxes += [occ.addBox(-h, -h / 2, -w / 2, h, h, w), occ.addBox(-h, -H, -w / 2, h, H - h / 2, w)]
        occ.fragment([(3, boxes[0])], [(3, b) for b in boxes[1:]])
        occ.synchronize()
        model = gmsh.model

        def cells_along(curve):
            """Transfinite count of a straight curve, classified by its largest extent and position."""
            x0, y0, z0, x1, y1, z1 = model.getBoundingBox(1, curve)
            extent = [x1 - x0, y1 - y0, z1 - z0]
            axis = extent.index(max(extent))
            if axis == 0:
                xm = 0.5 * (x0 + x1)
                return na if xm < 0 else (n1 if xm < x2 else n2)
            if axis == 1:
                return nh if 0.5 * (y0 + y1) < -h / 2 else ny
            return nz

        for _, curve in model.getEntities(1):
            model.mesh.setTransfiniteCurve(curve, cells_along(curve) + 1)
        for _, surface in model.getEntities(2):
            model.mesh.setTransfiniteSurface(surface)
            model.mesh.setRecombine(2, surface)
        for _, volume in model.getEntities(3):
            model.mesh.setTransfiniteVolume(volume)

        def volumes_in(xmin, xmax):
            eps = 1e-6 * L
            return [t for _, t in model.getEntitiesInBoundingBox(
                xmin - eps, -H - eps, z0 - eps, xmax + eps, h / 2 + eps, z0 + wz + eps, 3)]

        def section_at(x):
            """Facets of the boom section x = const (the arm's face below it is not included)."""
            eps = 1e-6 * L
            return [t for _, t in model.getEntitiesInBoundingBox(
                x - eps, -h / 2 - eps, z0 - eps, x + eps, h / 2 + eps, z0 + wz + eps, 2)]

        model.addPhysicalGroup(3, volumes_in(0, L), BOOM)
        if arm:
            model.addPhysicalGroup(3, volumes_in(-h, 0), ARM)
        for tag, x in ((A1, 0.0), (A2, x2), (TIP, L)):
            model.addPhysicalGroup(2, section_at(x), tag)

        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 0)
        model.mesh.generate(3)
        types = model.mesh.getElementTypes(3)
        if list(types) != [12]:
            raise RuntimeError(f"expected only 27-node hexahedra (gmsh type 12), got types {list(types)}")
        with atomic_path(path, keep_suffix=True) as tmp:      # gmsh picks the format by the suffix
            gmsh.write(str(tmp))
