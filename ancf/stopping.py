"""When an iteration stops: one rule for every solver of ancf (statics, the split iteration, Newmark).

A tolerance says what is achievable for the paper's boom; it is not achievable for every boom. The
round-off of a solve grows with the condition of its matrix, and the condition grows with the
slenderness L/h (bending against axial and through-thickness stiffness) and with E's share in the
loads' balance, so a fixed tolerance fails booms that have converged. So every iteration also stops
when its measure (a residual or a Newton step, relative to its own scale) has stopped falling: it has
reached the round-off floor of that problem. A floor counts as converged only below STUCK = sqrt(eps)
relative: above that the iteration is stuck (it oscillates, or it diverges slowly), not at round-off.
For the paper's boom every solver reaches its tolerance before it stagnates, so there the tolerance
alone decides when an iteration stops.
"""
from __future__ import annotations

import math

import numpy as np

EPS = float(np.finfo(float).eps)
ROUND_OFF_STEP = 16 * EPS       # a Newton step this small relative to its unknowns changes nothing
STUCK = math.sqrt(EPS)          # a measure that stops falling above this is stuck, not at round-off
WINDOW = 8                      # iterations without a new minimum that make a measure stagnant
LINEAR = {"window": WINDOW, "factor": 1.0}   # a linear iteration's rule (Stagnation's default; ancf/newmark_loop.c)
NEWTON = {"window": 1, "factor": 0.25}       # Stagnation(**NEWTON) for the iterations with an exact tangent


class Stagnation:
    """Tracks one measure: stagnant once it has had no new minimum for `window` iterations, a new
    minimum being below `factor` times the best so far.

    Round-off makes a measure at its floor wander; a converging linear iteration, even a slow one,
    sets a new minimum every iteration (window WINDOW, factor 1). Newton's step falls quadratically,
    so for it one step that does not fall to a quarter of the best is stagnation (window 1, factor 1/4)."""

    def __init__(self, window: int = LINEAR["window"], factor: float = LINEAR["factor"]):
        self.window, self.factor = window, factor
        self.best, self.since = math.inf, 0

    def __call__(self, value: float) -> bool:
        """Record the measure of this iteration; True once it is stagnant."""
        if value < self.factor * self.best or self.best == math.inf:
            self.best, self.since = min(value, self.best), 0
        else:
            self.since += 1
        return self.since >= self.window



def newton_converged(size: float, previous: float) -> bool:
    """A Newton step of relative size `size` after one of `previous` has converged: it is at round-off
    itself, or quadratic convergence makes the next one, about size^2 / previous, round-off."""
    return size <= ROUND_OFF_STEP or (size < previous and size <= STUCK
                                      and size * size <= ROUND_OFF_STEP * previous)


def relative(step, x) -> float:
    """|step| / |x| (inf norms), 0 for a zero step: how far a step moves a block of unknowns."""
    size = float(np.abs(step).max())
    return 0.0 if size == 0.0 else size / max(float(np.abs(x).max()), np.finfo(float).tiny)
