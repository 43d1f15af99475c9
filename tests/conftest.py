"""Shared fixtures. The suite writes only into temporary directories: its campaign results go to a
session's temporary cache, ancf's compiled loop is built into a session's folder, and `reports/` of the
working tree is checked unchanged at the end (generated meshes in meshes/cache may be shared)."""
import os
from pathlib import Path

import pytest

REPORTS = Path(__file__).resolve().parents[1] / "reports"


def _tree(path: Path) -> dict:
    if not path.is_dir():
        return {}
    return {str(p.relative_to(path)): p.stat().st_mtime_ns for p in path.rglob("*") if p.is_file()}


@pytest.fixture(scope="session", autouse=True)
def build_dir(tmp_path_factory):
    """ancf.compiled builds its loop here, not in the user's ~/.cache (subprocesses inherit it)."""
    folder = tmp_path_factory.mktemp("build")
    previous = os.environ.get("BOOMCHECK_BUILD_DIR")
    os.environ["BOOMCHECK_BUILD_DIR"] = str(folder)
    yield folder
    if previous is None:
        os.environ.pop("BOOMCHECK_BUILD_DIR")
    else:
        os.environ["BOOMCHECK_BUILD_DIR"] = previous


@pytest.fixture(scope="session", autouse=True)
def reports_untouched():
    """Fails the session if a test wrote into the working tree's reports/ (its cache included)."""
    before = _tree(REPORTS)
    yield
    after = _tree(REPORTS)
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k))
    assert not changed, f"tests wrote into {REPORTS}: {changed[:10]}"


@pytest.fixture(scope="session")
def campaign_cache(tmp_path_factory):
    """One temporary result cache for the session's campaign runs (verify.cache.ResultCache)."""
    from verify.cache import ResultCache
    return ResultCache(tmp_path_factory.mktemp("campaign-cache"))


@pytest.fixture(scope="session")
def quick(campaign_cache):
    """(campaign, results) of the quick campaign without dynamics, in the session's cache."""
    from verify import baseline
    return baseline.quick_results(progress=lambda s: print(s, flush=True), cache=campaign_cache)


@pytest.fixture(scope="session")
def quick_report(campaign_cache, tmp_path_factory):
    """(campaign, results, report directory) of tests/quick_report.py's campaign, built once."""
    from tests.quick_report import build
    return build(campaign_cache, tmp_path_factory.mktemp("quick-report"))
