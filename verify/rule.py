"""The one rule of every criterion of the suite, which each study's `judge` applies to its measures.

A criterion passes when the measured error plus the reference's own estimated error, in the same
measure, is below its tolerance, so that the true error is below the tolerance as far as the reference
can tell. A reference whose own error is unknown (None or NaN) judges nothing: the criterion fails.
"""
from __future__ import annotations

import math


def bounded(measured: float, own: float | None, tolerance: float) -> tuple[bool, float]:
    """(passed, bound) of the rule: bound = measured + own, passed = bound < tolerance."""
    bound = measured + (math.nan if own is None else own)
    return bool(bound < tolerance), bound       # NaN < x is False


def pct(x) -> str:
    """A fraction as a percentage with three decimals, or "unknown"."""
    return "unknown" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{100 * x:.3f} %"


def failure(where: str, measured, own, bound, tolerance: float, own_name: str = "the reference's own error") -> str:
    """The line a failed criterion leaves in the verdict."""
    return (f"{where}: error {pct(measured)} + {own_name} {pct(own)} = {pct(bound)}, "
            f"not below {100 * tolerance:g} %")


def checks(items) -> tuple[list[dict], list[str]]:
    """The rule over (where, criterion, what, measured, own, tolerance) items: the checks as the verdict
    stores them and the failure lines."""
    out, failing = [], []
    for where, criterion, what, measured, own, tolerance in items:
        passed, bound = bounded(measured, own, tolerance)
        out.append({"where": where, "criterion": criterion, "what": what, "measured": measured,
                    "reference_error": own, "bound": bound, "tolerance": tolerance, "passed": passed})
        if not passed:
            failing.append(failure(f"{where}: {what}", measured, own, bound, tolerance))
    return out, failing
