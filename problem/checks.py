"""The one set of value checks of every input: a solid job (reference/jobs.py) and a campaign file (verify/config.py
`value`, verify/studies/).

Each validator takes a value (and, where needed, the allowed names or range, from the caller) and returns it
normalized (a float, an int, a tuple, a Path), or raises ProblemError with a short fragment such as "must be true or
false, got 3": no source and no key, which the caller puts in front. The domain's own checks (a boom angle, a node
count) are problem.boom's check_angle_deg and check_nodes; the lists of them here use those.
"""
from __future__ import annotations

import math
from pathlib import Path

from problem.boom import ProblemError, check_angle_deg, check_nodes


def nearest(name, known) -> str | None:
    """The name of `known` closest to `name` (difflib), or None: for a "did you mean" hint."""
    import difflib                        # an error message's only: the light commands start without it
    near = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6) if isinstance(name, str) else []
    return near[0] if near else None


def flag(value) -> bool:
    if not isinstance(value, bool):
        raise ProblemError(f"must be true or false, got {value!r}")
    return value


def _is_number(value) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float))


def number(value) -> float:
    """A finite number (not true or false)."""
    if not _is_number(value) or not math.isfinite(value):
        raise ProblemError(f"must be a finite number, got {value!r}")
    return float(value)


def positive(value) -> float:
    if number(value) <= 0.0:
        raise ProblemError(f"must be a positive number, got {value!r}")
    return float(value)


def inside(value, low: float, high: float, what: str = "a number") -> float:
    """A number in the open interval (low, high)."""
    if not _is_number(value) or not low < value < high:
        raise ProblemError(f"must be {what} in ({low:g}, {high:g}), got {value!r}")
    return float(value)


def fraction(value) -> float:
    """A number in (0, 1): a tolerance, an error target."""
    return inside(value, 0.0, 1.0, "a fraction")


def whole(value, least: int, most: int | None = None) -> int:
    """A whole number (not true or false) from least to most (no limit above without most)."""
    if (not isinstance(value, int) or isinstance(value, bool) or value < least
            or (most is not None and value > most)):
        span = f"from {least} to {most}" if most is not None else f"of at least {least}"
        raise ProblemError(f"must be a whole number {span}, got {value!r}"[:300])
    return value


def keyed(name: str, check, value):
    """check(value), its refusal with `name` in front ("count: must be ...", "job.json: level: ..."): how a caller
    names the key or the argument a fragment is about."""
    try:
        return check(value)
    except ProblemError as err:
        raise ProblemError(f"{name}: {err}") from None


def optional(check):
    """`check` that lets None through (a key whose absence means "none")."""
    return lambda value: None if value is None else check(value)


def one_of(value, allowed, what: str) -> str:
    """One of the names `allowed`; the refusal names the nearest one and all of them ("mesh level" -> "valid
    levels are ...")."""
    if not isinstance(value, str) or value not in allowed:
        near = nearest(value, allowed)
        hint = f" (did you mean {near!r}?)" if near else ""
        raise ProblemError(f"unknown {what} {value!r}{hint}; valid {what.split()[-1]}s are {', '.join(allowed)}"[:400])
    return value


def _listed(value, what: str, most: int | None = None, empty: bool = False) -> list:
    """value, a list (non-empty unless empty) of at most `most` entries."""
    if not isinstance(value, list) or not (value or empty):
        raise ProblemError(f"must be a {'' if empty else 'non-empty '}list of {what}, got {value!r}"[:300])
    if most is not None and len(value) > most:
        raise ProblemError(f"must list at most {most} {what}, got {len(value)}")
    return value


def _once(items: list, what: str) -> list:
    """items, each given once (equal values are repeats: 45 and 45.0 too)."""
    for i, item in enumerate(items):
        if any(item == earlier for earlier in items[:i]):
            raise ProblemError(f"lists {what} with repeats ({item!r}): give each once"[:300])
    return items


def short_list(value, what: str, most: int | None = None) -> list:
    """A non-empty list of at most `most` entries of any kind, none repeated (the caller checks the entries)."""
    return _once(_listed(value, what, most), what)


def names(value, allowed, what: str, empty: bool = False, unique: bool = True) -> tuple:
    """A list of names `allowed` (each one_of), non-empty unless empty, none repeated unless not unique."""
    items = _listed(value, f"{what}s ({', '.join(allowed)})", empty=empty)
    checked = [one_of(v, allowed, what) for v in items]
    return tuple(_once(checked, f"{what}s") if unique else checked)


def numbers(value, kind=float, what: str = "numbers", most: int | None = None, empty: bool = False,
            unique: bool = True) -> tuple:
    """A list of finite numbers of one kind (an int list takes no 4.5, neither list true), non-empty unless
    empty, of at most `most`, none repeated unless not unique, as a tuple of kind."""
    items = _listed(value, what, most, empty)
    if any(not _is_number(v) or (kind is int and not isinstance(v, int)) for v in items):
        raise ProblemError(f"must be a list of {kind.__name__}s, got {value!r}"[:300])
    if not all(math.isfinite(v) for v in items):
        raise ProblemError(f"must be finite numbers, got {value!r}"[:300])
    return tuple(kind(v) for v in (_once(items, what) if unique else items))


def mass(value) -> float:
    """A tip mass: zero or positive kg."""
    if not _is_number(value) or not math.isfinite(value) or value < 0:
        raise ProblemError(f"a tip mass must be zero or positive kg, got {value!r}")
    return float(value)


def masses(value, most: int | None = None) -> tuple:
    """A non-empty list of tip masses (kg) without repeats."""
    return tuple(mass(m) for m in numbers(value, float, "tip masses in kg", most))


def angles(value, most: int | None = None) -> tuple:
    """A non-empty list of boom angles in degrees (problem.boom.check_angle_deg) without repeats."""
    return tuple(check_angle_deg(a) for a in numbers(value, float, "boom angles in degrees", most))


def node_counts(value, empty: bool = False, unique: bool = True) -> tuple:
    """A list of ANCF node counts (problem.boom.check_nodes), non-empty unless empty, none repeated unless not
    unique."""
    return tuple(check_nodes(n) for n in numbers(value, int, "node counts", empty=empty, unique=unique))


def path(value) -> Path:
    """A file or folder name (not empty)."""
    if not isinstance(value, str) or not value.strip():
        raise ProblemError(f"must be a file or folder name, got {value!r}")
    return Path(value)
