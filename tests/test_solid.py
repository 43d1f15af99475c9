"""The 3D solid reference (reference/solid.py, meshes/boom_mesh.py), on the coarse level.

Run: cd /work/main && .venv/bin/python -m pytest tests/test_solid.py
"""
import json
import math

import pytest

from problem.boom import PAPER_ANGLES_DEG, PAPER_TIP_MASSES, Boom, ProblemError
from meshes import boom_mesh
from reference import solid
from tests.cli import run_job

pytestmark = pytest.mark.solid

PAPER = Boom()


def test_mesh_is_27_node_hexahedra_with_a2_plane():
    """Coarse mesh: only gmsh type 12, 136 x 2 x 2 cells (meshes/boom_mesh.py), the A2 group is 2 x 2 quads
    at x = |A1A2|, and the zone at A1 (6 cells in its first 0.05 m) is in the mesh."""
    import gmsh
    path = boom_mesh.mesh_file("coarse", PAPER)
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.merge(str(path))
        types, tags, _ = gmsh.model.mesh.getElements(3)
        assert list(types) == [12] and len(tags[0]) == 136 * 2 * 2
        _, coords, _ = gmsh.model.mesh.getNodes(-1, -1)
        xs = sorted({round(x, 9) for x in coords[0::3]})          # the grid's x planes and mid-planes
        assert [x for x in xs if x <= 0.05 + 1e-9] == [round(i * 0.05 / 12, 9) for i in range(13)]
        a2 = gmsh.model.getEntitiesForPhysicalGroup(2, boom_mesh.A2)
        for surface in a2:
            x0, _, _, x1, _, _ = gmsh.model.getBoundingBox(2, surface)
            assert abs(x0 - PAPER.pin_distance) < 1e-6 and abs(x1 - PAPER.pin_distance) < 1e-6
        quads = sum(len(gmsh.model.mesh.getElements(2, s)[1][0]) for s in a2)
        assert quads == 2 * 2
    finally:
        gmsh.finalize()
    assert boom_mesh.level_cells("paper", PAPER) == (272, 4, 4)


def test_mesh_cache_follows_parameters():
    """Another A2 position is another cache entry; the same parameters find the same file."""
    moved = PAPER.with_(pin_distance=2.0)
    assert boom_mesh.mesh_file("coarse", moved) != boom_mesh.mesh_file("coarse", PAPER)
    assert boom_mesh.mesh_file("coarse", PAPER) == boom_mesh.mesh_file("coarse", PAPER)
    assert boom_mesh.split_cells(131, moved) == (34, 97)  # 131 * 2.0 / 7.791 = 33.6


def test_cantilever_against_timoshenko():
    """Clamped at x = 0, solid vs Timoshenko beam theory for a tip load P and the moment M_B at A2.

    Tip load: w = P L^3 / (3 E I) + P L / (kappa G A), kappa = 10 (1 + nu) / (12 + 11 nu) (Cowper 1966,
    rectangle). Moment M at x2: w = M x2^2 / (2 E I) + M x2 (L - x2) / (E I) (Euler-Bernoulli; no shear).
    Tolerance 0.3 %: the shear term is only 0.013 % of the tip-load deflection (L / h = 78), so what
    separates the two models is (a) the coarse mesh (0.03 % from coarse to paper in this case) and
    (b) the 3D end effect that beam theory ignores: the clamped face stops the section's Poisson
    contraction, which stiffens a zone of length ~h at the root where the moment is largest; this is
    of order nu^2 (h / L) x (a fraction) ~ 0.1 %, and the solid must be the stiffer model.
    """
    b = PAPER
    E, nu, L, x2, I, A = b.youngs_modulus, b.poisson_ratio, b.length, b.pin_distance, b.second_moment, b.area
    G, kappa = E / (2 * (1 + nu)), 10 * (1 + nu) / (12 + 11 * nu)
    unit = solid.unit_tip_deflections(b, "coarse", "clamped").unit
    P = -b.gravity  # the unit case tip_y is 1 kg's weight along -y
    timoshenko = P * L ** 3 / (3 * E * I) + P * L / (kappa * G * A)
    moment = b.bending_moment * x2 ** 2 / (2 * E * I) + b.bending_moment * x2 * (L - x2) / (E * I)
    for w, beam in ((unit["tip_y"], timoshenko), (unit["moment"], moment)):
        assert abs(w - beam) / abs(beam) < 3e-3
        assert abs(w) < abs(beam)
    assert abs(unit["tip_x"]) < 1e-9 * abs(unit["tip_y"])  # an axial load does not bend the cantilever


