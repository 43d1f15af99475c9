"""The boom's cross-section: a solid rectangle (the paper's) or a welded hollow box, as one value.

Section axes (BENCHMARK.md sec. 2): y along the height h (the luffing plane), z along the width w, the
origin at the centroid. The box has the outer h x w of the rectangle and walls of constant thickness:
the two webs (parallel to the bending plane x-y, at z = +-(w/2 - t_w/2)) of thickness t_w and the two
flanges (at y = +-(h/2 - t_f/2)) of thickness t_f; the hollow is (h - 2 t_f) x (w - 2 t_w).

`rectangles` splits the section into rectangles that do not overlap: the rectangle itself, or the box's
two flanges over the whole width and its two webs between them. Every section integral of the
project's ANCF elements is a sum over them of a tensor Gauss rule (ancf/element.py gauss_element), so
each is exact where it was exact on the rectangle, with positive weights only (no cancellation of an
outer and an inner rectangle for thin walls).

Torsion constants J (St. Venant's, G J the torsional stiffness; not in the paper, whose element takes its torsion
from its strain energy, about the polar moment): the rectangle by St. Venant's series (S. P. Timoshenko, J. N.
Goodier, Theory of Elasticity, 3rd ed., McGraw-Hill 1970, sec. 109, eq. (163)); the hollow box by Bredt's formula
on the walls' mid-lines, J = 4 A_m^2 / (contour integral of ds / t), the thin-walled idealization (W. C. Young, R. G.
Budynas, Roark's Formulas for Stress and Strain, 7th ed., Table 10.7, the hollow rectangle).

Shear coefficients: G. R. Cowper, "The shear coefficient in Timoshenko's beam theory", J. Appl. Mech.
33 (1966) 335-340, Table 1, for the rectangle and for the thin-walled box section; the box's with the
wall mid-line dimensions (the thin-walled idealization of that table).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

SHAPES = ("rectangle", "box")


@dataclass(frozen=True)
class Section:
    """h x w outside; web_thickness = flange_thickness = 0 is the solid rectangle (SI units, m)."""

    height: float
    width: float
    web_thickness: float = 0.0      # t_w: the two walls parallel to the bending plane (normal z)
    flange_thickness: float = 0.0   # t_f: the two walls normal to y

    def __post_init__(self):
        walls = (self.web_thickness, self.flange_thickness)
        if not (walls == (0.0, 0.0) or min(walls) > 0.0):
            raise ValueError(f"a section's walls are both 0 (the rectangle) or both positive (a box), got {walls}")

    @property
    def shape(self) -> str:
        return "box" if self.web_thickness > 0.0 else "rectangle"

    @property
    def solid(self) -> bool:
        """The rectangle, or a box whose walls meet (2 t_f >= h or 2 t_w >= w): no hollow."""
        return self.shape == "rectangle" or 2.0 * self.flange_thickness >= self.height \
            or 2.0 * self.web_thickness >= self.width

    def rectangles(self) -> tuple[tuple[float, float, float, float], ...]:
        """(y0, y1, z0, z1) of rectangles that tile the section without overlap. A box whose walls meet
        (2 t_f >= h or 2 t_w >= w) is the whole rectangle, split into its four walls' parts."""
        h, w = self.height, self.width
        if self.shape == "rectangle":
            return ((-h / 2, h / 2, -w / 2, w / 2),)
        tf, tw = min(self.flange_thickness, h / 2), min(self.web_thickness, w / 2)
        inner = h / 2 - tf
        parts = [(-h / 2, -inner, -w / 2, w / 2), (inner, h / 2, -w / 2, w / 2),       # the flanges
                 (-inner, inner, -w / 2, -w / 2 + tw), (-inner, inner, w / 2 - tw, w / 2)]  # the webs
        return tuple(p for p in parts if p[1] > p[0] and p[3] > p[2])

    @property
    def area(self) -> float:
        """A = int dA, m^2."""
        return sum((y1 - y0) * (z1 - z0) for y0, y1, z0, z1 in self.rectangles())

    @property
    def second_moment(self) -> float:
        """I_z = int y^2 dA, bending in the luffing plane (about local z), m^4."""
        return sum((z1 - z0) * (y1 ** 3 - y0 ** 3) / 3.0 for y0, y1, z0, z1 in self.rectangles())

    @property
    def second_moment_y(self) -> float:
        """I_y = int z^2 dA, bending out of the luffing plane (about local y), m^4."""
        return sum((y1 - y0) * (z1 ** 3 - z0 ** 3) / 3.0 for y0, y1, z0, z1 in self.rectangles())

    @property
    def torsion_constant(self) -> float:
        """St. Venant's torsion constant J, m^4 (module doc): the series for a solid section, Bredt's formula on
        the walls' mid-lines for a box."""
        if self.solid:
            return rectangle_torsion_constant(self.height, self.width)
        t_w, t_f = self.web_thickness, self.flange_thickness
        h_m, w_m = self.height - t_f, self.width - t_w                 # the walls' mid-lines
        return 4.0 * (h_m * w_m) ** 2 / (2.0 * h_m / t_w + 2.0 * w_m / t_f)

    def shear_coefficient(self, nu: float) -> float:
        """Cowper's k for shear in the luffing plane (force along y), so that k G A is the shear
        stiffness of Timoshenko's beam (module doc)."""
        if self.solid:
            return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
        # Cowper's Table 1, thin-walled box: h, b between the walls' mid-lines, t the web's thickness,
        # t1 the flange's; m = b t1 / (h t), n = b / h. m = 0 (no flanges) gives the rectangle's.
        t, t1 = self.web_thickness, self.flange_thickness
        h, b = self.height - t1, self.width - t
        m, n = b * t1 / (h * t), b / h
        return (10.0 * (1.0 + nu) * (1.0 + 3.0 * m) ** 2
                / ((12.0 + 72.0 * m + 150.0 * m ** 2 + 90.0 * m ** 3)
                   + nu * (11.0 + 66.0 * m + 135.0 * m ** 2 + 90.0 * m ** 3)
                   + 10.0 * n ** 2 * ((3.0 + nu) * m + 3.0 * m ** 2)))

    def shear_area(self, nu: float) -> float:
        """k A, m^2."""
        return self.shear_coefficient(nu) * self.area


def rectangle_torsion_constant(h: float, w: float, terms: int = 50) -> float:
    """St. Venant's J of a solid h x w rectangle, a >= b its sides (Timoshenko and Goodier, sec. 109, eq. 163):
    J = a b^3 / 3 (1 - 192 b / (pi^5 a) sum over odd n of tanh(n pi a / (2 b)) / n^5), the series to n = 2 terms - 1
    (its tail below 1e-9 of the sum)."""
    a, b = max(h, w), min(h, w)
    tail = sum(math.tanh(n * math.pi * a / (2.0 * b)) / n ** 5 for n in range(1, 2 * terms, 2))
    return a * b ** 3 / 3.0 * (1.0 - 192.0 * b / (math.pi ** 5 * a) * tail)
