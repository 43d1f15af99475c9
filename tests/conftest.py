"""Shared fixtures. The suite writes only into temporary directories: its campaign results go to a
session's temporary cache, ancf's compiled loop is built into a session's folder, and the default place
of reports and caches (problem.files.REPORTS) is a temporary folder that must stay empty, so that a
test that forgets its --out or --cache fails, and a campaign the user runs in this checkout meanwhile
is not mistaken for one (generated meshes in meshes/cache may be shared)."""
import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest

# Before any module of the project is imported: problem.files reads it once.
REPORTS = Path(tempfile.mkdtemp(prefix="boomcheck-test-reports-"))
os.environ["BOOMCHECK_REPORTS"] = str(REPORTS)
# The records' digest key (verify/cache.py record_key_file) in a temporary folder, not the user's home.
KEYS = Path(tempfile.mkdtemp(prefix="boomcheck-test-key-"))
os.environ["BOOMCHECK_KEY_FILE"] = str(KEYS / "record-key")
for _folder in (REPORTS, KEYS):              # removed when this process (the session, or an xdist worker) ends
    atexit.register(shutil.rmtree, _folder, ignore_errors=True)


# The session fixtures that run a campaign: the tests that use them run on one pytest-xdist worker, so
# that each is built once (`make test` runs the suite on two workers, --dist loadgroup).
CAMPAIGN_FIXTURES = {"quick", "quick_report"}


def pytest_collection_modifyitems(items):
    """Each test's xdist group: "campaign" for those that use a campaign fixture, else its module (its
    module-scoped fixtures are then built once too)."""
    for item in items:
        group = "campaign" if CAMPAIGN_FIXTURES & set(item.fixturenames) else item.module.__name__
        item.add_marker(pytest.mark.xdist_group(group))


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
    """Fails the session if a test wrote where reports and caches go by default (its cache included)."""
    import shutil
    from problem.files import REPORTS as default
    assert default == REPORTS, f"problem.files was imported before tests/conftest.py set BOOMCHECK_REPORTS ({default})"
    yield
    written = sorted(_tree(REPORTS))
    shutil.rmtree(REPORTS, ignore_errors=True)
    assert not written, f"tests wrote into the default reports folder {REPORTS}: {written[:10]}"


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