def test_support_realizations_agree():
    """Exact rigid arm + mean-displacement pin vs meshed 1000 E arm + line pin: within 0.1 % (sec. 6)."""
    cases = (PAPER_ANGLES_DEG, PAPER_TIP_MASSES)
    exact = solid.static_tip_deflections(PAPER, "coarse", *cases, support="rigid-arm")
    meshed = solid.static_tip_deflections(PAPER, "coarse", *cases, support="stiff-arm")
    for case, w in exact.deflections.items():
        assert abs(meshed[case] - w) / abs(w) < 1e-3
    assert exact[(0.0, 0.0)] < 0 and exact[(0.0, 50.0)] < exact[(0.0, 0.0)]  # the tip mass pulls down


def test_the_stiff_arm_on_the_half_model_is_the_whole_one():
    """The meshed arm and the line pin are symmetric about z = 0 like every load, so the stiff-arm support is
    solved on the half model (reference.HALF_SUPPORTS; about half the memory of the whole section): w of every
    unit case equals the whole section's to LU round-off of the arm's 1000 E (seen 6e-8 here, 2e-5 on a box)."""
    load = solid.case_load(PAPER, math.radians(30.0), 50.0)
    half = solid.StaticSolver(PAPER, "coarse", "stiff-arm")
    full = solid.StaticSolver(PAPER, "coarse", "stiff-arm", half=False)
    assert half.model.half and half.model.dofs < 0.7 * full.model.dofs
    assert half.response(load) == pytest.approx(full.response(load), rel=1e-6)


@pytest.mark.parametrize("support", ["rigid-arm", "stiff-arm"])
def test_superposition_equals_direct_solve(support):
    """The unit cases combined with sin/cos phi and m equal one solve of rho g_local, m g_local, M_B."""
    combined = solid.static_tip_deflections(PAPER, "coarse", [45.0], [50.0], support=support)[(45.0, 50.0)]
    direct = solid.direct_tip_deflection(PAPER, "coarse", 45.0, 50.0, support=support)
    assert abs(combined - direct) < 1e-9 * abs(direct)


def test_rigid_arm_constraints_hold():
    """The superposed field has no moment at the hinge O and zero mean displacement of the A2 section.

    Hinge moment from the reactions r = K u - F (K without boundary conditions) on the A1 face, paired
    with the arm's virtual rotation e_z x (X - O); compared with the load's own moment about O.
    """
    from reference import fenicsx

    solver = solid.StaticSolver(PAPER, "coarse", "rigid-arm")
    arm = solver.solid.supported
    F = solver.solid.load_vector(solid.case_load(PAPER, math.radians(30.0), 50.0))
    u = solver.solid.solve(F)
    _, Fx, Fy = arm.solve(F, arm.new_vector())
    external = F.copy()  # the loads and the pin forces at A2
    external.axpy(Fx, arm.G[0])
    external.axpy(Fy, arm.G[1])
    K = fenicsx.assemble_matrix(solver.solid.a_form)
    reaction = K * fenicsx.petsc_vector(u) - external  # nonzero on the A1 face only (equilibrium elsewhere)
    rotation = arm.u_theta              # e_z x (X - O) on the A1 face
    # exact in exact arithmetic; K u - F cancels to the round-off of K u, whose entries on the short cells
    # of the zone at A1 (meshes/boom_mesh.py) are the largest: a wrong arm (a moment at O) is O(1) here
    assert abs(reaction.dot(rotation)) < 1e-7 * abs(F.dot(rotation))
    for G in arm.G:  # G . u = mean displacement over A2 (G: 1 N spread uniformly)
        assert abs(G.dot(fenicsx.petsc_vector(u))) < 1e-8 * abs(solver.model.tip_deflection(u))


