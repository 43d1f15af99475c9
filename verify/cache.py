"""Results cached by a hash of their inputs, of the code that computed them and of the libraries it
ran on; atomic writes.

A record's key (`case_key`) hashes its kind, its inputs, a digest of the code that produces it
(`code_digest`: the module that builds the record, the model it runs, every module of this project
that they import, found by reading their import statements, and the C sources and headers beside
them that they name, found by reading their text) and the versions of the
numerical libraries and the C compiler (`library_versions`): a change to any of them recomputes the record. A record
is written atomically, so an interrupted run leaves either the whole record or nothing, with the
usual permissions (problem/files.py, the one atomic writer).

A stored record is a stranger's until checked: it is accepted only when it is a JSON object whose
`cache_key` is its own key and whose `record_digest` (an HMAC of the rest, written with it, keyed by a
secret this machine keeps outside the cache: record_key_file) still matches, so that a truncated,
edited or foreign file counts as damaged and is computed again, even one whose editor recomputed a
plain hash. A cache copied from another machine is therefore recomputed there. Two
campaigns on one cache at once: `lock(key)` (an exclusive lock on a file per key) lets one compute a
record while the other waits for it and then reads it.
"""
from __future__ import annotations

import ast
import contextlib
import fcntl
import functools
import hashlib
import hmac
import importlib.metadata
import importlib.util
import json
import os
import re
import secrets
import shlex
import subprocess
import threading
from pathlib import Path

from meshes.gmsh_import import import_gmsh
from problem.files import REPORTS, write_json_atomic

ROOT = Path(__file__).resolve().parent.parent
CACHE_DIR = REPORTS / "cache"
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
        except importlib.metadata.PackageNotFoundError:     # pip's dolfinx-solver-real bundles dolfinx and PETSc
            out[name] = _version_in_source(name)
    try:                                          # Debian's gmsh has no package metadata
        out["gmsh"] = import_gmsh().__version__
    except ImportError:
        out["gmsh"] = "not installed"
    out["cc"] = compiler_identity()
    return out


def _version_in_source(module: str) -> str:
    """The `__version__ = "..."` line of a package's __init__.py, read without importing it ("not installed")."""
    spec = importlib.util.find_spec(module)
    if spec is None or not spec.origin or not spec.origin.endswith("__init__.py"):
        return "not installed"
    found = re.search(r"""^__version__\s*=\s*["']([^"']+)["']""", Path(spec.origin).read_text(errors="replace"), re.M)
    return found.group(1) if found else "unknown"


def compiler_identity() -> str:
    """The C compiler that builds ancf's C (ancf/compiled.py: $CC or cc) and the first line of its
    --version, part of every key: another compiler may give other bits."""
    command = shlex.split(os.environ.get("CC") or "cc")
    try:
        run = subprocess.run([*command, "--version"], capture_output=True, text=True, timeout=30)
        first = (run.stdout or run.stderr).strip().splitlines()[:1]
    except (OSError, subprocess.SubprocessError):
        first = ["not found"]
    return " ".join(command) + ": " + (first[0] if first else "unknown")


PACKAGES = ("problem", "ancf", "reference", "meshes", "verify")   # this project's code, as far as a digest follows it


def _module_file(name: str) -> Path | None:
    """The file of a module of this project (ancf.split -> ancf/split.py), or None (another library)."""
    parts = name.split(".")
    if parts[0] not in PACKAGES:
        return None
    base = ROOT.joinpath(*parts)
    return next((p for p in (base.with_suffix(".py"), base / "__init__.py") if p.is_file()), None)


_PARSING = threading.Lock()


@functools.lru_cache(maxsize=None)
def _imported(path: Path, stamp: tuple) -> tuple:
    """The modules a file imports, at module level or inside functions (stamp: the file's mtime and size)."""
    package = path.relative_to(ROOT).with_suffix("").parts
    package = package[:-1] if package[-1] != "__init__" else package[:-1]
    names = []
    with _PARSING:                      # CPython 3.11's ast.parse is not thread-safe (gh-106905: SystemError)
        tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = ".".join(package[:len(package) - node.level + 1] if node.level else ())
            module = ".".join(x for x in (base, node.module or "") if x)
            names += [module] + [f"{module}.{a.name}" for a in node.names]    # `from . import split`
    return tuple(names)


