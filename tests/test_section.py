"""Hollow box sections (problem/section.py): the section's closed forms, the ANCF section integrals over
the box (exact, and the rectangle's when the walls meet), the boom's checks of a box, and the
assumed-shear element on a box tending to Timoshenko's beam with the box's shear coefficient."""
import dataclasses
import math

import numpy as np
import pytest

from ancf import assumed_shear, element, geometric, statics
from ancf.assembly import assemble
from problem.boom import Boom, ProblemError, boom_from_dict, boom_record
from problem.section import Section
from reference import beam_theory
from tests.test_assumed_shear import _patch

L_E, RHO, E, NU = 0.7, 7850.0, 2.1e11, 0.3
H, W, TW, TF = 0.4, 0.3, 0.006, 0.010          # issue 20's crane section
BOX = Section(H, W, TW, TF)
ONE = np.array([1, 0, 0, 0, 1, 0, 0, 0.0])
Y = np.array([0, 0, 1, 0, 0, 0, 1, 0.0])
Z = np.array([0, 0, 0, 1, 0, 0, 0, 1.0])


def test_box_area_and_moments_are_the_closed_forms():
    hi, wi = H - 2 * TF, W - 2 * TW                  # the hollow
    assert BOX.area == pytest.approx(H * W - hi * wi, rel=1e-14)
    assert BOX.second_moment == pytest.approx((W * H ** 3 - wi * hi ** 3) / 12, rel=1e-14)
    assert BOX.second_moment_y == pytest.approx((H * W ** 3 - hi * wi ** 3) / 12, rel=1e-14)
    rect = Section(H, W)
    assert (rect.area, rect.second_moment) == (H * W, pytest.approx(W * H ** 3 / 12, rel=1e-15))


def test_box_shear_coefficient_is_cowpers_and_tends_to_the_rectangles_without_flanges():
    # Cowper 1966 Table 1: thin-walled box, m = b t1 / (h t) -> 0 (no flanges) is the rectangle's formula
    rect = Section(H, W).shear_coefficient(NU)
    assert Section(H, W, TW, 1e-9).shear_coefficient(NU) == pytest.approx(rect, rel=1e-6)
    k = BOX.shear_coefficient(NU)
    # the webs carry the shear: k A lies between the webs' area 2 t_w (h - 2 t_f) / 2 and their whole area
    webs = 2 * TW * (H - 2 * TF)
    assert 0.5 * webs < k * BOX.area < 1.2 * webs
    assert Section(H, W, H / 2, W / 2).shear_coefficient(NU) == rect     # walls that meet: the rectangle


def test_a_section_has_both_walls_or_none():
    for walls in ((0.0, 0.01), (0.006, 0.0), (-0.006, 0.01)):
        with pytest.raises(ValueError, match="both 0"):
            Section(H, W, *walls)


def _matrices(section):
    l = L_E
    return [element.scalar_mass(l, section, RHO), element.scalar_weight(l, section, RHO),
            element.stiffness_matrix(l, section, E), assumed_shear.stiffness_matrix(l, section, E, NU),
            geometric._section_products(l, section)[1]]


def test_a_box_whose_walls_meet_has_the_rectangles_matrices():
    rect = _matrices(Section(H, W))
    for section in (Section(H, W, W / 2, H / 2), Section(H, W, W, H)):
        for a, b in zip(_matrices(section), rect):
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * np.abs(b).max())


def test_box_mass_and_weight_are_exact():
    m, q = element.scalar_mass(L_E, BOX, RHO), element.scalar_weight(L_E, BOX, RHO)
    assert ONE @ m @ ONE == pytest.approx(RHO * BOX.area * L_E, rel=1e-13)
    assert abs(ONE @ m @ Y) < 1e-12 and abs(ONE @ m @ Z) < 1e-12
    assert Y @ m @ Y == pytest.approx(RHO * L_E * BOX.second_moment, rel=1e-13)
    assert Z @ m @ Z == pytest.approx(RHO * L_E * BOX.second_moment_y, rel=1e-13)
    assert q @ ONE == pytest.approx(RHO * BOX.area * L_E, rel=1e-13)


