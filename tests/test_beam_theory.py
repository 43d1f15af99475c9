"""Tests of reference/beam_theory.py: textbook limits, statics, linearity, and a finite-element check.

Textbook formulas used (small-deflection Euler-Bernoulli):
- Overhanging beam, span l, overhang c, uniform load w on span and overhang, deflection of the free
  end: w c (4 c^2 l - l^3 + 3 c^3)/(24 EI); concentrated load P at the free end: P c^2 (l + c)/(3 EI).
  AISC Steel Construction Manual, "Beam Diagrams and Formulas", cases 24 and 26.
- Simple beam with a couple M at one end: rotation there M l/(3 EI) (Roark's Formulas for Stress and
  Strain, Table 8.1, "end couple"); one end fixed and the other simply supported (propped cantilever):
  rotation at the supported end M l/(4 EI) for a couple there and w l^3/(48 EI) for a uniform load w
  (slope-deflection method: member stiffness 4EI/l with far end fixed, fixed-end moment w l^2/12).
- Cantilever of length L: q L^4/(8 EI) + P L^3/(3 EI), plus (q L^2/2 + P L)/(k G A) for Timoshenko
  (Timoshenko & Gere, Mechanics of Materials; the shear term as in Timoshenko & Goodier sec. 124).
- Cowper's shear coefficient of a rectangle, 10(1+nu)/(12+11nu): 5/6 at nu = 0, 0.850 at nu = 0.3
  (Cowper, J. Appl. Mech. 33 (1966), Table 1).
"""
import math

import numpy as np
import pytest

from problem.boom import PAPER, Boom, ProblemError
from reference import beam_theory
from reference.beam_theory import deflection_curve, reactions, tip_deflection

ANGLES = [math.radians(d) for d in (0.0, 15.0, 30.0, 45.0, 60.0)]
EI = PAPER.youngs_modulus * PAPER.second_moment
WEIGHT = PAPER.density * PAPER.area * PAPER.gravity          # N/m


def kGA(boom, nu, k=None):
    k = 10 * (1 + nu) / (12 + 11 * nu) if k is None else k
    return k * boom.youngs_modulus / (2 * (1 + nu)) * boom.area


# --- an independent finite-element solution of the same supported structure ------------------------
def fe_solution(boom, phi, shear_stiffness=math.inf, n_span=4, n_overhang=12):
    """Frame elements (axial bar + exact two-node Timoshenko/Hermite beam, Przemieniecki's stiffness
    with Phi = 12 EI/(kGA l^2): reference.beam_theory.frame_model, its K and supports' rows C), dofs
    (u, v, theta) a node, supports by Lagrange multipliers. With exact element stiffness and the exact
    fixed-end loads (q l/2, q l^2/12 for Timoshenko too), nodal values are exact: an independent check of
    the closed form. Returns nodes x, nodal v, reactions (O_x, O_y, A2_x, A2_y)."""
    from reference.beam_theory import Stiffness, frame_model
    E, A, I, L, a = boom.youngs_modulus, boom.area, boom.second_moment, boom.length, boom.pin_distance
    x = np.concatenate([np.linspace(0, a, n_span + 1), np.linspace(a, L, n_overhang + 1)[1:]])
    K, _, C = frame_model(boom, Stiffness(E * A, E * I, 1.0 / shear_stiffness), x)
    K = K.toarray()
    weight = boom.density * A * boom.gravity
    q_x, q_y = -weight * math.sin(phi), -weight * math.cos(phi)
    n = 3 * len(x)
    f = np.zeros(n)
    for e in range(len(x) - 1):
        l = x[e + 1] - x[e]
        bend, axial = [3 * e + 1, 3 * e + 2, 3 * e + 4, 3 * e + 5], [3 * e, 3 * e + 3]
        f[bend] += q_y * np.array([l / 2, l ** 2 / 12, l / 2, -l ** 2 / 12])
        f[axial] += q_x * l / 2
    tip, pin = 3 * (len(x) - 1), 3 * n_span
    f[tip:tip + 2] += -boom.tip_mass * boom.gravity * np.array([math.sin(phi), math.cos(phi)])
    f[pin + 2] += boom.bending_moment
    # C rows: u(0) + H theta(0) = 0 (O cannot move along x), v(0) = 0, u(a) = v(a) = 0
    sol = np.linalg.solve(np.block([[K, C.T], [C, np.zeros((4, 4))]]), np.concatenate([f, np.zeros(4)]))
    # K d + C^T lambda = f: the supports' generalized forces are -C^T lambda; row 0 is a force along x at O
    return x, sol[1:n:3], -sol[n:]


