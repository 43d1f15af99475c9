"""Results cached by a hash of their inputs, of the code that computed them and of the libraries it
ran on; atomic writes.

A record's key (`case_key`) hashes its kind, its inputs, a digest of the source files that produce it
(the model's packages and the module that builds the record: each call site of the campaign's Runner
names them) and the versions of the numerical libraries (`library_versions`): a change to any of them
recomputes the record. A record is written atomically, so an interrupted run leaves either the whole record or nothing,
with the usual permissions (ancf/files.py, the one atomic writer).
"""
from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import json
from pathlib import Path

from ancf.files import write_json_atomic

ROOT = Path(__file__).resolve().parent.parent
CACHE_DIR = ROOT / "reports" / "cache"
# The libraries whose version is part of every key: (distribution name, name shown).
LIBRARIES = (("numpy", "numpy"), ("scipy", "scipy"), ("fenics-dolfinx", "dolfinx"), ("fenics-ffcx", "ffcx"),
             ("fenics-basix", "basix"), ("fenics-ufl", "ufl"), ("petsc4py", "petsc4py"),
             ("slepc4py", "slepc4py"), ("mpi4py", "mpi4py"))


@functools.lru_cache(maxsize=1)
def library_versions() -> dict:
    """name -> version of LIBRARIES and gmsh, read without importing dolfinx ("not installed" if absent)."""
    out = {}
    for dist, name in LIBRARIES:
        try:
            out[name] = importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "not installed"
    try:                                          # Debian's gmsh has no package metadata
        import gmsh
        out["gmsh"] = gmsh.__version__
    except ImportError:
        out["gmsh"] = "not installed"
    return out


def source_digest(*sources: str) -> str:
    """A short hash of the code version: every .py file of the given packages or files (from ROOT)."""
    h = hashlib.sha256()
    for source in sources:
        target = ROOT / source
        for path in sorted(target.rglob("*.py")) if target.is_dir() else [target]:
            h.update(str(path.relative_to(ROOT)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def case_key(kind: str, inputs: dict, code: str) -> str:
    blob = json.dumps({"kind": kind, "inputs": inputs, "code": code, "libraries": library_versions()},
                      sort_keys=True, default=str)
    return f"{kind}-{hashlib.sha256(blob.encode()).hexdigest()[:20]}"


class ResultCache:
    """One JSON file per case under reports/cache/ (or another directory)."""

    def __init__(self, directory: Path = CACHE_DIR):
        self.directory = Path(directory)

    def load(self, key: str) -> tuple[dict | None, str]:
        """(record, state): state "cached", "missing" or "damaged" (unreadable: to be recomputed)."""
        path = self.directory / f"{key}.json"
        if not path.is_file():
            return None, "missing"
        try:
            record = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError, OSError):
            return None, "damaged"
        return (record, "cached") if isinstance(record, dict) else (None, "damaged")

    def put(self, key: str, record) -> None:
        write_json_atomic(self.directory / f"{key}.json", record)