@pytest.mark.mpi
def test_serial_equals_two_ranks(tmp_path):
    """mpirun -n 2 gives the serial tip deflections to solver precision (ghosts filtered, point allreduced):
    a linear static case and the stiff-arm nonlinear solid (a "convergence" job, at 60 deg and 50 kg), and
    the campaign's nonlinear solid on two cases (a "nonlinear" job: reference/nonlinear.py, whose Anderson
    step sums over the ranks), as the campaign runs them under [reference] ranks.

    Solver precision: K of this slender boom (L / h = 78) is ill-conditioned, so LU in another ordering
    changes w in the 9th-10th digit (iterative refinement does not improve the forward error). The
    bound 1e-7 is far above that and far below the discretization error estimate of the paper level
    (the report's); a ghost counted twice or a lost facet would be O(1e-2).
    """
    from reference import nonlinear
    job = {"kind": "convergence", "levels": ["coarse"], "level": "coarse", "angles_deg": [60],
           "tip_masses": [50], "nonlinear_level": "coarse", "cache": False, "output": str(tmp_path / "two.json")}
    result = run_job(job, tmp_path, ranks=2)
    assert result.returncode == 0, result.stderr
    parallel = {(c["angle_deg"], c["tip_mass"]): c for c in json.loads((tmp_path / "two.json").read_text())["cases"]}
    job = {"kind": "nonlinear", "level": "coarse", "angles_deg": [0, 60], "tip_masses": [50],
           "output": str(tmp_path / "nonlinear.json")}
    result = run_job(job, tmp_path, ranks=2, name="nonlinear-job.json")
    assert result.returncode == 0, result.stderr
    campaigns = {(c["angle_deg"], c["tip_mass"]): c["w"]
                 for c in json.loads((tmp_path / "nonlinear.json").read_text())["cases"]}
    serial = solid.static_tip_deflections(PAPER, "coarse", [0.0, 60.0], [50.0])
    stiff_arm = solid.nonlinear_tip_deflections(PAPER, "coarse", [60.0], [50.0])
    campaigns_serial = {(c["angle_deg"], c["tip_mass"]): c["w"]
                        for c in nonlinear.tip_deflections(PAPER, "coarse", [0.0, 60.0], [50.0])["cases"]}
    assert set(parallel) == {(60.0, 50.0)} and set(campaigns) == set(campaigns_serial) == set(serial.deflections)
    for case, w in serial.deflections.items():
        if case in parallel:                   # the stiff-arm solid on the case the nonlinearity moves most
            assert abs(parallel[case]["w"]["coarse"] - w) < 1e-7 * abs(w)
            assert abs(parallel[case]["nonlinear"] - stiff_arm[case]) < 1e-7 * abs(w)
        assert abs(campaigns[case] - campaigns_serial[case]) < 1e-7 * abs(w)


def test_nonlinear_tends_to_linear_for_small_loads():
    """St. Venant-Kirchhoff with all loads / 1000 equals the linear model (same supports) to O(load)."""
    light = PAPER.with_(gravity=PAPER.gravity / 1000, bending_moment=PAPER.bending_moment / 1000)
    linear = solid.static_tip_deflections(light, "coarse", [60.0], [50.0], support="stiff-arm")[(60.0, 50.0)]
    nonlinear = solid.nonlinear_tip_deflections(light, "coarse", [60.0], [50.0])[(60.0, 50.0)]
    # the full load's gap is 1.7 % at 60 deg, 50 kg; it scales with the load
    assert abs(nonlinear - linear) / abs(linear) < 1e-4


def test_bad_input_gives_a_clear_one_line_error(tmp_path):
    """The API refuses bad input with a ProblemError naming it (the command line's refusals:
    tests/test_reference_jobs.py)."""
    with pytest.raises(ProblemError, match="valid levels are"):
        boom_mesh.mesh_file("finest", PAPER)
    with pytest.raises(ProblemError, match="does not exist"):
        solid.read_mesh(tmp_path / "missing.msh")
    with pytest.raises(ProblemError, match="tip mass"):
        solid.static_tip_deflections(PAPER, "coarse", [0.0], [-1.0])