@pytest.mark.parametrize("theory, nu", [("euler-bernoulli", None), ("timoshenko", 0.3), ("timoshenko", 0.0)])
@pytest.mark.parametrize("tip_mass", [0.0, 50.0])
def test_closed_form_matches_finite_elements(theory, nu, tip_mass):
    boom = PAPER.with_(tip_mass=tip_mass)
    GA_s = math.inf if theory == "euler-bernoulli" else kGA(boom, nu)
    for phi in ANGLES:
        x, v_fe, r_fe = fe_solution(boom, phi, GA_s)
        w = tip_deflection(boom, phi, theory, nu=nu)
        assert w == pytest.approx(v_fe[-1], rel=1e-6)
        np.testing.assert_allclose(deflection_curve(boom, phi, x, theory, nu=nu), v_fe,
                                   rtol=1e-6, atol=1e-6 * abs(w))
        np.testing.assert_allclose(reactions(boom, phi, theory, nu=nu), r_fe,
                                   rtol=1e-6, atol=1e-6 * np.abs(r_fe).max())


def test_finite_elements_agree_on_a_different_boom():
    """A variant with long arm, short span and a heavy tip, so that H and the axial coupling matter more."""
    boom = PAPER.with_(hinge_offset=0.05, pin_distance=3.0, tip_mass=200.0, bending_moment=-5000.0)
    for phi in ANGLES:
        _, v_fe, r_fe = fe_solution(boom, phi, kGA(boom, 0.3))
        assert tip_deflection(boom, phi, "timoshenko", nu=0.3) == pytest.approx(v_fe[-1], rel=1e-6)
        np.testing.assert_allclose(reactions(boom, phi, "timoshenko", nu=0.3), r_fe,
                                   rtol=1e-6, atol=1e-6 * np.abs(r_fe).max())


# --- textbook limits --------------------------------------------------------------------------------
def test_small_hinge_offset_is_the_overhanging_beam():
    """H -> 0 at phi = 0: overhanging beam (AISC cases 24, 26; Roark's end couple)."""
    boom = PAPER.with_(hinge_offset=1e-9, tip_mass=0.0)
    l, c, P, M = boom.pin_distance, boom.overhang, 50.0 * PAPER.gravity, boom.bending_moment
    w_gravity = -WEIGHT * c * (4 * c ** 2 * l - l ** 3 + 3 * c ** 3) / (24 * EI)
    w_tip = -P * c ** 2 * (l + c) / (3 * EI)
    w_couple = c * M * l / (3 * EI)
    assert tip_deflection(boom.with_(bending_moment=0.0), 0.0) == pytest.approx(w_gravity, rel=1e-7)
    assert tip_deflection(boom.with_(gravity=0.0), 0.0) == pytest.approx(w_couple, rel=1e-7)
    with_mass = boom.with_(tip_mass=50.0, bending_moment=0.0)
    assert tip_deflection(with_mass, 0.0) == pytest.approx(w_gravity + w_tip, rel=1e-7)


def test_stiff_arm_is_the_propped_cantilever_with_overhang():
    """H -> infinity at phi = 0: the arm and the span's axial stiffness clamp A1 (rotational spring
    H^2 EA/a), leaving a propped cantilever with an overhang: theta_a = M_a l/(4EI) + w l^3/(48EI)."""
    boom = PAPER.with_(hinge_offset=1e3, tip_mass=50.0)
    l, c, P = boom.pin_distance, boom.overhang, 50.0 * boom.gravity
    M_a = -WEIGHT * c ** 2 / 2 - P * c + boom.bending_moment
    theta_a = M_a * l / (4 * EI) + WEIGHT * l ** 3 / (48 * EI)
    w = theta_a * c - WEIGHT * c ** 4 / (8 * EI) - P * c ** 3 / (3 * EI)
    assert tip_deflection(boom, 0.0) == pytest.approx(w, rel=1e-7)
    # the paper's arm already is nearly that stiff (spring 12 H^2/h^2 ~ 104 EI/a against the span's 4 EI/a)
    assert tip_deflection(PAPER.with_(tip_mass=50.0), 0.0) == pytest.approx(w, rel=0.01)
    assert tip_deflection(PAPER.with_(tip_mass=50.0), 0.0) != pytest.approx(w, rel=1e-3)


