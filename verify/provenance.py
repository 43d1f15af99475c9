"""What stands behind a campaign's numbers, recorded when the campaign runs (results["provenance"]):
date, commit, code hashes, the library versions installed and those the solid processes actually
imported, the mesh files and dofs actually used, solver settings, wall times, peak memory.
The report shows it as it was recorded; rebuilding a report later does not change it."""
from __future__ import annotations

import datetime
import platform
import subprocess

from reference import FACTORIZATION, ORDERING
from .cache import PACKAGES, ROOT, library_versions

_NAMES = {"cholesky": "Cholesky", "lu": "LU"}    # reference.FACTORIZATION as people write it


def git_commit() -> str:
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                                text=True, timeout=10).stdout.strip() or "unknown"
        dirty = bool(subprocess.run(["git", "status", "--porcelain", "--", *PACKAGES],
                                    cwd=ROOT, capture_output=True, text=True, timeout=10).stdout.strip())
    except (OSError, subprocess.SubprocessError):
        commit, dirty = "unknown", False
    return commit + (" (with uncommitted changes)" if dirty else "")


def _solid_records(results: dict) -> list[dict]:
    records = list((results.get("solid_levels") or {}).values()) + [results.get("support_check") or {},
                                                        results.get("wall_check") or {}]
    dyn = results.get("dynamic") or {}
    records += list(dyn.get("modal", {}).values())
    return [r for r in records if r]


def provenance(results: dict) -> dict:
    """The provenance of a campaign's results (JSON-ready)."""
    c = results["campaign"]
    imported = {}
    for rec in _solid_records(results):
        for name, version in rec.get("versions", {}).items():
            imported.setdefault(name, set()).add(version)
    try:
        import matplotlib
        plotting = matplotlib.__version__
    except ImportError:
        plotting = "not installed"
    out = {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "git_commit": git_commit(),
        "code_hash": results.get("code") or {},      # the static study's (absent when it is incomplete)
        "python": platform.python_version(),
        "versions": library_versions() | {"matplotlib": plotting},
        "imported_by_solid_processes": {k: ", ".join(sorted(v)) for k, v in sorted(imported.items())},
        "meshes": {lv: {"cells": rec["cells"], "file": rec["mesh"], "dofs": rec["dofs"],
                        "ranks": rec["ranks"], "seconds": rec["seconds"]}
                   for lv, rec in (results.get("solid_levels") or {}).items()},
        "solver": {"ancf": f"judged: {c['method']}; Newton on (e, lambda), tolerance 1e-14 relative; the paper's "
                   f"split iteration p = {c['p']}",
                   "solid": f"Q2 Lagrange, small strain, MUMPS {_NAMES.get(FACTORIZATION, FACTORIZATION)} "
                            f"({ORDERING.upper()} ordering), supports {c['support']}"},
        "campaign_wall_seconds": results["run"]["wall_seconds"],
        "steps": results["run"]["steps"], "reused_from_cache": results["run"]["reused"],
        "peak_memory_gb": {k: round(v / 2 ** 30, 2) for k, v in results["run"].get("peak_memory_bytes", {}).items()},
    }
    dyn = results.get("dynamic")
    if dyn:
        out["dynamic_wall_seconds"] = dyn.get("wall_seconds")
        out["dynamic_reference"] = {level: {"file": rec.get("mesh"), "dofs": rec["dofs"], "ranks": rec["ranks"],
                                            "modes": rec["count"], "seconds": rec["seconds"],
                                            "cache_key": rec.get("cache_key")}
                                    for level, rec in dyn.get("modal", {}).items()}
    return out
