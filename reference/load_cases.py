"""The static load cases (angle, tip mass): checked, and combined from five unit cases (no dolfinx).

The solid is linear in its loads, so every static case (angle phi, tip mass m) is a combination of
the responses to five unit loads: gravity along the boom's x and y (g_local / g = -(sin phi, cos phi),
BENCHMARK.md sec. 2), a unit tip force per kilogram along x and y, and the bending moment M_B.
"""
from __future__ import annotations

import math

from problem import checks
from problem.boom import check_angle_deg

UNIT_CASES = ("gravity_x", "gravity_y", "tip_x", "tip_y", "moment")


def check_cases(angles_deg, tip_masses) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The angles (degrees, problem.boom.check_angle_deg) and tip masses (kg, zero or positive) as floats."""
    return tuple(check_angle_deg(a) for a in angles_deg), tuple(checks.mass(m) for m in tip_masses)


def coefficients(phi: float, tip_mass: float) -> dict[str, float]:
    """Weights of the unit cases at angle phi (rad) and tip mass m: g_local / g = -(sin phi, cos phi)."""
    s, c = math.sin(phi), math.cos(phi)
    return {"gravity_x": s, "gravity_y": c, "tip_x": tip_mass * s, "tip_y": tip_mass * c, "moment": 1.0}


def combine(unit: dict, angle_deg: float, tip_mass: float) -> float:
    """w(phi, m) = sum of the unit cases' responses with `coefficients`."""
    c = coefficients(math.radians(angle_deg), tip_mass)
    return sum(c[name] * unit[name] for name in UNIT_CASES)