def code_digest(*modules: str) -> str:
    """source_digest of the given modules (dotted names) and of every module of this project that they
    import, directly or through others: the code a record depends on, derived, not listed by hand."""
    files, todo = set(), list(modules)
    while todo:
        path = _module_file(todo.pop())
        if path is None or path in files:
            continue
        files.add(path)
        stat = path.stat()
        todo += _imported(path, (stat.st_mtime_ns, stat.st_size))
        files |= set(_companions(path, (stat.st_mtime_ns, stat.st_size)))
    return source_digest(*(str(p.relative_to(ROOT)) for p in sorted(files)))


COMPANION_SUFFIXES = (".c", ".h")      # the sources a module builds or reads beside it (ancf/compiled.py)


@functools.lru_cache(maxsize=None)
def _companions(path: Path, stamp: tuple) -> tuple:
    """The files beside a module (COMPANION_SUFFIXES) whose names its source mentions: the C that
    ancf/compiled.py builds, and the headers; the C files' own #include "x.h" lines are followed too."""
    text = path.read_text()
    found, todo = [], [p for p in sorted(path.parent.iterdir()) if p.suffix in COMPANION_SUFFIXES and p.name in text]
    while todo:
        p = todo.pop()
        if p in found:
            continue
        found.append(p)
        body = p.read_text(errors="replace")
        todo += [q for q in sorted(p.parent.iterdir()) if q.suffix == ".h" and f'"{q.name}"' in body]
    return tuple(found)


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


def record_key_file() -> Path:
    """Where this machine's key for the records' digests lives: $BOOMCHECK_KEY_FILE, else
    ~/.config/boomcheck/record-key; outside every cache, so that whoever can write a cache cannot sign."""
    given = os.environ.get("BOOMCHECK_KEY_FILE")
    return Path(given) if given else Path.home() / ".config" / "boomcheck" / "record-key"


@functools.lru_cache(maxsize=None)
def _record_key(path: Path) -> bytes:
    """The key in `path`, made (32 random bytes, readable by its owner only) the first time. Where it can
    be neither read nor made (a read-only home), a key of this process alone: its records are then
    trusted in this run only, and a rerun recomputes them."""
    try:
        key = path.read_bytes()
        if len(key) >= 32:
            return key
    except OSError:
        pass
    key = secrets.token_bytes(32)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "wb") as f:
            f.write(key)
    except FileExistsError:                       # another process made it meanwhile: use that one
        return path.read_bytes()
    except OSError:
        pass
    return key


def record_digest(record: dict) -> str:
    """The keyed hash (HMAC-SHA256, with this machine's key: record_key_file) that a stored record carries
    of everything else in it (ResultCache.put): an edit that recomputes a plain hash does not match it."""
    body = {k: v for k, v in record.items() if k != "record_digest"}
    blob = json.dumps(body, sort_keys=True, default=float).encode()
    return hmac.new(_record_key(record_key_file()), blob, hashlib.sha256).hexdigest()




class ResultCache:
    """One JSON file per case under reports/cache/ (or another directory)."""

    def __init__(self, directory: Path = CACHE_DIR):
        self.directory = Path(directory)

    def load(self, key: str) -> tuple[dict | None, str]:
        """(record, state): state "cached", "missing" or "damaged" (unreadable, not a record of this key,
        or changed since it was written: to be recomputed)."""
        path = self.directory / f"{key}.json"
        if not path.is_file():
            return None, "missing"
        try:
            record = json.loads(path.read_text())
        except (OSError, ValueError, RecursionError):        # JSONDecodeError, UnicodeDecodeError among them
            return None, "damaged"
        if (not isinstance(record, dict) or record.get("cache_key") != key
                or record.get("record_digest") != record_digest(record)):
            return None, "damaged"
        return record, "cached"

    def put(self, key: str, record: dict) -> dict:
        """Store a record under its key, with the key and the digest that load checks; the stored record."""
        record = {**record, "cache_key": key}
        record["record_digest"] = record_digest(record)
        write_json_atomic(self.directory / f"{key}.json", record)
        return record

    @contextlib.contextmanager
    def lock(self, key: str):
        """Exclusive use of one key among the processes sharing this cache (blocks until it is free)."""
        folder = self.directory / "locks"
        folder.mkdir(parents=True, exist_ok=True)
        with open(folder / f"{key}.lock", "a") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)
