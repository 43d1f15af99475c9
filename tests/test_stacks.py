"""The three FEniCSx stacks give one static table (issue 35): Debian 12's dolfinx 0.5.2 (.venv), Debian 13's 0.9 in
its chroot (.ci/debian13) and pip's 0.11 (.venv-pip), the same solid job on each, every w within 1e-6 relative.

Run by `make test-stacks` (the last step of .ci/run, once the three suites have built their stacks), which names the
stacks in BOOMCHECK_STACKS; skipped in the suites themselves. Where it is asked to compare a stack that is not there,
it fails: CI compares all three.
"""
import json
import os
import shutil
import subprocess
import uuid
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DEBIAN13_ROOT = Path(os.environ.get("BOOMCHECK_DEBIAN13_ROOT", "/var/cache/boomcheck/debian13"))
STACKS = ("debian12", "debian13", "pip")
LEVELS = ("coarse", "paper")
RTOL = 1e-6
ASKED = [s for s in os.environ.get("BOOMCHECK_STACKS", "").split(",") if s]


def _run(stack: str, job: dict, tmp: Path) -> dict:
    """The result of `python -m reference JOB.json` on one stack."""
    name = f"boomcheck-stacks-{uuid.uuid4().hex}"
    if stack == "debian13":                                 # the chroot sees its own /tmp, inside the root
        inside = Path("/tmp") / name
        folder = DEBIAN13_ROOT / "tmp" / name
        folder.mkdir(parents=True)
        command = ["bash", str(ROOT / ".ci" / "debian13"), "--run", "python", "-m", "reference",
                   str(inside / "job.json")]
    else:
        inside = folder = tmp / name
        folder.mkdir()
        python = ROOT / (".venv" if stack == "debian12" else ".venv-pip") / "bin" / "python"
        if not python.exists():
            pytest.fail(f"{stack}: no {python.relative_to(ROOT)} (make setup, make test-pip)")
        command = [str(python), "-m", "reference", str(inside / "job.json")]
    try:
        (folder / "job.json").write_text(json.dumps({**job, "output": str(inside / "result.json")}))
        run = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=900,
                             env={**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"})
        assert run.returncode == 0, f"{stack}: {run.stdout[-1500:]}{run.stderr[-1500:]}"
        return json.loads((folder / "result.json").read_text())
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.solid
@pytest.mark.skipif(len(ASKED) < 2, reason="compares stacks when BOOMCHECK_STACKS names two or more (make test-stacks)")
@pytest.mark.parametrize("level", LEVELS)
def test_the_stacks_give_one_static_table(level, tmp_path):
    unknown = set(ASKED) - set(STACKS)
    assert not unknown, f"BOOMCHECK_STACKS: unknown {sorted(unknown)}; the stacks are {', '.join(STACKS)}"
    job = {"kind": "static", "level": level}                # the paper's 10 cases (reference/jobs.py defaults)
    tables = {stack: _run(stack, job, tmp_path) for stack in ASKED}
    first, base = ASKED[0], tables[ASKED[0]]
    w = {(c["angle_deg"], c["tip_mass"]): c["w"] for c in base["deflections"]}
    assert len(w) == 10
    worst = 0.0
    for stack in ASKED[1:]:
        other = {(c["angle_deg"], c["tip_mass"]): c["w"] for c in tables[stack]["deflections"]}
        assert other.keys() == w.keys()
        for case, value in w.items():
            worst = max(worst, abs(other[case] / value - 1))
            assert other[case] == pytest.approx(value, rel=RTOL), f"{stack} against {first}, {case}"
        for unit, value in base["unit"].items():
            assert tables[stack]["unit"][unit] == pytest.approx(value, rel=RTOL, abs=1e-12), f"{stack}, {unit}"
    versions = {stack: tables[stack]["versions"].get("dolfinx") for stack in ASKED}
    print(f"level {level}: {versions}; largest relative difference in w {worst:.2e}")
