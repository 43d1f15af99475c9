"""The README reads as it says: its Python example runs, its campaign file is a campaign, its links lead somewhere."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _block(heading: str, language: str) -> str:
    return re.search(rf"## {heading}.*?```{language}\n(.*?)```", README, re.S).group(1)


def test_the_readme_is_short():
    """Issue 36: a README for users of at most about 200 lines; the reference is docs/usage.md."""
    assert len(README.splitlines()) <= 200


def test_every_link_of_the_readme_and_the_docs_resolves():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    for page in pages:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", page.read_text()):
            if "://" not in target:
                assert (page.parent / target).exists(), f"{page.name} links to {target}, which does not exist"


def test_the_readmes_campaign_file_is_a_campaign(tmp_path):
    """The TOML of "Verify your own boom" loads (every key known, every value checked), with the reference and the
    dynamics it asks for."""
    from verify.campaign import load_campaign
    path = tmp_path / "my-boom.toml"
    path.write_text(_block("Verify your own boom", "toml"))
    c = load_campaign(path)
    assert c.name == "my-boom" and c.boom.length == 10.0 and c.boom.pin_distance == 2.0
    assert c.solid_levels == ("coarse", "paper", "fine") and c.dynamic.levels == ("coarse", "paper", "fine")


@pytest.mark.solid
def test_the_readmes_python_example_runs_as_printed():
    """The README's "From Python" block, run as a script: its two lines of figures."""
    out = subprocess.run([sys.executable, "-c", _block("From Python", "python")], cwd=ROOT, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    static, dynamic = out.stdout.splitlines()
    assert abs(float(re.search(r"\(([-+0-9.]+) %\)", static).group(1))) < 1.0      # assumed-shear against the solid
    assert float(re.search(r"gap ([0-9.]+) %", dynamic).group(1)) < 3.0             # the element row's 3 % of the swing
