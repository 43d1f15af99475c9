"""The linter (ruff, configured in pyproject.toml) over the whole tree: unused imports and names,
undefined names, lines beyond the chosen length."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    out = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "."], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert "No module named ruff" not in out.stderr, "ruff is a dev dependency: make setup installs it"
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-1000:]