@pytest.mark.parametrize("theory, nu", [("euler-bernoulli", None), ("timoshenko", 0.3), ("timoshenko", 0.0)])
def test_pin_at_the_hinge_end_is_the_cantilever(theory, nu):
    """a -> 0: A2 next to A1 clamps the boom; the couple at the root does nothing."""
    L, P = PAPER.length, 50.0 * PAPER.gravity
    boom = PAPER.with_(pin_distance=1e-6, tip_mass=50.0)
    shear = 0.0 if theory == "euler-bernoulli" else 1.0 / kGA(boom, nu)
    for phi in ANGLES:
        q, F = WEIGHT * math.cos(phi), P * math.cos(phi)
        w = -q * L ** 4 / (8 * EI) - F * L ** 3 / (3 * EI) - (q * L ** 2 / 2 + F * L) * shear
        assert tip_deflection(boom, phi, theory, nu=nu) == pytest.approx(w, rel=1e-5)


# --- statics, linearity, Timoshenko limit -----------------------------------------------------------
@pytest.mark.parametrize("theory", ["euler-bernoulli", "timoshenko"])
def test_reactions_balance_the_loads(theory):
    boom = PAPER.with_(tip_mass=50.0)
    L, a, H, P = boom.length, boom.pin_distance, boom.hinge_offset, 50.0 * boom.gravity
    for phi in ANGLES:
        s, c = math.sin(phi), math.cos(phi)
        r = reactions(boom, phi, theory)
        loads_x, loads_y = -(WEIGHT * L + P) * s, -(WEIGHT * L + P) * c
        assert r.O_x + r.A2_x + loads_x == pytest.approx(0.0, abs=1e-9 * abs(loads_y))
        assert r.O_y + r.A2_y + loads_y == pytest.approx(0.0, abs=1e-9 * abs(loads_y))
        # moments about O = (0, -H): a force F at (x, y) gives x F_y - (y + H) F_x
        moment = (a * r.A2_y - H * r.A2_x - WEIGHT * c * L ** 2 / 2 + H * WEIGHT * s * L
                  - L * P * c + H * P * s + boom.bending_moment)
        assert moment == pytest.approx(0.0, abs=1e-9 * WEIGHT * L ** 2)
        # the axial force is shared: neither support takes all of it
        assert r.O_x != pytest.approx(0.0, abs=1.0) and r.A2_x != pytest.approx(0.0, abs=1.0)


@pytest.mark.parametrize("theory", ["euler-bernoulli", "timoshenko"])
def test_superposition_of_gravity_tip_mass_and_couple(theory):
    boom = PAPER.with_(tip_mass=50.0)
    gravity_only = boom.with_(tip_mass=0.0, bending_moment=0.0)
    couple_only = boom.with_(gravity=0.0)
    tip_only = boom.with_(density=1e-300, bending_moment=0.0)
    for phi in ANGLES:
        parts = [tip_deflection(b, phi, theory) for b in (gravity_only, couple_only, tip_only)]
        assert min(abs(p) for p in parts) > 1e-4
        assert tip_deflection(boom, phi, theory) == pytest.approx(sum(parts), rel=1e-12)
        doubled = boom.with_(gravity=2 * boom.gravity, bending_moment=2 * boom.bending_moment)
        assert tip_deflection(doubled, phi, theory) == pytest.approx(
            2 * tip_deflection(boom, phi, theory), rel=1e-12)


def test_timoshenko_tends_to_euler_bernoulli_as_shear_stiffness_grows():
    boom = PAPER.with_(tip_mass=50.0)
    for phi in ANGLES:
        eb = tip_deflection(boom, phi)
        excess = [tip_deflection(boom, phi, "timoshenko", shear_coefficient=k) - eb for k in (1.0, 1e3, 1e6)]
        assert excess[0] < 0.0                                     # shear only adds flexibility
        assert abs(excess[2]) < 1e-8 * abs(eb)
        assert excess[1] * 1e3 == pytest.approx(excess[0], rel=1e-2)  # first order in 1/(kGA)


