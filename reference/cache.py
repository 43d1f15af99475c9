"""The JSON cache of the solid's static results for `python -m reference` (a "convergence" job's levels),
in reports/cache/solid/, and the JSON form of reference/solid.py's TipDeflections.

A result is keyed by its kind, the boom, the job's arguments and the source of the code that computes
it (SOURCES); it is read on rank 0 and shared with every rank, and written atomically (problem/files.py).
The campaign keeps its own cache (verify/cache.py) and never reads this one.
"""
from __future__ import annotations

import hashlib
import importlib
import json
from pathlib import Path

from problem.boom import Boom, boom_record
from problem.files import REPORTS, write_json_atomic

CACHE = REPORTS / "cache" / "solid"
# The code behind a cached result: the solid, its supports and unit cases, the meshes, the level rule.
SOURCES = ("reference.solid", "reference.supports", "reference.load_cases", "reference.convergence",
           "reference.fenicsx", "meshes.boom_mesh", "problem.boom")


def to_json(r) -> dict:
    """A TipDeflections as JSON: its deflections as a list of {angle_deg, tip_mass, w}."""
    return {"level": r.level, "support": r.support, "dofs": r.dofs, "ranks": r.ranks,
            "wall_time": r.wall_time, "unit": r.unit, "mesh": r.mesh,
            "deflections": [{"angle_deg": a, "tip_mass": m, "w": w} for (a, m), w in r.deflections.items()]}


def from_json(d: dict):
    from reference.solid import TipDeflections
    return TipDeflections(d["level"], d["support"],
                          {(c["angle_deg"], c["tip_mass"]): c["w"] for c in d["deflections"]},
                          d["dofs"], d["ranks"], d["wall_time"], d["unit"], d.get("mesh", ""))


def cached(kind: str, boom: Boom, args: dict, compute, directory: Path = CACHE):
    """compute() (a TipDeflections) through the cache, keyed by kind, boom, args and SOURCES."""
    from mpi4py import MPI
    comm = MPI.COMM_WORLD
    source = b"".join(Path(importlib.import_module(m).__file__).read_bytes() for m in SOURCES)
    key = hashlib.sha1(json.dumps([kind, boom_record(boom), args], sort_keys=True).encode()
                       + source).hexdigest()[:16]
    path = Path(directory) / f"{kind}-{args.get('level', '')}-{key}.json"
    data = None
    if comm.rank == 0 and path.is_file():
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError, RecursionError):
            data = None                                  # damaged: computed again
    data = comm.bcast(data, root=0)
    if data is not None:
        try:
            return from_json(data)
        except (KeyError, TypeError, ValueError, AttributeError):
            pass                                         # not a result of this form: computed again
    result = compute()
    if comm.rank == 0:
        write_json_atomic(path, to_json(result))
    return result
