"""The one atomic writer of the suite: a result file is whole or absent, never half-written; and where
results go by default (`REPORTS`).

A file is written to a temporary name beside its path (same directory; ending in .tmp, or in the
path's own suffix for writers that go by it, like gmsh) and moved into place with os.replace; on an error or
an interruption the temporary file is removed. The file gets the permissions of a plain open() under
the process's umask (0644 under the usual 022), not mkstemp's private 0600.
"""
from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

# Where reports and the result caches go unless a command is told otherwise: $BOOMCHECK_REPORTS, else the
# repository's reports/ (the test suite points it at a temporary folder: tests/conftest.py).
REPORTS = Path(os.environ.get("BOOMCHECK_REPORTS") or Path(__file__).resolve().parents[1] / "reports")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _umask()


@contextlib.contextmanager
def atomic_path(path, keep_suffix: bool = False):
    """A temporary path beside `path` to write to; moved onto `path` when the block ends without error."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                               suffix=path.suffix if keep_suffix else ".tmp")
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def atomic_directory(path):
    """A new temporary folder beside `path` to fill; when the block ends without error it replaces
    `path` whole (the old folder, if any, is moved aside and removed), so that `path` holds either the
    old content or all of the new, never a mixture. On an error or an interruption the temporary folder
    is removed and `path` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".partial"))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~_UMASK)
        old = None
        if path.exists():
            old = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".old"))
            os.replace(path, old / "previous")
        os.replace(tmp, path)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def write_text_atomic(path, text, mode: str = "w") -> None:
    """Write text (or bytes with mode="wb") atomically."""
    with atomic_path(path) as tmp, open(tmp, mode) as f:
        f.write(text)


def write_json_atomic(path, data) -> None:
    write_text_atomic(path, json.dumps(data, indent=1, sort_keys=True, default=float))


def check_can_create(path) -> Path:
    """`path` (a file or folder still to be written), checked before any work: its nearest existing
    ancestor is a folder in which something can really be made (a probe folder is made and removed there:
    permissions alone say nothing of /proc, a read-only mount or a full disk). OSError naming the place."""
    import errno
    path = Path(path)
    parent = path.parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "is a file, so nothing can be made in it", str(parent))
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".boomcheck-probe-", dir=parent))
    except OSError as err:
        raise OSError(err.errno, f"nothing can be made there ({err.strerror or err})", str(parent)) from None
    return path


def file_digest(path) -> str:
    """The SHA-256 of a file's bytes (hex), read in blocks."""
    import hashlib
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()
