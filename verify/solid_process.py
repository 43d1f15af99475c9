"""The solid's units of work in their own processes: `python -m <module> ... --json FILE`, under
`mpirun -n ranks` when the campaign's [reference] ranks asks for more than one.

A subprocess returns its memory (PETSc's and MUMPS's are not given back to the system by a Python
process that goes on), keeps dolfinx's MPI out of the campaign process, and lets one setting spread
the solid over ranks. Its lines are passed on as progress (FFCx's compiler log left out).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from .cache import ROOT


def command(module: str, args: list[str], ranks: int, out: Path) -> list[str]:
    cmd = [sys.executable, "-m", module, *args, "--json", str(out)]
    return (["mpirun", "-n", str(ranks)] + cmd) if ranks > 1 else cmd


def run(module: str, args: list[str], ranks: int, progress, what: str) -> dict:
    """The JSON that `python -m module args --json FILE` writes; RuntimeError naming `what` if it fails."""
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "result.json"
        proc = subprocess.Popen(command(module, args, ranks, out), cwd=ROOT, env=env,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        lines = []
        for line in proc.stdout:
            line = line.rstrip()
            if line.startswith("INFO:"):          # FFCx's compiler log
                continue
            lines.append(line)
            progress(f"      {line}")
        if proc.wait() != 0 or not out.is_file():
            raise RuntimeError(f"{what} failed (exit {proc.returncode}): " + " / ".join(lines[-3:]))
        return json.loads(out.read_text())
