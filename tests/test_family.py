"""The family of booms (verify/campaigns/family.toml, verify/family.py): what it spans, its checks before
any work, and CI's subset run through its campaigns, so that a regression on a boom other than the
paper's fails CI."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from verify.config import CampaignError
from verify.family import FAMILY, exit_status, load_family, run_family

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def family():
    return load_family(FAMILY)


def test_the_family_spans_the_booms_users_bring(family):
    """The committed family covers what issue 30 asks of it: L/h from 20 to 150, rectangles and boxes with
    walls to h/t = 50, the pin at 10-40 % of L, angles to 75 deg, both luffing profiles, and tip masses
    to about 5 % of L in linear tip deflection (Euler-Bernoulli, reference/beam_theory.py)."""
    from reference.beam_theory import tip_deflection
    from verify.campaign import campaign_from_data
    campaigns = [campaign_from_data(t, name) for name, t in family["members"].items()]
    assert len(campaigns) >= 8
    slender = [c.boom.length / c.boom.height for c in campaigns]
    assert min(slender) <= 20 and max(slender) >= 150
    boxes = [c.boom for c in campaigns if c.boom.section == "box"]
    assert len(boxes) >= 2 and len(boxes) < len(campaigns)
    assert max(max(b.height / b.flange_thickness, b.width / b.web_thickness) for b in boxes) >= 50
    pins = [c.boom.pin_distance / c.boom.length for c in campaigns]
    assert min(pins) <= 0.1 + 1e-9 and max(pins) >= 0.4 - 1e-9
    assert max(max(c.angles_deg) for c in campaigns) >= 75
    assert {p for c in campaigns for p in c.dynamic.profiles} == {"paper", "smoothed"}
    reach = [abs(tip_deflection(c.boom.with_(tip_mass=max(c.tip_masses)), 0.0)) / c.boom.length for c in campaigns]
    assert min(reach) < 0.01 and 0.04 <= max(reach) <= 0.06


@pytest.mark.parametrize("change,message", [
    ('[[member]]\nname = "x"\nbom = {}\n', r"unknown table \[bom\] \(did you mean boom\?\)"),
    ('[[member]]\nname = "x"\nboom = { lenght = 3.0 }\n', "lenght"),
    ('[[member]]\nname = "x"\nboom = { length = 3.0, height = 0.02, width = 0.02, pin_distance = 1.0, '
     'hinge_offset = 0.1 }\nstatic = { tip_masses = [0.0, 1e4] }\n', "far beyond the range of the models"),
    ('[[member]]\nname = "../x"\n', "name"),
    ('[family]\nci = ["nobody"]\n[[member]]\nname = "x"\n', r"\[family\] ci: unknown member 'nobody'"),
])
def test_a_bad_member_is_refused_before_any_work(tmp_path, change, message):
    f = tmp_path / "family.toml"
    f.write_text('[template.static]\nnode_counts = [4]\nangles_deg = [0]\n[template.reference]\nsolid_levels = []\n'
                 '[template.acceptance]\ngated_nodes = 4\n' + change)
    with pytest.raises(CampaignError, match=message):
        load_family(f)


@pytest.fixture(scope="module")
def serial(family, tmp_path_factory):
    """(rows, out) of CI's members' --quick campaigns run one after another, on a cache of their own."""
    from verify.cache import ResultCache
    tmp = tmp_path_factory.mktemp("family-serial")
    rows = run_family(family, family["ci"], True, tmp / "family", cache=ResultCache(tmp / "cache"), progress=print)
    return rows, tmp / "family"


def test_cis_members_complete_their_quick_campaigns(family, serial):
    """CI's members (family.toml [family] ci) through their --quick campaigns: each completes (no unit
    fails), its static gate row at N = 28 passes against the solid with the reference's own error, and
    the summary names every member."""
    rows, out = serial
    assert [r["name"] for r in rows] == family["ci"]
    for r in rows:
        assert r["outcome"] in ("PASS", "FAIL") and not r["incomplete"], (r["name"], r.get("incomplete"))
        static = r["gate"]["static"]
        assert static["verdict"] == "PASS", (r["name"], static)
        assert static["reference_error"] < 0.001 and static["worst_bound"] < static["tolerance"]
        assert (out / r["name"] / "index.html").is_file()
    page = (out / "index.html").read_text()
    assert all(f"href='{name}/index.html'" in page for name in family["ci"])
    stored = json.loads((out / "family.json").read_text())
    assert [m["name"] for m in stored["members"]] == family["ci"]
    assert exit_status(rows) in (0, 1)


def _same_rows(a: list[dict], b: list[dict]) -> bool:
    """Two runs' summary rows agree number for number (verify/compare.py: NaN is NaN), but for what differs
    from run to run by its nature (wall time, peak memory)."""
    from verify.compare import differences
    strip = lambda rows: {"rows": [{k: v for k, v in r.items() if k not in ("seconds", "peak_memory_bytes")}
                                   for r in rows]}
    found = differences(strip(a), strip(b))
    assert not found, found
    return True


def test_a_local_cluster_of_two_workers_gives_the_serial_results(family, serial, tmp_path):
    """--jobs 2: CI's members as independent jobs on a dask LocalCluster of 2 worker processes, on a cache
    of their own (every unit computed again), give the serial run's results number for number
    (verify/compare.py, rtol 0), the summary's rows in the family's order, each member's lines in its
    log; no worker process is left after."""
    pytest.importorskip("distributed")
    import psutil
    from verify.cache import ResultCache
    from verify.compare import differences
    from verify.report import load_results
    rows, out = serial
    lines = []
    parallel = run_family(family, list(reversed(family["ci"])), True, tmp_path / "family", jobs=2,
                          cache=ResultCache(tmp_path / "cache"), progress=lines.append)
    assert [r["name"] for r in parallel] == list(reversed(family["ci"]))
    assert _same_rows(list(reversed(parallel)), rows)
    for name in family["ci"]:
        assert differences(load_results(out / name / "results.json")[0],
                           load_results(tmp_path / "family" / name / "results.json")[0]) == []
        assert (tmp_path / "family" / f"{name}.log").stat().st_size > 0
    stored = json.loads((tmp_path / "family" / "family.json").read_text())
    assert [m["name"] for m in stored["members"]] == family["ci"]           # the family's order
    assert any("LocalCluster of 2 worker processes" in line for line in lines)
    workers = [p for p in psutil.Process().children(recursive=True) if "spawn_main" in _command(p)]
    assert not workers, workers


def test_ctrl_c_stops_the_jobs_and_leaves_no_process(family, tmp_path):
    """Ctrl-C on the terminal (SIGINT to the command's process group) while the members' campaigns run on
    the embedded cluster: exit 130 with one line, and no worker nor solid process is left."""
    pytest.importorskip("distributed")
    import psutil
    cmd = [sys.executable, "-m", "verify", "family", "--quick", "--ci", "--jobs", "2", "--out",
           str(tmp_path / "family"), "--cache", str(tmp_path / "cache")]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline, solids = time.monotonic() + 60, []
        while time.monotonic() < deadline and proc.poll() is None:
            solids = [p for p in psutil.Process(proc.pid).children(recursive=True) if "reference" in _command(p)]
            if len(solids) >= 2:                         # both members' campaigns are running their solids
                break
            time.sleep(0.2)
        assert len(solids) >= 2, "the members' solids did not start"
        below = psutil.Process(proc.pid).children(recursive=True)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, (out, err)
    assert err.strip().splitlines() == [f"interrupted: every step that finished is kept in {tmp_path / 'cache'}; "
                                        "rerun to resume"], err
    gone, alive = psutil.wait_procs(below, timeout=10)
    assert not alive, [p.cmdline() for p in alive]


def _command(process) -> str:
    """A process's command line ("" once it has ended or is a zombie)."""
    import psutil
    try:
        return " ".join(process.cmdline())
    except psutil.Error:
        return ""


@pytest.mark.parametrize("argv,message", [
    (["--jobs", "0"], "--jobs must be a whole number of at least 1, got 0"),
    (["--jobs", "-2"], "--jobs must be a whole number of at least 1, got -2"),
    (["--jobs", "2", "--scheduler", "tcp://127.0.0.1:9"], "give one of them"),
    (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler tcp://127.0.0.1:9: no dask scheduler could be used there"),
    (["--scheduler", "nowhere://x"], "--scheduler nowhere://x: no dask scheduler could be used there"),
])
def test_a_bad_jobs_or_scheduler_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch, argv, message):
    if "--scheduler" in argv and "--jobs" not in argv:
        pytest.importorskip("distributed")
    from verify import cluster
    from verify.__main__ import main
    monkeypatch.setattr(cluster, "CONNECT_SECONDS", 1.0)
    assert main(["family", "--quick", "--ci", "--out", str(tmp_path / "f"), "--cache", str(tmp_path / "c")]
                + argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: ") and message in err, err
    assert not (tmp_path / "f").exists()


def test_without_distributed_jobs_say_what_to_install(tmp_path, capsys, monkeypatch):
    """--jobs 2 where dask.distributed is not installed: one line naming what to install, exit 2."""
    from verify.__main__ import main
    monkeypatch.setitem(sys.modules, "distributed", None)            # import distributed: ImportError
    for argv in (["--jobs", "2"], ["--scheduler", "tcp://127.0.0.1:8786"]):
        assert main(["family", "--quick", "--ci", "--out", str(tmp_path / "f"), "--cache", str(tmp_path / "c")]
                    + argv) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and 'pip install "dask[distributed]"' in err, err


def test_written_campaigns_are_the_members_and_their_reports_give_the_summary(family, serial, tmp_path, capsys):
    """--write-campaigns DIR: each member's campaign as DIR/<name>.toml, which `boomcheck campaign` reads as
    the member's campaign (a Slurm array's task each); --summary-only: the summary from the reports in
    --out, each judged again, the same rows as the run's (wall time aside); a member without one is
    INCOMPLETE and says why."""
    import shutil
    from verify.__main__ import main
    from verify.campaign import campaign_from_data, load_campaign
    assert main(["family", "--write-campaigns", str(tmp_path / "campaigns")]) == 0
    assert sorted(p.stem for p in (tmp_path / "campaigns").iterdir()) == sorted(family["members"])
    for name, tables in family["members"].items():
        for quick in (False, True):
            written = load_campaign(tmp_path / "campaigns" / f"{name}.toml", quick=quick).as_dict()
            expected = campaign_from_data(tables, name, quick).as_dict()
            assert written.pop("source") == str(tmp_path / "campaigns" / f"{name}.toml") and expected.pop("source")
            assert written == expected, name
    rows, out = serial
    shutil.copytree(out, tmp_path / "family")
    (tmp_path / "family" / "family.json").unlink()
    capsys.readouterr()
    status = main(["family", "--quick", "--only", *family["ci"], "--summary-only", "--out", str(tmp_path / "family")])
    assert status == exit_status(rows)
    stored = json.loads((tmp_path / "family" / "family.json").read_text())["members"]
    assert _same_rows(stored, json.loads(json.dumps(rows)))
    missing = list(family["members"])[0]
    assert main(["family", "--quick", "--only", missing, "--summary-only", "--out", str(tmp_path / "family")]) == 4
    assert f"  {missing:16s} INCOMPLETE: " in capsys.readouterr().out


def test_toml_text_reads_back_as_its_tables():
    import tomllib
    from verify.config import toml_text
    tables = {"campaign": {"name": "a-b", "title": 'quote " back \\ slash, \u00e9, tab\t, del \x7f'},
              "static": {"angles_deg": [0, 30.5, 1e-3, 1e16], "second_order": True, "n": 3, "empty": [],
                         "nested": {"x": float("inf"), "y": -float("inf"), "key with space": False}}}
    assert tomllib.loads(toml_text(tables)) == tables


def test_a_run_of_some_members_keeps_the_others_rows(tmp_path, family):
    """The summary of `family --only X` keeps the rows an earlier run into the same folder wrote for the
    other members (their reports still there), in the family's order; a foreign family.json is ignored."""
    from verify.family import with_earlier
    first, second = list(family["members"])[:2]
    (tmp_path / first).mkdir()
    (tmp_path / first / "results.json").write_text("{}")
    row = lambda name: {"name": name, "outcome": "PASS", "gate": {}}
    (tmp_path / "family.json").write_text(json.dumps({"family": family["name"], "quick": True,
                                                      "members": [row(first)]}))
    assert [r["name"] for r in with_earlier(family, [row(second)], tmp_path, True)] == [first, second]
    assert [r["name"] for r in with_earlier(family, [row(second)], tmp_path, False)] == [second]  # not --quick's
    (tmp_path / "family.json").write_text("[" * 100000)
    assert [r["name"] for r in with_earlier(family, [row(second)], tmp_path, True)] == [second]