@pytest.mark.parametrize("stiffness", [lambda l, s: element.stiffness_matrix(l, s, E),
                                       lambda l, s: assumed_shear.stiffness_matrix(l, s, E, NU)],
                         ids=["paper", assumed_shear.NAME])
def test_box_pure_tension_and_pure_bending_are_exact(stiffness):
    K = stiffness(L_E, BOX)
    eps, kappa = 1e-4, 1e-3
    f = K @ _patch(lambda x: ([eps * x, 0, 0], [eps, 0, 0], [0, 0, 0], [0, 0, 0]))
    assert f[12] == pytest.approx(E * BOX.area * eps, rel=1e-10)
    f = K @ _patch(lambda x: ([0, kappa * x * x / 2, 0], [0, kappa * x, 0], [-kappa * x, 0, 0], [0, 0, 0]))
    expected = np.zeros(24)
    expected[6], expected[18] = E * BOX.second_moment * kappa, -E * BOX.second_moment * kappa
    np.testing.assert_allclose(f, expected, atol=1e-9 * E * BOX.second_moment * kappa / H)


def test_geometric_stiffness_of_a_box_is_the_section_mean():
    # G_q sums to int_0^l s_,x s_,x^T dx averaged over the section: for r's terms (s_1, s_2, s_5, s_6) it
    # does not depend on the section at all (no y, z in them)
    G_box = geometric._section_products(L_E, BOX)[1].sum(0)
    G_rect = geometric._section_products(L_E, Section(H, W))[1].sum(0)
    axial = [0, 1, 4, 5]
    np.testing.assert_allclose(G_box[np.ix_(axial, axial)], G_rect[np.ix_(axial, axial)], rtol=1e-13, atol=1e-13)
    # and for r_y's (y s_x of the linear terms): the mean of y^2, I_z / A, times int (1/l)^2 dx
    assert G_box[2, 2] == pytest.approx(BOX.second_moment / BOX.area / L_E, rel=1e-12)


BOOM = Boom(length=12.0, height=H, width=W, section="box", web_thickness=TW, flange_thickness=TF,
            pin_distance=2.5, hinge_offset=0.5, bending_moment=5000.0)


@pytest.mark.parametrize("change, message", [
    ({"web_thickness": 0.0}, "web_thickness must be positive"),
    ({"flange_thickness": -0.01}, "flange_thickness must be positive"),
    ({"flange_thickness": 0.2}, "walls meet"),
    ({"web_thickness": 0.15}, "walls meet"),
    ({"section": "rectangle"}, "applies to section = \"box\" only"),
    ({"section": "tube"}, "section must be one of"),
    ({"web_thickness": "thin"}, "web_thickness must be a number"),
])
def test_a_bad_box_is_refused_with_one_line(change, message):
    fields = boom_record(BOOM) | change
    with pytest.raises(ProblemError, match=message) as err:
        boom_from_dict(fields, source="box.toml")
    assert "\n" not in str(err.value)


def test_the_box_record_round_trips_and_the_rectangles_record_has_no_wall_fields():
    assert boom_from_dict(boom_record(BOOM)) == BOOM
    record = boom_record(Boom())
    assert set(record) == {f.name for f in dataclasses.fields(Boom)} - {"section", "web_thickness", "flange_thickness"}


