"""The static load cases as combinations of five unit cases (numpy only, no dolfinx).

The solid is linear in its loads, so every static case (angle phi, tip mass m) is a combination of
the responses to five unit loads: gravity along the boom's x and y (g_local / g = -(sin phi, cos phi),
BENCHMARK.md sec. 2), a unit tip force per kilogram along x and y, and the bending moment M_B.
"""
from __future__ import annotations

import math

UNIT_CASES = ("gravity_x", "gravity_y", "tip_x", "tip_y", "moment")


def coefficients(phi: float, tip_mass: float) -> dict[str, float]:
    """Weights of the unit cases at angle phi (rad) and tip mass m: g_local / g = -(sin phi, cos phi)."""
    s, c = math.sin(phi), math.cos(phi)
    return {"gravity_x": s, "gravity_y": c, "tip_x": tip_mass * s, "tip_y": tip_mass * c, "moment": 1.0}


def combine(unit: dict, angle_deg: float, tip_mass: float) -> float:
    """w(phi, m) = sum of the unit cases' responses with `coefficients`."""
    c = coefficients(math.radians(angle_deg), tip_mass)
    return sum(c[name] * unit[name] for name in UNIT_CASES)