def test_shear_coefficient_default_and_override():
    # Cowper 1966, Table 1, rectangle: 10 (1 + nu) / (12 + 11 nu)
    assert PAPER.cross_section.shear_coefficient(0.0) == pytest.approx(5 / 6, rel=1e-15)
    assert PAPER.cross_section.shear_coefficient(0.3) == pytest.approx(0.850, abs=5e-4)
    boom = PAPER.with_(tip_mass=50.0)
    assert tip_deflection(boom, 0.3, "timoshenko") == tip_deflection(boom, 0.3, "timoshenko", nu=0.3)
    assert tip_deflection(boom, 0.3, "timoshenko", nu=0.0) == tip_deflection(
        boom, 0.3, "timoshenko", nu=0.0, shear_coefficient=5 / 6)
    assert tip_deflection(boom, 0.3, "timoshenko", nu=0.3, shear_coefficient=5 / 6) != tip_deflection(
        boom, 0.3, "timoshenko", nu=0.3)


def test_deflection_curve_meets_the_supports_and_the_tip():
    boom = PAPER.with_(tip_mass=50.0)
    a, L = boom.pin_distance, boom.length
    for theory in ("euler-bernoulli", "timoshenko"):
        v = deflection_curve(boom, 0.5, [0.0, a, L], theory)
        assert v[0] == 0.0 and v[1] == pytest.approx(0.0, abs=1e-15)
        assert v[2] == tip_deflection(boom, 0.5, theory)
        near = deflection_curve(boom, 0.5, [a - 1e-7, a + 1e-7], theory)
        assert abs(near[1] - near[0]) < 1e-9


def test_bad_input_is_refused():
    with pytest.raises(ProblemError, match="theory"):
        tip_deflection(PAPER, 0.0, "bernoulli")
    with pytest.raises(ProblemError, match="nu"):
        tip_deflection(PAPER, 0.0, "timoshenko", nu=0.5)
    with pytest.raises(ProblemError, match="shear_coefficient"):
        tip_deflection(PAPER, 0.0, "timoshenko", shear_coefficient=0.0)
    with pytest.raises(ProblemError, match="x must lie"):
        deflection_curve(PAPER, 0.0, [PAPER.length + 1e-3])
    with pytest.raises(ProblemError):
        tip_deflection(PAPER, 30.0)   # degrees by mistake


def test_natural_frequencies_of_the_pinned_span_and_their_convergence():
    """A hinge arm of 1e-6 L and the pin at the tip end leave a beam pinned at both ends: f1 = (pi / 2)
    sqrt(EI / (rho A)) / a^2 (Euler-Bernoulli); Timoshenko is lower; the default mesh is within 1e-5 of
    twice as many elements (order 4)."""
    from reference.beam_theory import natural_frequencies
    boom = PAPER.with_(hinge_offset=1e-6 * PAPER.length, pin_distance=0.999 * PAPER.length, bending_moment=0.0)
    a = boom.pin_distance
    exact = math.pi / 2 * math.sqrt(EI / (boom.density * boom.area)) / a ** 2
    f_eb = natural_frequencies(boom)[0]
    assert f_eb == pytest.approx(exact, rel=2e-3)          # the 0.1 % overhang's mass and stiffness
    assert natural_frequencies(boom, "timoshenko")[0] < f_eb
    fine = natural_frequencies(PAPER, "timoshenko", elements=320)[0]
    assert abs(natural_frequencies(PAPER, "timoshenko")[0] / fine - 1) < 1e-5


# --- Out of the luffing plane (reference/beam_theory.py lateral_tip_deflection, tip_twist; issue 33) ------------

BOXED = Boom(length=12.0, height=0.4, width=0.3, pin_distance=2.5, hinge_offset=0.5, section="box",
             web_thickness=0.006, flange_thickness=0.010)


