"""ancf.compiled: the C Newmark loop is built once, atomically, into its build folder, and a machine that
cannot build it gets one clear line; the loop stepped in pieces gives the same run as in one piece."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ancf import dynamics
from ancf import loop as loop_module
from ancf.assembly import assemble
from problem import luffing
from problem.boom import PAPER

ROOT = Path(__file__).resolve().parents[1]


def _run(tmp_path, env_extra, t_end="0.05"):
    env = {**os.environ, **env_extra}
    out = tmp_path / "w.csv"
    run = subprocess.run([sys.executable, "-m", "ancf", "--nodes", "10", "--t-end", t_end,
                          "--output", str(out)], cwd=ROOT, env=env, capture_output=True, text=True,
                         stdin=subprocess.DEVNULL, timeout=300)
    return run, out


def test_a_missing_compiler_is_one_line_and_no_result(tmp_path):
    run, out = _run(tmp_path, {"CC": str(tmp_path / "no-such-cc"), "BOOMCHECK_BUILD_DIR": str(tmp_path / "b")})
    assert run.returncode == 2
    assert "need a C compiler" in run.stderr and "apt-get install gcc" in run.stderr
    assert "Traceback" not in run.stderr and not out.exists()


def test_a_compiler_that_refuses_says_so(tmp_path):
    run, out = _run(tmp_path, {"CC": "false", "BOOMCHECK_BUILD_DIR": str(tmp_path / "b")})
    assert run.returncode == 2 and "could not build constraints.c newmark_loop.c" in run.stderr
    assert "Traceback" not in run.stderr and not out.exists()
    assert not list((tmp_path / "b").glob("*.so"))          # nothing half-built left as a library


def test_a_build_folder_that_cannot_be_made_names_itself(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    run, out = _run(tmp_path, {"BOOMCHECK_BUILD_DIR": str(blocker / "build")})
    assert run.returncode == 2 and "BOOMCHECK_BUILD_DIR" in run.stderr and str(blocker) in run.stderr
    assert "Traceback" not in run.stderr and not out.exists()


def test_two_processes_building_at_once_both_run_and_leave_one_library(tmp_path):
    env = {**os.environ, "BOOMCHECK_BUILD_DIR": str(tmp_path / "b")}
    runs = [subprocess.Popen([sys.executable, "-m", "ancf", "--nodes", "4", "--t-end", "0.02",
                              "--output", str(tmp_path / f"w{i}.csv")], cwd=ROOT, env=env,
                             stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            for i in range(2)]
    assert [p.wait(timeout=300) for p in runs] == [0, 0]
    assert len(list((tmp_path / "b").glob("ancf-*.so"))) == 1
    assert not list((tmp_path / "b").glob("*.partial"))
    assert (tmp_path / "w0.csv").read_text() == (tmp_path / "w1.csv").read_text()


@pytest.mark.parametrize("method", ["newton", "frozen-tangent"])
def test_the_loop_in_pieces_is_the_loop_in_one_piece(method):
    """simulate with an observer every 7 levels runs the compiled loop in pieces of 7 steps (and restarts
    it at the paper profile's stop): the same numbers, and the observer sees exactly levels 0, 7, 14, ..."""
    model = assemble(PAPER, 10)
    whole = dynamics.simulate(model, luffing.PAPER, dt=2e-3, t_end=0.6, method=method)
    seen = []
    pieces = dynamics.simulate(model, luffing.PAPER, dt=2e-3, t_end=0.6, method=method,
                               observe=lambda k, s: seen.append((k, s.t, s.e.copy())), observe_every=7)
    for name in ("tip_deflection", "multipliers", "iterations", "constraint_residual"):
        np.testing.assert_array_equal(getattr(pieces, name), getattr(whole, name))
    assert [k for k, _, _ in seen] == list(range(0, whole.t.size, 7))
    k, t, e = seen[-1]
    assert t == whole.t[k] and dynamics.tip_deflection(model, e, whole.phi[k]) == whole.tip_deflection[k]


def test_one_newmark_step_is_one_step_of_the_loop():
    """newmark_step (one compiled step) from the restarted start gives the loop's first level."""
    model = assemble(PAPER, 10)
    run = dynamics.simulate(model, luffing.PAPER, dt=1e-3, t_end=0.001)
    start = dynamics.restart(model, dynamics.initial_state(model, luffing.PAPER), luffing.PAPER)
    state, iterations, residual = dynamics.newmark_step(dynamics.newmark(model, 1e-3), start, luffing.PAPER)
    assert iterations == run.iterations[1] and residual == run.constraint_residual[1]
    assert dynamics.tip_deflection(model, state.e, run.phi[1]) == pytest.approx(run.tip_deflection[1], rel=1e-13)


def test_the_loop_refuses_arrays_it_would_write_past():
    """The C writes through the arrays' addresses: a wrong size, type or layout is a ValueError first,
    not a crash or a silent overwrite."""
    model = assemble(PAPER, 4)
    nm = dynamics.newmark(model, 1e-3)
    loop = loop_module.Loop(nm, True, 1e-14, 50, None)
    start = dynamics.restart(model, dynamics.initial_state(model, luffing.PAPER), luffing.PAPER)
    t = np.array([0.0, 1e-3, 2e-3])
    phi = np.array([luffing.PAPER(x)[0] for x in t])

    def arrays(**changed):
        out = {"e": start.e.copy(), "v": start.v.copy(), "a": start.a.copy(), "lam": start.multipliers.copy(),
               "w": np.zeros(3), "residual": np.zeros(3), "iterations": np.zeros(3, dtype=np.int64),
               "multipliers": np.zeros((3, 7))}
        return {**out, **changed}
    loop.run(t, phi, **arrays())                                            # the right ones run
    for bad in ({"w": np.zeros(2)}, {"iterations": np.zeros(3)}, {"e": np.zeros(2 * model.n_dof)[::2]},
                {"multipliers": np.zeros((2, 7))}):
        with pytest.raises(ValueError, match="the compiled loop's"):
            loop.run(t, phi, **arrays(**bad))


def test_the_c_structs_and_the_ctypes_structures_agree_at_load():
    """Issue 36, 4: the sizes and structs live in ancf/layout.h; the library checks them against
    ancf/compiled.py's Structures when it loads (it loaded here), and a Structure with one field more, or a size
    changed on one side, is a LayoutError that names it, not memory corruption."""
    import ctypes

    from ancf import compiled
    lib = compiled.library()
    compiled.check_layout(lib)
    here = compiled.layout_here()
    grown = [(name, size + ctypes.sizeof(ctypes.c_double) if name == "sizeof(Problem)" else size)
             for name, size in here]
    with pytest.raises(compiled.LayoutError, match=r"sizeof\(Problem\) is \d+ in the C and \d+ here"):
        compiled.check_layout(lib, grown)
    with pytest.raises(compiled.LayoutError, match="N_LOCAL is 12 in the C and 13 here"):
        compiled.check_layout(lib, [("N_LOCAL", 13)] + here[1:])


def test_every_c_file_takes_its_sizes_from_the_one_header():
    """N_LOCAL and N_CONS are defined in ancf/layout.h only (they were copied into three C files)."""
    import re
    root = Path(__file__).resolve().parents[1] / "ancf"
    defined = {p.name for p in [*root.glob("*.c"), *root.glob("*.h")]
               if re.search(r"#define\s+N_(LOCAL|CONS)\b", p.read_text())}
    assert defined == {"layout.h"}
