"""Two campaigns' results, number by number: what a change of the code's structure must leave alone.

    python -m verify compare OLD/results.json NEW/results.json [--rtol 0]

Every number of the two results (results.json with the series of its results.npz) is compared at the
same place in the tree; bookkeeping that differs from run to run by its nature (wall times, cache keys,
code digests, the provenance, the paths of the cache's folders) is left out (IGNORED, and every key that
ends in _seconds). Exit 0 when
every number agrees within rtol (relative; 0: bit for bit) and the trees have the same places, 1 with
the differences listed, 2 when a file cannot be read.
"""
from __future__ import annotations

import math

IGNORED = frozenset({"seconds", "setup_seconds", "wall_seconds", "wall_time", "started", "cache_key", "record_digest",
                     "code", "provenance", "run", "versions", "directory", "source", "contents", "sha256", "bytes"})


def _leaves(tree, path=()):
    """(path, value) of every leaf, the IGNORED keys left out."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            if key not in IGNORED and not str(key).endswith("_seconds"):
                yield from _leaves(value, path + (str(key),))
    elif isinstance(tree, (list, tuple)):
        for i, value in enumerate(tree):
            yield from _leaves(value, path + (str(i),))
    elif hasattr(tree, "tolist"):                      # a series from the archive
        yield from _leaves(tree.tolist(), path)
    else:
        yield path, tree


def _same(a, b, rtol: float) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, (int, float)) or not isinstance(b, (int, float)):
        return a == b
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b or abs(a - b) <= rtol * max(abs(a), abs(b))


def differences(old: dict, new: dict, rtol: float = 0.0) -> list[str]:
    """One line per place whose values differ beyond rtol, or that one tree has and the other lacks."""
    a, b = dict(_leaves(old)), dict(_leaves(new))
    out = [f"only in the old results: {'.'.join(p)}" for p in a.keys() - b.keys()]
    out += [f"only in the new results: {'.'.join(p)}" for p in b.keys() - a.keys()]
    for p in sorted(a.keys() & b.keys()):
        if not _same(a[p], b[p], rtol):
            out.append(f"{'.'.join(p)}: {a[p]!r} -> {b[p]!r}")
    return sorted(out)


def summary(old: dict, new: dict, rtol: float = 0.0) -> tuple[list[str], str]:
    """(the differences, up to 50, and a last line saying how many of how many)."""
    found = differences(old, new, rtol=rtol)
    count = sum(1 for _ in _leaves(old))
    shown = found[:50] + ([f"... and {len(found) - 50} more"] if len(found) > 50 else [])
    return shown, f"{count} numbers and names compared: " + (f"{len(found)} differ (rtol {rtol:g})" if found
                                                           else f"all agree (rtol {rtol:g})")