@pytest.mark.parametrize("boom", [Boom(), BOXED], ids=["paper", "box"])
def test_lateral_bending_is_the_overhanging_beams(boom):
    """Euler-Bernoulli about y on the span pinned at A1 and A2 with its overhang c (AISC Steel Construction Manual,
    Beam Diagrams and Formulas, case 26, concentrated load at the end of the overhang: P c^2 (a + c) / (3 E I); case
    24, uniform load over span and overhang: q c (4 c^2 a - a^3 + 3 c^3) / (24 E I), at the overhang's end)."""
    E, I = boom.youngs_modulus, boom.cross_section.second_moment_y
    a, c = boom.pin_distance, boom.overhang
    assert beam_theory.lateral_tip_deflection(boom, P_z=1e3) == pytest.approx(1e3 * c ** 2 * (a + c) / (3 * E * I),
                                                                               rel=1e-12)
    q = 50.0
    assert beam_theory.lateral_tip_deflection(boom, q_z=q) == pytest.approx(
        q * c * (4 * c ** 2 * a - a ** 3 + 3 * c ** 3) / (24 * E * I), rel=1e-12)
    assert beam_theory.lateral_tip_deflection(boom, P_z=-1e3) < 0.0


def test_lateral_shear_is_carried_by_the_boxs_flanges():
    """Timoshenko adds P c L / (a k_z G A) at the tip (the overhang's shear P, the span's P c / a), with Cowper's k
    of shear along z: for a box the flanges carry it, so k_z is the box's turned a quarter, not k_y."""
    P, nu = 1e3, BOXED.poisson_ratio
    a, c, L = BOXED.pin_distance, BOXED.overhang, BOXED.length
    s = BOXED.cross_section
    k_z = type(s)(s.width, s.height, s.flange_thickness, s.web_thickness).shear_coefficient(nu)
    assert abs(k_z / s.shear_coefficient(nu) - 1) > 0.02                     # the two differ on this box (3.6 %)
    G = BOXED.youngs_modulus / (2 * (1 + nu))
    shear = (beam_theory.lateral_tip_deflection(BOXED, P_z=P, theory="timoshenko")
             - beam_theory.lateral_tip_deflection(BOXED, P_z=P))
    assert shear == pytest.approx(P * c * L / (a * k_z * G * s.area), rel=1e-9)


def test_the_tip_twists_as_a_shaft_fixed_at_A1():
    """theta = T L / (G J): a thin square tube (mid-line side b, wall t) by Bredt's J = b^3 t, the solid square by
    Timoshenko and Goodier's J = 0.1406 a^4."""
    T, nu = 200.0, 0.3
    b, t = 0.2, 0.002
    tube = Boom(length=8.0, height=b + t, width=b + t, pin_distance=2.0, section="box", web_thickness=t,
                flange_thickness=t, poisson_ratio=nu)
    G = tube.youngs_modulus / (2 * (1 + nu))
    assert beam_theory.tip_twist(tube, T) == pytest.approx(T * tube.length / (G * b ** 3 * t), rel=1e-12)
    square = Boom(poisson_ratio=nu)
    assert beam_theory.tip_twist(square, T) == pytest.approx(T * square.length / (G * 0.1406 * 0.1 ** 4), rel=1e-3)
    with pytest.raises(ProblemError, match="nu"):
        beam_theory.tip_twist(square, T, nu=0.5)


@pytest.mark.parametrize("boom", [Boom(gravity=0.0, bending_moment=0.0),
                                  BOXED.with_(gravity=0.0, bending_moment=0.0)], ids=["paper", "box"])
def test_the_assumed_shear_element_bends_laterally_as_timoshenkos_beam(boom):
    """The restraints read from the constraints, checked by the 3D element itself: the assumed-shear element
    (ancf/assumed_shear.py) under a lateral force at the tip node's r3, at N = 28 and 30 deg, deflects as the lateral
    Timoshenko beam within 1e-4 (it converges to it with N, as in the plane). The force is put into the
    model's load vector in place of its (switched off) weight: the campaign has no lateral load yet (issue 33)."""
    from ancf import statics
    from ancf.assembly import assemble
    P, phi = 1e3, math.radians(30.0)
    model = assemble(boom, 28, "assumed-shear")
    tip = 12 * model.tip_node + 2                                         # r3 of the tip node
    load = model.gravity_force().copy()
    load[tip] += P
    object.__setattr__(model, "gravity_force", lambda: load)            # frozen BoomModel: this instance only
    v = statics.static_newton(model, phi).e[tip] - model.reference_coordinates(phi)[tip]
    assert v == pytest.approx(beam_theory.lateral_tip_deflection(boom, P_z=P, theory="timoshenko"), rel=1e-4)
