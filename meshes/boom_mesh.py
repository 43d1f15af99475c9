"""The boom as structured 27-node hexahedra (gmsh element type 12), in the boom frame.

Boom frame (BENCHMARK.md sec. 2 and 6): x along the neutral axis from A1 (x = 0) to the tip (x = L),
y along the height h, z along the width w, the section centred on the axis. The box is split at the
A2 cross-section (x = |A1A2|) so that it is a mesh plane; the cells along x are shared between the two
parts in proportion to their lengths.

With `arm=True` the mesh also holds the stiff arm of the "stiff-arm" support (reference/solid.py): a
block x in [-h, 0], y in [-H, h/2] welded to the A1 end face, whose edge x = 0, y = -H is the hinge O.

A hollow box section (problem/section.py) is meshed as its ring of walls: the section is cut at the
walls' inner faces into 3 x 3 blocks (2 x 3 in the half model) of which the middle one, the hollow, is
left out. Each wall has WALL_CELLS cells through its thickness; the webs have an even number of cells
across their height, so that y = 0 (the neutral axis, the stiff-arm support's pin through the webs) is
a mesh plane. The stiff arm's block covers the whole end, hollow included: it closes the box like a thick
end plate.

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

from meshes.gmsh_import import import_gmsh
from problem.files import atomic_path, file_digest, write_text_atomic
from problem.boom import PAPER, Boom, ProblemError
from problem.checks import one_of

GENERATOR_VERSION = 2       # of the rectangle's meshes; a box's parameters carry their own version
BOX_GENERATOR_VERSION = 2   # 2: the graded zone at A1 (A1_ZONE)
CACHE = Path(os.environ.get("BOOMCHECK_MESH_CACHE") or Path(__file__).resolve().parent / "cache")

# A level is a refinement step k of one family of cells defined relative to the boom, so that a level
# means the same resolution on any boom: 2 k cells across the section height h, cells along the axis
# about CELL_ASPECT times as long as they are high, and across the width w 2 k times the whole number
# nearest to w / h (at least 1; even, for the symmetric half). Every count is k times that of level 1,
# so the cell size is proportional to 1 / k, which is what the Richardson extrapolation of
# reference/solid.py assumes. Along the axis the cells are uniform on A1-A2 and on A2-tip, except in
# a zone at A1 (below). For the paper's boom (L = 7.791 m, h = w = 0.1 m) the levels are 136 x 2 x 2,
# 272 x 4 x 4 and 408 x 6 x 6: the uniform family's 131 x 2 x 2, 262 x 4 x 4 (the paper's ABAQUS count,
# 4192 cells) and 393 x 6 x 6 with the zone's 6 k cells in place of the k uniform ones it covers.
LEVELS = {"coarse": 1, "paper": 2, "fine": 3}      # level name -> refinement step k
CELLS_PER_HEIGHT = 2                               # cells across the section height at k = 1
CELL_ASPECT = 1.19                                 # cell length along the axis / cell height
# The zone at A1: the rigid-arm support holds the whole A1 end face (reference/supports.py), so the
# solid's stresses are singular along that face's edges, and with uniform cells that corner, not the
# boom's bending, sets the mesh error of the tip deflection and of the first frequency (docs/design.md). The
# first A1_ZONE section heights from A1 get A1_ZONE_CELLS k cells along the axis, in place of the uniform cells
# they would hold.
A1_ZONE = 0.5                                      # its length along the axis, in section heights h
A1_ZONE_CELLS = 6                                  # its cells along the axis at k = 1
# A box at level k: the same family in the plane of each wall (2 k cells across the webs' inner height h -
# 2 t_f, 2 k times the whole number nearest to (w - 2 t_w) / h across the flanges' inner width, the
# rectangle's count along the axis) and WALL_CELLS cells through every wall at every level. Through a
# wall, the Q2 displacement of two cells already holds the walls' membrane and plate-bending states
# exactly, and a thin wall meshed with 2 k cells through it would cost k^5: at k = 3 the fine level of a
# crane's box would not fit a 2-core machine. The error of that choice is measured, not assumed: the
# campaign's wall check ([reference] check_walls) solves one level again with twice the cells through
# each wall (`wall_cells`).
WALL_CELLS = 2

# Physical group tags.
BOOM, ARM = 1, 2
A1, A2, TIP = 1, 2, 3


def level_cells(level: str, boom: Boom | None = None) -> tuple[int, int, int]:
    """Cell counts (nx, ny, nz) of a named level for `boom` (the paper's boom by default): along the axis,
    across the height and across the width (a box: its walls' cells included, `section_cells`)."""
    one_of(level, LEVELS, "mesh level")
    if boom is None:
        boom = PAPER
    k = LEVELS[level]
    nx = sum(n for _, _, n in axial_cells(level, boom))
    if boom.section == "box":
        ys, zs = section_cells(level, boom)
        return nx, sum(ys), sum(zs)
    nz = CELLS_PER_HEIGHT * max(1, round(boom.width / boom.height))
    return nx, k * CELLS_PER_HEIGHT, k * nz


# The largest mesh a level may have, checked before any work (check_level_size), so that no campaign
# passes its 6 GB budget (issue 30): a solid unit's peak grows with the level's cells (whole section),
# about a quarter of a MB a cell (measured on the family of booms), and 24 000 cells is about 6 GB. The paper
# boom's fine level has 14 688. A level of more (a very slender boom: its cells along the axis grow as L/h) is
# refused with its count; use a coarser level or a stouter boom.
MAX_CELLS = 24_000


def check_level_size(level: str, boom: Boom, wall_cells: int | None = None) -> int:
    """The cells of `level` on `boom` (the whole section), or a ProblemError naming them and MAX_CELLS."""
    nx, ny, nz = level_cells(level, boom)
    if boom.section == "box" and wall_cells is not None and wall_cells != WALL_CELLS:
        ys, zs = section_cells(level, boom, wall_cells)
        ny, nz = sum(ys), sum(zs)
    cells = nx * ny * nz
    if cells > MAX_CELLS:
        raise ProblemError(
            f"level {level!r} of this boom has {nx} x {ny} x {nz} = {cells} cells (L/h = "
            f"{boom.length / boom.height:.3g}), more than the {MAX_CELLS} a solid level may have on this "
            "kind of machine: use a coarser level" + (" or fewer wall_cells" if boom.section == "box" else ""))
    return cells


def axial_cells(level: str, boom: Boom) -> list[tuple[float, float, int]]:
    """The intervals along the axis, [(x_from, x_to, cells)]: the zone at A1, the rest of A1-A2, A2-tip,
    each with k times its count at level 1 (the family above)."""
    k = LEVELS[level]
    nx = max(2, round(CELLS_PER_HEIGHT * boom.length / (CELL_ASPECT * boom.height)))
    n1, n2 = split_cells(nx, boom)
    zone = min(A1_ZONE * boom.height, boom.pin_distance / 2)
    rest = max(1, n1 - round(zone / (boom.pin_distance / n1)))
    return [(0.0, zone, k * A1_ZONE_CELLS), (zone, boom.pin_distance, k * rest),
            (boom.pin_distance, boom.length, k * n2)]


def section_cells(level: str, boom: Boom, wall_cells: int = WALL_CELLS) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """A box's cells across the height (bottom flange, webs, top flange) and across the width (web,
    flanges between the webs, web) at `level` (the family above)."""
    k = LEVELS[level]
    inner_h, inner_w = boom.height - 2 * boom.flange_thickness, boom.width - 2 * boom.web_thickness
    webs = CELLS_PER_HEIGHT * k * max(1, round(inner_h / boom.height))
    flanges = CELLS_PER_HEIGHT * k * max(1, round(inner_w / boom.height))
    return (wall_cells, webs, wall_cells), (wall_cells, flanges, wall_cells)


def split_cells(nx: int, boom: Boom) -> tuple[int, int]:
    """Cells on A1-A2 and on A2-tip, in proportion to the two lengths, at least one each."""
    n1 = min(max(1, round(nx * boom.pin_distance / boom.length)), nx - 1)
    return n1, nx - n1


def arm_cells(ny: int, boom: Boom) -> tuple[int, int]:
    """Cells of the arm: along x (its thickness h) and along y below the boom (H - h/2)."""
    cell = boom.height / ny
    return ny, max(1, math.ceil((boom.hinge_offset - boom.height / 2) / cell))


def mesh_parameters(level: str, boom: Boom, arm: bool, half: bool = False, wall_cells: int = WALL_CELLS) -> dict:
    """Everything that shapes the mesh file; its hash names the cache entry. wall_cells: a box's cells
    through each wall (the wall check's second mesh; a rectangle has none)."""
    nx, ny, nz = level_cells(level, boom)
    box = boom.section == "box"
    if not box and wall_cells != WALL_CELLS:
        raise ProblemError("wall_cells applies to a box section only")
    if isinstance(wall_cells, bool) or not isinstance(wall_cells, int) or wall_cells < 1:
        raise ProblemError(f"wall_cells must be a whole number of cells, at least 1, got {wall_cells!r}")
    if box:
        ys, zs = section_cells(level, boom, wall_cells)
        ny, nz = sum(ys), sum(zs)
    if half:
        if nz % 2:
            raise ProblemError(f"level {level!r} has {nz} cells across the width: the symmetric half "
                               "needs an even count (a mesh plane at z = 0)")
        nz //= 2
    if arm and boom.hinge_offset <= boom.height / 2:
        raise ProblemError(
            f"hinge_offset ({boom.hinge_offset} m) must exceed half the height ({boom.height / 2} m) "
            "for a meshed arm: the hinge O lies below the section")
    params = {"version": GENERATOR_VERSION, "level": level, "cells": [nx, ny, nz],
              "axial": [list(interval) for interval in axial_cells(level, boom)],
              "length": boom.length, "height": boom.height, "width": boom.width,
              "pin_distance": boom.pin_distance, "hinge_offset": boom.hinge_offset if arm else None,
              "arm": arm} | ({"half": True} if half else {})
    if box:
        params |= {"version": BOX_GENERATOR_VERSION, "section": "box", "web_thickness": boom.web_thickness,
                   "flange_thickness": boom.flange_thickness, "section_cells": [list(ys), list(zs)]}
    return params


def generator_digest() -> bytes:
    """SHA-256 of this module's source: part of every mesh file's key (mesh_file)."""
    return hashlib.sha256(Path(__file__).read_bytes()).digest()


def digest_file(path: Path) -> Path:
    """The file beside a generated mesh holding its SHA-256 (written by _generate)."""
    return path.with_name(path.name + ".sha256")


def intact(path: Path) -> bool:
    """Whether a cached mesh is the one this generator wrote: its SHA-256 is the one written beside it (a
    mesh edited, truncated or copied in without it is not, and is generated again)."""
    try:
        return path.is_file() and digest_file(path).read_text().strip() == file_digest(path)
    except (OSError, UnicodeDecodeError):
        return False


def mesh_key(params: dict) -> str:
    """The key in a mesh file's name: its parameters and this generator's own code (its every line, not a
    version bumped by hand), so that an edit of the generator makes a new mesh."""
    return hashlib.sha1(json.dumps(params, sort_keys=True).encode() + generator_digest()).hexdigest()[:12]


def mesh_file(level: str, boom: Boom, arm: bool = False, half: bool = False, wall_cells: int = WALL_CELLS) -> Path:
    """Path of the .msh file of `level` for `boom`, generated on rank 0 if it is not cached.

    half: only z >= 0 (the level's cells across the width halved), for the symmetric half model of
    reference/solid.py (every load and support of the rigid-arm boom is symmetric about z = 0).
    wall_cells: a box's cells through each wall (WALL_CELLS; more for the wall check)."""
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    params = mesh_parameters(level, boom, arm, half, wall_cells)
    key = mesh_key(params)
    nx, ny, nz = params["cells"]
    box = "-box" if boom.section == "box" else ""
    path = CACHE / f"boom-{level}-{nx}x{ny}x{nz}{box}{'-arm' if arm else ''}{'-half' if half else ''}-{key}.msh"
    error = None
    if comm.rank == 0 and not intact(path):         # missing, or changed since it was written: made anew
        try:
            _generate(path, boom, params, arm, half)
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
    no such argument (import_gmsh undoes what its import does)."""
    gmsh = import_gmsh()

    quiet = {"interruptible": False} if "interruptible" in inspect.signature(gmsh.initialize).parameters else {}
    gmsh.initialize(["-noenv"], readConfigFiles=False, **quiet)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        yield gmsh
    finally:
        gmsh.finalize()


def _intervals(breaks, counts):
    """[(lo, hi, cells), ...] of consecutive breaks."""
    return [(lo, hi, n) for lo, hi, n in zip(breaks[:-1], breaks[1:], counts)]


def _grid(boom: Boom, params: dict, arm: bool, half: bool):
    """The blocks of the mesh on one grid: the intervals along x, y and z with their cell counts, and the
    (i, j, k) of the blocks that are material, in the order they are built (the boom's, then the arm's)."""
    h, w, H = boom.height, boom.width, boom.hinge_offset
    _, ny, nz = params["cells"]
    xs = [tuple(interval) for interval in params["axial"]]
    if boom.section == "box":
        (yf, yw, _), (zw, zf, _) = params["section_cells"]
        tf, tw = boom.flange_thickness, boom.web_thickness
        ys = _intervals([-h / 2, -h / 2 + tf, h / 2 - tf, h / 2], [yf, yw, yf])
        zs = (_intervals([0.0, w / 2 - tw, w / 2], [zf // 2, zw]) if half
              else _intervals([-w / 2, -w / 2 + tw, w / 2 - tw, w / 2], [zw, zf, zw]))
        hollow = (1, 0 if half else 1)                      # the (y, z) block of the hollow
    else:
        ys = _intervals([-h / 2, h / 2], [ny])
        zs = _intervals([0.0, w / 2] if half else [-w / 2, w / 2], [nz])
        hollow = None
    blocks = [(i, j, k) for i in range(len(xs)) for j in range(len(ys)) for k in range(len(zs))
              if (j, k) != hollow]
    if arm:                                                  # x in [-h, 0]: over the whole end, then below it
        na, nh = arm_cells(ny, boom)
        xs = [(-h, 0.0, na)] + xs
        blocks = [(i + 1, j, k) for i, j, k in blocks] + [(0, j, k) for j in range(len(ys)) for k in range(len(zs))]
        ys = ys + [(-H, -h / 2, nh)]
        blocks += [(0, len(ys) - 1, k) for k in range(len(zs))]
    return xs, ys, zs, blocks


def _generate(path: Path, boom: Boom, params: dict, arm: bool, half: bool = False) -> None:
    """Build the blocks, fragment them into one conforming model, mesh transfinitely, write atomically."""
    L, h = boom.length, boom.height
    xs, ys, zs, blocks = _grid(boom, params, arm, half)
    box = boom.section == "box"
    with gmsh_session() as gmsh:
        gmsh.model.add("boom")
        occ = gmsh.model.occ
        tags = [occ.addBox(xs[i][0], ys[j][0], zs[k][0], xs[i][1] - xs[i][0], ys[j][1] - ys[j][0],
                           zs[k][1] - zs[k][0]) for i, j, k in blocks]
        occ.fragment([(3, tags[0])], [(3, t) for t in tags[1:]])
        occ.synchronize()
        model = gmsh.model
        eps = 1e-6 * L

        def cells_in(intervals, centre):
            return next(n for lo, hi, n in intervals if lo - eps <= centre <= hi + eps)

        def cells_along(curve):
            """Transfinite count of a straight curve: the cells of the grid interval it spans."""
            x0, y0, z0, x1, y1, z1 = model.getBoundingBox(1, curve)
            extent = [x1 - x0, y1 - y0, z1 - z0]
            axis = extent.index(max(extent))
            centre = 0.5 * ([x0, y0, z0][axis] + [x1, y1, z1][axis])
            return cells_in((xs, ys, zs)[axis], centre)

        for _, curve in model.getEntities(1):
            model.mesh.setTransfiniteCurve(curve, cells_along(curve) + 1)
        for _, surface in model.getEntities(2):
            model.mesh.setTransfiniteSurface(surface)
            model.mesh.setRecombine(2, surface)
        for _, volume in model.getEntities(3):
            model.mesh.setTransfiniteVolume(volume)

        y_low, y_high = min(lo for lo, _, _ in ys), max(hi for _, hi, _ in ys)
        z_low, z_high = zs[0][0], zs[-1][1]

        def volumes_in(xmin, xmax):
            return [t for _, t in model.getEntitiesInBoundingBox(
                xmin - eps, y_low - eps, z_low - eps, xmax + eps, y_high + eps, z_high + eps, 3)]

        def in_walls(surface):
            """A face of the section x = const lies in the walls, not across the hollow (the arm's end plate
            closes the hollow at x = 0)."""
            if not box:
                return True
            _, y0, z0, _, y1, z1 = model.getBoundingBox(2, surface)
            yc, zc = 0.5 * (y0 + y1), 0.5 * (z0 + z1)
            return not (abs(yc) < h / 2 - boom.flange_thickness and abs(zc) < boom.width / 2 - boom.web_thickness)

        def section_at(x):
            """Facets of the boom section x = const (the arm's face below it is not included)."""
            return [t for _, t in model.getEntitiesInBoundingBox(
                x - eps, -h / 2 - eps, z_low - eps, x + eps, h / 2 + eps, z_high + eps, 2) if in_walls(t)]

        model.addPhysicalGroup(3, volumes_in(0, L), BOOM)
        if arm:
            model.addPhysicalGroup(3, volumes_in(-h, 0), ARM)
        for tag, x in ((A1, 0.0), (A2, boom.pin_distance), (TIP, L)):
            model.addPhysicalGroup(2, section_at(x), tag)

        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 0)
        model.mesh.generate(3)
        types = model.mesh.getElementTypes(3)
        if list(types) != [12]:
            raise RuntimeError(f"expected only 27-node hexahedra (gmsh type 12), got types {list(types)}")
        with atomic_path(path, keep_suffix=True) as tmp:      # gmsh picks the format by the suffix
            gmsh.write(str(tmp))
        write_text_atomic(digest_file(path), file_digest(path) + "\n")   # what mesh_file checks on every use
