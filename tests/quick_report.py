"""The quick campaign's report built once per test session in a temporary directory, with its own
results cache there (the tree's reports/cache is never touched): for the tests that open the report
in a browser (test_report_browser.py) and read its ParaView files back (test_paraview.py).

The campaign is paper.toml's [quick] subset without the split-iteration study (its own tests cover
it) and with a lighter dynamic part (N = 10, 22, 28; the modal reference on the coarse level only):
the coarse and paper solid levels, the 3D picture, and the dynamics (paper profile, 0 kg, 6 s), so
that every kind of figure, the animation and every kind of ParaView file is in the report.
"""
import dataclasses
import tempfile
from pathlib import Path

_BUILT = {}


def build(tmp_root: Path):
    """(campaign, results, report directory); computed on the first call of the session."""
    if "report" not in _BUILT:
        from verify.__main__ import DEFAULT_CAMPAIGN
        from verify.cache import ResultCache
        from verify.campaign import load_campaign, run_campaign
        from verify.report import write_report
        c = load_campaign(DEFAULT_CAMPAIGN, quick=True)
        c = dataclasses.replace(c, split_study=None, dynamic=dataclasses.replace(
            c.dynamic, levels=("coarse",), node_counts=(10, 22, 28)))
        results = run_campaign(c, progress=lambda s: print(s, flush=True), cache=ResultCache(tmp_root / "cache"))
        _BUILT["report"] = (c, results, write_report(results, tmp_root / "report"))
    return _BUILT["report"]


def for_humans(name: str) -> Path:
    """A stable place under the system's temporary directory where a person can look at a test's output."""
    folder = Path(tempfile.gettempdir()) / "boomcheck-tests"
    folder.mkdir(parents=True, exist_ok=True)
    return folder / name
