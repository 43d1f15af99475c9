"""ancf's C: the constraints and the moment (ancf/constraints.c, their one definition), the Newmark loop
(ancf/newmark_loop.c), the banded Cholesky (ancf/band.c), the paper's split iteration (ancf/split.c) and
what the iterations share (ancf/iteration.c), built once per source into one library with the system's C
compiler, loaded with ctypes.

Why C through ctypes: a step of the luffing boom is one banded solve of 12 N unknowns and a Newton
iteration on 19 equations, some 10 us of arithmetic, and from Python it is some 100 numpy calls. A
compiled loop runs the whole interval in one call. The C files need no system headers and no Python API, so
one build serves every Python and numpy; ctypes is in the standard library and loads it in
milliseconds (numba would add half a second to every process, Cython a build step to the install).
The compiler is the one dolfinx's FFCx already needs (Debian's gcc), found as $CC or `cc`. The
constraints are C too so that the loop and every Python solver (ancf.constraints) use one definition.

The library is built into $BOOMCHECK_BUILD_DIR, else $XDG_CACHE_HOME/boomcheck (~/.cache/boomcheck),
under a name that carries the digest of the source and of the compiler command, written to a
temporary file and moved into place whole, so that processes building at once do not see half a file.
"""
from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import shlex
from pathlib import Path

from problem.boom import ProblemError

SOURCES = tuple(Path(__file__).with_name(name)
                for name in ("constraints.c", "newmark_loop.c", "band.c", "split.c", "iteration.c"))
HEADERS = tuple(Path(__file__).with_name(name)
                for name in ("layout.h", "iteration.h", "split.h"))   # included: in the digest
FLAGS = ("-O3", "-shared", "-fPIC", "-fno-math-errno")   # generic x86-64, no -ffast-math: the same bits on every
# machine; sqrt sets no errno, so that it is an instruction and the library needs no libm


class CompilerError(ProblemError):
    """The loop cannot be built: no C compiler, or it refused the source (the message says which)."""


class LayoutError(CompilerError):
    """The C's sizes and structs (ancf/layout.h) and this module's ctypes Structures disagree."""


def build_dir() -> Path:
    """Where the built library is kept (module doc)."""
    if os.environ.get("BOOMCHECK_BUILD_DIR"):
        return Path(os.environ["BOOMCHECK_BUILD_DIR"])
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "boomcheck"


def _build(target: Path, command: list[str]) -> None:
    import shutil                        # these three here, not at the top: most processes find the library built
    import subprocess
    import tempfile
    if not command or shutil.which(command[0]) is None:
        name = command[0] if command else "$CC"
        raise CompilerError(f"ancf's constraints and Newmark loop are C and need a C compiler: {name!r} was not "
                            "found (Debian: apt-get install gcc, or set CC to one)")
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, partial = tempfile.mkstemp(prefix=target.name + ".", suffix=".partial", dir=target.parent)
    os.close(fd)
    try:
        run = subprocess.run([*command, *FLAGS, "-o", partial, *map(str, SOURCES)], capture_output=True, text=True)
        if run.returncode != 0:
            tail = "\n".join((run.stderr or run.stdout).strip().splitlines()[-5:])
            names = " ".join(source.name for source in SOURCES)
            raise CompilerError(f"{' '.join(command)} could not build {names} (exit {run.returncode}):\n{tail}")
        os.replace(partial, target)
    finally:
        if os.path.exists(partial):
            os.unlink(partial)


@functools.lru_cache(maxsize=None)
def library() -> ctypes.CDLL:
    """The loaded loop, built first if this source and compiler have no library yet."""
    command = shlex.split(os.environ.get("CC") or "cc")
    text = b"".join(f.read_bytes() for f in (*SOURCES, *HEADERS)) + " ".join([*command, *FLAGS]).encode()
    target = build_dir() / f"ancf-{hashlib.sha256(text).hexdigest()[:16]}.so"
    if not target.exists():
        try:
            _build(target, command)
        except OSError as err:
            raise CompilerError(f"{err.filename or target.parent}: {err.strerror or err} (the build folder of "
                                "ancf's C; set BOOMCHECK_BUILD_DIR to one that can be written)") from None
    lib = ctypes.CDLL(str(target))
    for name, (restype, *argtypes) in SIGNATURES.items():
        function = getattr(lib, name)
        function.restype, function.argtypes = restype, argtypes
    check_layout(lib)
    return lib


def layout_here() -> list[tuple[str, int]]:
    """What ancf/layout.h's layout() reports, as this side has it: N_LOCAL, N_CONS and the sizes of the
    Structures below, in layout()'s order."""
    return [("N_LOCAL", N_LOCAL), ("N_CONS", N_CONS)] + [
        (f"sizeof({s.__name__})", ctypes.sizeof(s)) for s in (Csr, Problem, Levels, Split, Condensed, SplitRule)]