@pytest.mark.parametrize("angle_deg, tip_mass", [(0.0, 0.0), (60.0, 500.0)])
def test_the_assumed_shear_element_on_a_box_tends_to_timoshenko_with_the_boxs_shear_coefficient(angle_deg, tip_mass):
    """Closed-form Timoshenko (reference/beam_theory.py, Cowper's box k) against N = 100 and 400 of the
    element that discretizes it: first order in the element length (as on the rectangle,
    tests/test_assumed_shear.py), N = 400 within 2e-4; the beam with the rectangle's k is far off."""
    boom, phi = BOOM.with_(tip_mass=tip_mass), math.radians(angle_deg)
    limit = beam_theory.tip_deflection(boom, phi, "timoshenko")
    errors = [abs(statics.static_newton(assemble(boom, n, assumed_shear.NAME), phi).tip_deflection - limit)
              / abs(limit) for n in (100, 400)]
    assert 0.9 < math.log(errors[0] / errors[1]) / math.log(4.0) < 1.1
    assert errors[1] < 2e-4
    wrong_k = beam_theory.tip_deflection(boom, phi, "timoshenko", shear_coefficient=Section(H, W).shear_coefficient(NU))
    assert abs(wrong_k - limit) / abs(limit) > 20 * errors[1]


# Timoshenko and Goodier, Theory of Elasticity, 3rd ed., sec. 109, the table of k1 in J = k1 a b^3 (a >= b), given
# to three digits: the series must round to each.
TIMOSHENKO_GOODIER_K1 = {1.0: 0.141, 1.5: 0.196, 2.0: 0.229, 2.5: 0.249, 3.0: 0.263, 4.0: 0.281, 5.0: 0.291,
                         10.0: 0.312}


@pytest.mark.parametrize("ratio, k1", sorted(TIMOSHENKO_GOODIER_K1.items()))
def test_the_rectangles_torsion_constant_is_timoshenko_and_goodiers(ratio, k1):
    b = 0.1
    for h, w in ((ratio * b, b), (b, ratio * b)):          # either side the longer
        J = Section(h, w).torsion_constant
        assert round(J / (ratio * b * b ** 3), 3) == k1


def test_a_long_rectangles_torsion_constant_tends_to_a_b3_over_3():
    """a / b -> infinity: J -> a b^3 / 3 (1 - 0.630 b / a) (Timoshenko and Goodier, sec. 109)."""
    for ratio in (50.0, 200.0):
        J = Section(ratio, 1.0).torsion_constant
        assert J == pytest.approx(ratio / 3.0 * (1.0 - 0.630 / ratio), rel=1e-4)


def test_the_boxs_torsion_constant_is_roarks_hollow_rectangle():
    """Bredt on the mid-lines against Roark's Formulas for Stress and Strain, 7th ed., Table 10.7 (hollow
    rectangle, thin walls): K = 2 t t1 (a - t)^2 (b - t1)^2 / (a t + b t1 - t^2 - t1^2), a, b outside, t the walls'
    thickness across a, t1 across b."""
    for h, w, t_w, t_f in ((0.40, 0.30, 0.006, 0.010), (0.25, 0.18, 0.006, 0.008), (0.5, 0.5, 0.01, 0.01)):
        a, b, t, t1 = w, h, t_w, t_f
        roark = 2 * t * t1 * (a - t) ** 2 * (b - t1) ** 2 / (a * t + b * t1 - t ** 2 - t1 ** 2)
        assert Section(h, w, t_w, t_f).torsion_constant == pytest.approx(roark, rel=1e-12)


def test_the_torsion_constants_against_the_polar_moment():
    """Issue 33's figures: a solid square's J is 0.141 a^4 against I_p = a^4 / 6 (0.844 of it); a thin-walled square
    tube's J tends to 3/4 of its I_p (mid-line side a: J = a^3 t, I_p = 4 a^3 t / 3)."""
    square = Section(0.1, 0.1)
    assert square.torsion_constant / (square.second_moment + square.second_moment_y) == pytest.approx(0.8435, abs=1e-4)
    for t in (1e-2, 1e-3, 1e-4):
        tube = Section(1.0 + t, 1.0 + t, t, t)
        ratio = tube.torsion_constant / (tube.second_moment + tube.second_moment_y)
        assert ratio == pytest.approx(0.75, rel=2 * t)
