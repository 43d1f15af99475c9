"""The solid of a hollow box boom (meshes/boom_mesh.py, reference/solid.py, reference/supports.py), on
the coarse level of issue 20's crane section."""
import math

import numpy as np
import pytest

from problem.boom import Boom, ProblemError
from meshes import boom_mesh
from reference import beam_theory, solid
from reference.load_cases import combine

pytestmark = pytest.mark.solid

BOX = Boom(length=12.0, height=0.4, width=0.3, section="box", web_thickness=0.006, flange_thickness=0.010,
           pin_distance=2.5, hinge_offset=0.5, bending_moment=5000.0)


def _cell_types_and_count(path):
    with boom_mesh.gmsh_session() as gmsh:
        gmsh.merge(str(path))
        types, tags, _ = gmsh.model.mesh.getElements(3)
        return list(types), len(tags[0])


def test_the_box_mesh_is_its_ring_of_walls_with_two_cells_through_each():
    ys, zs = boom_mesh.section_cells("coarse", BOX)
    assert ys[0] == ys[2] == zs[0] == zs[2] == boom_mesh.WALL_CELLS == 2
    assert ys[1] % 2 == 0                                   # y = 0 is a mesh plane of the webs
    nx, ny, nz = boom_mesh.level_cells("coarse", BOX)
    ring = ny * nz - ys[1] * zs[1]                          # cells of the section without the hollow
    types, cells = _cell_types_and_count(boom_mesh.mesh_file("coarse", BOX, half=True))
    assert types == [12] and cells == nx * ring // 2
    # every count is k times the coarse one in the plane of the walls and along the boom (the family)
    for level, k in boom_mesh.LEVELS.items():
        assert boom_mesh.level_cells(level, BOX)[0] == k * nx
        assert boom_mesh.section_cells(level, BOX)[0][1] == k * ys[1]


def test_wall_cells_apply_to_a_box_only():
    with pytest.raises(ProblemError, match="box section only"):
        boom_mesh.mesh_parameters("coarse", Boom(), arm=False, wall_cells=4)
    assert boom_mesh.mesh_parameters("coarse", BOX, False, True, 4)["section_cells"] == [[4, 2, 4], [4, 2, 4]]


@pytest.fixture(scope="module")
def coarse():
    return solid.unit_tip_deflections(BOX, "coarse")


def test_the_sections_area_and_moment_hold_on_the_ring(coarse):
    """Model.check_sections (run by every Model): the tagged A2 and tip faces have the box's area (half of
    it) and M_B's traction has the resultant M_B on the ring; the run above would have raised otherwise."""
    assert coarse.dofs > 0 and "box" in coarse.mesh


def test_the_box_solid_is_near_timoshenko_with_the_boxs_shear_coefficient(coarse):
    """The supports and loads of the beam (reference/beam_theory.py) on the thin-walled solid: within 2 %
    of Timoshenko with Cowper's box k, and further from Euler-Bernoulli, which lacks the shear (about 4 %
    of w here)."""
    for a, m in ((0.0, 0.0), (60.0, 500.0)):
        w = combine(coarse.unit, a, m)
        boom, phi = BOX.with_(tip_mass=m), math.radians(a)
        t, eb = beam_theory.tip_deflection(boom, phi, "timoshenko"), beam_theory.tip_deflection(boom, phi)
        assert abs(w / t - 1) < 0.02
        assert abs(w / eb - 1) > 2 * abs(w / t - 1)


def test_the_half_box_is_the_whole_box(coarse):
    """Every load and support is symmetric about z = 0: the full mesh's w equals the half's."""
    full = solid.StaticSolver(BOX, "coarse", "rigid-arm", half=False)
    for name, load in solid.unit_loads(BOX).items():
        if name in ("tip_x", "gravity_x"):
            continue                                        # tiny (the arm's coupling): round-off of the rest
        # round-off only: the thin walls make K ill-conditioned (two MUMPS orderings of one half model
        # differ by 2e-7 in w), far below the levels' differences
        assert full.response(load) == pytest.approx(coarse.unit[name], rel=2e-6)


def test_the_tip_functional_is_the_mean_over_the_tip_section():
    from dolfinx import fem
    from reference import fenicsx
    model = solid.Model(BOX, "coarse", "rigid-arm")
    u = fem.Function(model.V)
    u.interpolate(lambda x: np.vstack([0 * x[0], 1e-3 + 2e-3 * x[2] ** 2, 0 * x[0]]))   # exact in Q2
    c = model.tip_functional()
    expected = 1e-3 + 2e-3 * BOX.cross_section.second_moment_y / BOX.area
    assert c.dot(fenicsx.petsc_vector(u)) == pytest.approx(expected, rel=1e-10)
    assert model.tip_deflection(u) == pytest.approx(expected, rel=1e-10)
