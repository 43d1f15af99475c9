"""The quick campaign's report for the tests that open it in a browser (test_report_browser.py) and
read its ParaView files back (test_paraview.py); tests/conftest.py builds it once per session in a
temporary directory, its results in the session's temporary cache (never the tree's reports/cache).

The campaign is paper.toml's [quick] subset without the split-iteration study (its own tests cover
it), with the ParaView files that [quick] leaves out, and with a lighter dynamic part (N = 10, 22, 28 only):
the coarse and paper solid levels, the 3D picture, and the dynamics (paper profile, 0 kg, 6 s), so
that every kind of figure, the animation and every kind of ParaView file is in the report.
"""
import dataclasses
import getpass
import tempfile
from pathlib import Path

def build(cache, out: Path):
    """(campaign, results, report directory) of that campaign, its results in `cache` (a ResultCache)."""
    from verify.campaign import DEFAULT_CAMPAIGN, load_campaign, run_campaign
    from verify.report import write_report
    from verify.verdict import evaluate
    c = load_campaign(DEFAULT_CAMPAIGN, quick=True)
    c = c.with_(split_study=None, paraview=True, dynamic=dataclasses.replace(c.dynamic, node_counts=(10, 22, 28)))
    results = run_campaign(c, progress=lambda s: print(s, flush=True), cache=cache)
    return c, results, write_report(results, evaluate(results), out)


def for_humans(name: str) -> Path:
    """A stable place under the system's temporary directory where a person can look at a test's output."""
    folder = Path(tempfile.gettempdir()) / f"boomcheck-tests-{getpass.getuser()}"      # one per user: none shares it
    folder.mkdir(parents=True, exist_ok=True)
    return folder / name