def check_layout(lib, here: list[tuple[str, int]] | None = None) -> None:
    """A LayoutError naming every size on which the built C and this module disagree."""
    here = layout_here() if here is None else here
    out = (ctypes.c_long * len(here))()
    lib.layout(out)
    wrong = [f"{name} is {c} in the C and {py} here" for (name, py), c in zip(here, out) if c != py]
    if wrong:
        raise LayoutError("ancf/layout.h and ancf/compiled.py disagree: " + "; ".join(wrong)
                          + " (change the struct or size on both sides)")


# ancf/layout.h's sizes on this side (ancf.constraints takes them from here; check_layout compares them with the C's)
N_LOCAL = 12              # A1 r, A1 r_y, A2 r, A2 r_y: the local coordinates the constraints and the moment touch
N_CONS = 7                # the seven constraints, eqs. 30-36

_P, _L, _D = ctypes.c_void_p, ctypes.c_long, ctypes.c_double
SIGNATURES = {            # name: (result, arguments...), as in the C files; arrays are pointers to float64
    "constraint_value": (None, _P, _D, _D, _D, _P),
    "constraint_jacobian": (None, _P, _P),
    "add_constraint_curvature": (None, _P, _D, _P),
    "add_moment_force": (None, _P, _D, _P),
    "add_moment_stiffness": (None, _P, _D, _P),
    "constraint_terms": (None, _P, _P, _D, _D, _D, _D, _P, _P, _P, _P),
    "sigma_coefficients": (None, _D, _D, _D, _P, _P),
    "newmark_predict": (None, _P, _D, _D, _D, _D, *[_P] * 9),
    "newmark_update": (None, *[_P] * 7),
    "newmark_steps": (_L, _P, _P, _L, *[_P] * 11),
    "layout": (None, _P),
    "band_cholesky": (_L, _L, _L, _P),
    "band_solve": (None, _L, _L, _P, _L, _P),
    "band_multiply": (None, _L, _L, _P, _L, _P, _P),
    "paper_split": (_L, _P, _P, _P, _P, _P, _P, _P),
    "condensed_turn": (None, _P, _D, _D, *[_P] * 6),
    "condensed_load": (None, *[_P] * 7),
    "condensed_displacement": (None, *[_P] * 7),
}


class Csr(ctypes.Structure):
    """layout.h's Csr."""

    _fields_ = [("ptr", _P), ("idx", _P), ("val", _P)]


class Split(ctypes.Structure):
    """split.h's Split: ancf.split.Condensation's arrays."""

    _fields_ = [("n_rest", _L), ("rest", _P), ("dependent", _P), ("forced", _P), ("d_local", _P), ("x_local", _P),
                ("A_DR", _P), ("Y", _P), ("Z", _P), ("S", _P), ("T", _P)]


class Condensed(ctypes.Structure):
    """split.h's Condensed."""

    _fields_ = [("x0", _P), ("y0_X", _P), ("Y_X", _P), ("Z_X", _P), ("S", _P), ("T", _P), ("h", _P),
                ("hinge_offset", _D), ("moment", _D), ("pin_x", _D), ("pin_y", _D), ("d_local", _P), ("x_local", _P)]


class SplitRule(ctypes.Structure):
    """split.h's SplitRule."""

    _fields_ = [("p", _D), ("tol", _D), ("max_iter", _L), ("window", _L), ("factor", _D), ("stuck", _D)]


class Problem(ctypes.Structure):
    """layout.h's Problem, field for field."""

    _fields_ = [("n_vec", _L), ("lower", Csr), ("upper", Csr), ("inv_diag", _P), ("mass", Csr),
                ("weight", _P), ("Z", Csr), ("W", _P),
                ("local", _P), ("e0_bar", _P), ("second_order", _L), ("k_load", Csr), ("k_pin", Csr),
                ("gravity", _D), ("hinge_offset", _D), ("moment", _D), ("length", _D), ("h", _D),
                ("beta", _D), ("gamma", _D), ("tol", _D), ("constraint_tol", _D),
                ("max_iter", _L), ("exact", _L), ("tip", _L), ("window", _L), ("factor", _D), ("stuck", _D),
                ("split", _L), ("split_rule", SplitRule), ("split_blocks", Split), ("rest_lower", Csr),
                ("rest_upper", Csr), ("rest_inv_diag", _P)]


class Levels(ctypes.Structure):
    """layout.h's Levels."""

    _fields_ = [("c", _P), ("s", _P), ("pin_x", _P), ("pin_y", _P)]
