"""The campaign under faults and hostile input, each item written as an attack: a campaign file and a
stored result are a stranger's; nothing is lost, nothing forged, nothing written outside its folder."""
import errno
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from problem import files
from verify.cache import ResultCache
from verify.config import CampaignError
from verify.campaign import load_campaign, run_campaign
from verify.report import write_report
from verify.verdict import evaluate
from tests.cli import ROOT
from tests.test_campaign import ANCF_ONLY

CLI_ENV = {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


def _write(tmp_path, text, name="c.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def _boomcheck(*args, timeout=600):
    return subprocess.run([sys.executable, "-m", "verify", *map(str, args)], cwd=ROOT, env=CLI_ENV,
                          capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL)


# --- 2, 3, 6: the campaign file, one schema, checked before any work --------------------------------

@pytest.mark.parametrize("name", ['"../../../../tmp/x"', '"/tmp/x"', '".."', '""', '"cache"', "5", '"a b"'])
def test_a_campaign_name_never_becomes_a_path(tmp_path, name):
    with pytest.raises(CampaignError, match=r"\[campaign\] name must be letters, digits"):
        load_campaign(_write(tmp_path, ANCF_ONLY.replace('name = "small"', f"name = {name}")))


@pytest.mark.parametrize("change,message", [
    (("tolerance = 0.5", "tolerence = 0.5"), r"unknown key 'tolerence' in \[acceptance\] \(did you mean tolerance\?\)"),
    (("node_counts = [4, 10]", "node_count = [4, 10]"), r"unknown key 'node_count' in \[static\] \(did you mean "
                                                        r"node_counts\?\)"),
    (("[static]", "[statics]"), r"unknown table \[statics\] \(did you mean static\?\)"),
    (("[reference]", "[reference]\nsolid_level = []"), r"unknown key 'solid_level' in \[reference\]"),
    (("[campaign]", "[quick]\nangle_deg = [0]\n[campaign]"), r"unknown key 'angle_deg' in \[quick\]"),
    (('title = "ANCF only"', "title = 5"), r"\[campaign\] title must be a string"),
    (("[reference]", '[reference]\nsupport = "bogus"'),
     r"\[reference\] support: unknown support 'bogus'; valid supports are"),
    (("tolerance = 0.5", "tolerance = 0.5\nreference_error_target = nan"),
     r"reference_error_target: must be a fraction"),
    (("tolerance = 0.5", "tolerance = 0.5\nreference_error_target = -1"),
     r"reference_error_target: must be a fraction"),
    (("tolerance = 0.5", 'tolerance = "abc"'), r"\[acceptance\] tolerance: must be a fraction"),
    (("tip_masses = [0.0, 50.0]", 'tip_masses = ["abc"]'), r"\[static\] tip_masses: must be a list of floats"),
    (("gated_nodes = 10", "gated_nodes = 10.0"), r"gated_nodes = 10.0 is not among"),
    (("angles_deg = [0, 45]", "angles_deg = [0, 45, 45]"),
     r"\[static\] angles_deg: lists boom angles in degrees with repeats \(45\)"),
    (("[static]", "[dynamic]\ntip_masses = [-5]\n[static]"),
     r"dynamic.tip_masses: a tip mass must be zero or positive"),
    (("[static]", "[dynamic]\nnode_counts = [4, 10]\ncompared_nodes = [7]\n[static]"),
     r"compared_nodes \[7\] must be among"),
    (("[static]", "[split_study]\nnode_counts = [2]\n[static]"), r"\[split_study\] node_counts: .*at least 3"),
    (("[static]", "[split_study]\ndynamic_t_end = inf\n[static]"),
     r"\[split_study\] dynamic_t_end: must be a finite number, got inf"),
])
def test_every_table_and_key_of_a_campaign_file_is_checked_before_any_work(tmp_path, change, message):
    assert change[0] in ANCF_ONLY
    with pytest.raises(CampaignError, match=message) as err:
        load_campaign(_write(tmp_path, ANCF_ONLY.replace(*change)))
    assert str(tmp_path / "c.toml") in str(err.value)             # the file is named


def test_a_boom_variant_for_table_is_checked_the_same_way(tmp_path):
    variant = _write(tmp_path, "[boom]\nyoungs_modulos = 2e11\n")
    out = _boomcheck("table", "--config", variant, "--csv", tmp_path / "t.csv")
    assert out.returncode == 2 and "did you mean youngs_modulus?" in out.stderr and len(out.stderr.splitlines()) == 1
    out = _boomcheck("table", "--config", _write(tmp_path, "[bom]\nlength = 8.0\n"), "--csv", tmp_path / "t.csv")
    assert out.returncode == 2 and "unknown table [bom] (did you mean boom?)" in out.stderr
    assert not (tmp_path / "t.csv").exists()


# --- 4: operating-system errors: one line naming the path, exit 3, checked before the computation ---

def test_os_errors_are_one_line_naming_the_path_with_exit_3(tmp_path):
    folder = tmp_path / "a-folder"
    folder.mkdir()
    out = _boomcheck("table", "--csv", folder)
    assert out.returncode == 3 and str(folder) in out.stderr and len(out.stderr.strip().splitlines()) == 1
    assert "ANCF-FFR tip deflection" not in out.stdout                # refused before the computation
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    campaign = _write(tmp_path, ANCF_ONLY)
    for target in (a_file, a_file / "report"):
        t0 = time.perf_counter()
        out = _boomcheck("campaign", campaign, "--out", target, "--cache", tmp_path / "cache")
        assert out.returncode == 3 and str(a_file) in out.stderr and "Traceback" not in out.stderr
        assert "ANCF N=" not in out.stdout and time.perf_counter() - t0 < 30   # before the first step
    busy = tmp_path / "someone-elses"
    busy.mkdir()
    (busy / "notes.txt").write_text("mine")
    out = _boomcheck("campaign", campaign, "--out", busy, "--cache", tmp_path / "cache")
    assert out.returncode == 2 and "no .boomcheck-report" in out.stderr and (busy / "notes.txt").read_text() == "mine"
    # issue 32, 2: a results.json does not make a folder a report's; the user's files are named, not deleted
    (busy / "results.json").write_text("{}")
    (busy / "mydata").mkdir()
    out = _boomcheck("campaign", campaign, "--out", busy, "--cache", tmp_path / "cache")
    assert out.returncode == 2 and "mydata, notes.txt, results.json" in out.stderr and "would be lost" in out.stderr
    out = _boomcheck("report", busy / "results.json")
    assert out.returncode == 2 and "would be lost" in out.stderr
    assert (busy / "notes.txt").read_text() == "mine" and (busy / "mydata").is_dir()
    # issue 32, 5: a cache inside the report folder would be replaced with it: refused before any work
    out = _boomcheck("campaign", campaign, "--out", tmp_path / "r", "--cache", tmp_path / "r" / "cache")
    assert out.returncode == 2 and "lies inside the report folder" in out.stderr and not (tmp_path / "r").exists()


# --- 5: the report as a whole is atomic -------------------------------------------------------------

def test_a_full_disk_leaves_the_old_report_whole(tmp_path, monkeypatch):
    c = load_campaign(_write(tmp_path, ANCF_ONLY))
    results = run_campaign(c, cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    out = write_report(results, evaluate(results), tmp_path / "report")
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    writes = []
    real = files.write_text_atomic

    def full_disk(path, text, mode="w"):
        writes.append(path)
        if len(writes) == 3:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path, text, mode)
    monkeypatch.setattr("verify.report.write_text_atomic", full_disk)
    changed = {**results, "campaign": {**results["campaign"], "title": "changed"}}
    with pytest.raises(OSError, match="No space left"):
        write_report(changed, evaluate(changed), out)
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    assert after == before                                        # the old report, every file of it
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".report")] == []


# --- 8: a stored result is judged again, never trusted ---------------------------------------------

@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A report of an ANCF-only campaign (it fails: without a solid level nothing is judged)."""
    tmp = tmp_path_factory.mktemp("stored")
    c = load_campaign(_write(tmp, ANCF_ONLY))
    results = run_campaign(c, cache=ResultCache(tmp / "cache"), progress=lambda s: None)
    out = write_report(results, evaluate(results), tmp / "report")
    from verify.report import load_results
    results, verdict = load_results(out / "results.json")           # its series back from results.npz
    return {"results": results, "verdict": verdict}


def _report_of(tmp_path, data):
    """boomcheck report on a results.json written by hand (no archive: every series inline)."""
    f = tmp_path / "in" / "results.json"
    f.parent.mkdir()
    f.write_text(json.dumps(data))
    return _boomcheck("report", f, "--out", tmp_path / "out")


def test_report_refuses_a_verdict_edited_to_pass(stored, tmp_path):
    assert not stored["verdict"]["passed"]
    forged = json.loads(json.dumps(stored))
    forged["verdict"]["passed"] = forged["verdict"]["static"]["passed"] = True
    forged["verdict"]["failing"] = forged["verdict"]["static"]["failing"] = []
    out = _report_of(tmp_path, forged)
    assert out.returncode == 1 and "stored verdict is not the one its results give" in out.stderr
    assert "static: stored PASS, judged again FAIL" in out.stderr and "PASS" not in out.stdout
    assert not (tmp_path / "out").exists()


def test_report_refuses_results_that_no_longer_give_their_verdict(stored, tmp_path):
    scaled = json.loads(json.dumps(stored))
    for r in scaled["results"]["ancf"]:
        r["w_ancf"] *= 1.5
    out = _report_of(tmp_path, scaled)
    assert out.returncode == 1 and "numbers differ" in out.stderr


@pytest.mark.parametrize("factor,accepted", [(1 + 4e-16, True), (1 + 1e-7, False)])
def test_a_stored_verdict_is_held_to_round_off_not_to_the_last_bit(stored, factor, accepted):
    """A verdict judged again on another machine differs at round-off (Debian 12's numpy 1.24 against
    Debian 13's numpy 2: some 1e-16 relative) and is the same verdict; a number moved by 1e-7 is not."""
    from verify.report import _verdict_difference
    kept = json.loads(json.dumps(stored["verdict"]))
    row = kept["static"]["rows"][0]
    row["rel_error"] *= factor
    assert (_verdict_difference(kept, stored["verdict"]) is None) == accepted


@pytest.mark.parametrize("attack,message", [
    (lambda d: d["results"]["ancf"][0].update(w_ancf=float("nan")), r"results.ancf\[0\].w_ancf is not a finite"),
    (lambda d: d["results"]["ancf"][0].pop("w_ancf"), "the field 'w_ancf' is missing"),
    (lambda d: d["results"].pop("campaign"), "the field 'campaign' is missing"),
])
def test_report_refuses_nan_and_missing_fields_in_one_line(stored, tmp_path, attack, message):
    data = json.loads(json.dumps(stored))
    attack(data)
    out = _report_of(tmp_path, data)
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1
    assert message in out.stderr.replace('"', "'") or __import__("re").search(message, out.stderr)
    assert not (tmp_path / "out").exists()


def test_report_never_writes_outside_its_folder(stored, tmp_path):
    data = json.loads(json.dumps(stored))
    data["results"]["paraview"] = {"solid_level": "coarse", "ancf_static": []}
    data["results"]["solid_levels"]["coarse"] = {"fields": {            # the static unit that wrote the fields
        "level": "coarse", "directory": str(tmp_path / "in"),
        "files": [{"file": "../../escaped.xdmf", "angle_deg": 0.0, "tip_mass": 0.0, "w": -0.09, "von_mises_max": 1.0}]}}
    out = _report_of(tmp_path, data)
    assert out.returncode == 2 and "not a plain file name" in out.stderr
    assert not list(tmp_path.rglob("escaped*")) and not (tmp_path / "out").exists()


def test_a_solid_field_file_that_matches_its_digest_but_not_its_contents_is_a_note(tmp_path):
    """The cached .npz of a ParaView unit holds what its record's digest says but not the arrays the
    report needs (a stranger's file): one note saying to rerun, no traceback, the other files written."""
    import numpy as np
    from problem.files import file_digest
    from verify.studies import paraview
    folder = tmp_path / "paraview" / "solid-units-0123456789abcdef0123"
    folder.mkdir(parents=True)
    np.savez(folder / "solid_fine_phi0_m0.npz", points=np.zeros((8, 3)))          # no hexahedra, no fields
    path = folder / "solid_fine_phi0_m0.npz"
    record = {"level": "fine", "directory": str(folder), "files": [
        {"file": path.name, "angle_deg": 0.0, "tip_mass": 0.0, "w": -0.09, "von_mises_max": 1.0,
         "contents": {path.name: {"bytes": path.stat().st_size, "sha256": file_digest(path)}}}]}
    results = {"paraview": {"solid_level": "fine", "ancf_static": []}, "solid_levels": {"fine": {"fields": record}},
               "campaign": {"boom": {}}}
    listing, notes = paraview.write(results, tmp_path / "out")
    assert listing == [] and len(notes) == 1
    assert "solid_fine_phi0_m0.npz" in notes[0] and "rerun the campaign" in notes[0]


# --- 9: a cache record that is valid JSON but not a record -----------------------------------------

@pytest.mark.parametrize("content", ["{}", '{"cache_key": "x"}', "[]"])
def test_a_foreign_or_edited_cache_record_is_recomputed(tmp_path, content):
    c = load_campaign(_write(tmp_path, ANCF_ONLY))
    cache = ResultCache(tmp_path / "cache")
    first = run_campaign(c, cache=cache, progress=lambda s: None)
    victim = tmp_path / "cache" / f"{first['ancf'][0]['cache_key']}.json"
    victim.write_text(content)
    lines = []
    again = run_campaign(c, cache=cache, progress=lines.append)
    assert any("is damaged; recomputed" in line for line in lines)
    assert again["ancf"][0]["w_ancf"] == first["ancf"][0]["w_ancf"]
    edited = json.loads(victim.read_text())
    edited["w_ancf"] *= 2                                         # a stored number changed by hand
    victim.write_text(json.dumps(edited))
    assert cache.load(first["ancf"][0]["cache_key"])[1] == "damaged"


# --- 1: two campaigns on one cache at once ----------------------------------------------------------

SOLID = ANCF_ONLY.replace("solid_levels = []", 'solid_levels = ["coarse"]').replace(
    "angles_deg = [0, 45]", "angles_deg = [0]").replace("node_counts = [4, 10]", "node_counts = [4]").replace(
    "gated_nodes = 10", "gated_nodes = 4")


@pytest.mark.solid
def test_a_static_unit_whose_paraview_files_are_gone_writes_them_again(tmp_path):
    """The finest level's static unit writes the ParaView fields (verify/studies/paraview.py solid_unit);
    with its files deleted from the cache, the next run names them missing and writes them again, and the
    report lists the solid's file again."""
    from verify.studies import paraview
    c = load_campaign(_write(tmp_path, SOLID))
    cache = ResultCache(tmp_path / "cache")
    first = run_campaign(c, cache=cache, progress=lambda s: None)
    fields = paraview.solid_fields(first)
    assert paraview._complete(fields) and len(fields["files"]) == len(c.cases())
    for f in Path(fields["directory"]).iterdir():
        f.unlink()
    lines = []
    again = run_campaign(c, cache=cache, progress=lines.append)
    missing = f"with the ParaView fields of {len(c.cases())} cases, files missing ..."
    assert any(missing in line for line in lines), lines
    rewritten = paraview.solid_fields(again)
    assert paraview._complete(rewritten) and rewritten["directory"] != fields["directory"]
    assert again["solid_levels"]["coarse"]["unit"] == first["solid_levels"]["coarse"]["unit"]
    listing, notes = paraview.write(again, tmp_path / "out")
    assert not notes and any(f["file"] == "solid_coarse_phi0_m0.xdmf" for f in listing)


@pytest.mark.solid
def test_two_campaigns_at_once_on_one_cache_lose_nothing(tmp_path):
    """Two processes, one cache, the solid's level and its ParaView fields (.npz) in both; then every
    record of the cache is checked: each a whole record of its key, every ParaView file complete."""
    from verify.studies.paraview import _complete
    campaign = _write(tmp_path, SOLID)
    cache = tmp_path / "cache"
    procs = [subprocess.Popen([sys.executable, "-m", "verify", "campaign", str(campaign), "--out",
                               str(tmp_path / f"report-{k}"), "--cache", str(cache)], cwd=ROOT, env=CLI_ENV,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
             for k in range(2)]
    outs = [p.communicate(timeout=900) for p in procs]
    for p, (stdout, stderr) in zip(procs, outs):
        assert p.returncode in (0, 1), stderr[-2000:]               # 1: one level judges nothing
        assert "Traceback" not in stderr
    records = [f for f in cache.glob("*.json") if f.name != "timings.json"]     # the progress estimates
    assert len(records) >= 4
    store, fields = ResultCache(cache), 0
    for f in records:
        record, state = store.load(f.stem)
        assert state == "cached", f.name
        if "fields" in record:
            fields += 1
            assert _complete(record["fields"]), f.name
            assert all((Path(record["fields"]["directory"]) / name).stat().st_size > 0
                       for item in record["fields"]["files"] for name in item["contents"])
    assert fields == 1                          # the one level's static unit wrote the fields, once
    reports = [json.loads((tmp_path / f"report-{k}" / "results.json").read_text()) for k in range(2)]
    assert reports[0]["results"]["solid_levels"] == reports[1]["results"]["solid_levels"]
    assert not list(cache.rglob("*.partial")) and not list(cache.rglob(".*.tmp"))


# --- 7: Ctrl-C, to the process or to its group ------------------------------------------------------

# The interrupted campaign: after the coarse level's static unit, the paper level's takes several seconds, so that
# the campaign is still at work when the signal comes (with one level it could finish during the wait, and then
# give its verdict's exit status: the "exit 1 and no word" of issue 32, 14, a run that had completed).
LONG_SOLID = SOLID.replace('solid_levels = ["coarse"]', 'solid_levels = ["coarse", "paper"]')


def _start_and_interrupt(tmp_path, to_group: bool, sig=signal.SIGINT):
    """A campaign whose solid child is running, then SIGINT to the campaign alone or to its whole group;
    (exit code, seconds from the signal to the exit, stderr, the last lines of stdout). The campaign and every
    process it starts carry TAG=tmp_path in their environment (`_children_left`).

    The campaign starts with SIGINT at its default, as from a terminal: a process started with SIGINT
    ignored (a suite run in the background by a non-interactive shell, as `.ci/run &` is) passes the
    ignoring on through exec, and Python then installs no KeyboardInterrupt handler. A Python handler
    here becomes the default in the child."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen([sys.executable, "-m", "verify", "campaign", str(_write(tmp_path, LONG_SOLID)),
                                 "--out", str(tmp_path / "report"), "--cache", str(tmp_path / "cache")], cwd=ROOT,
                                env={**CLI_ENV, TAG: str(tmp_path), "TMPDIR": str(_tmp(tmp_path))},
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, stdin=subprocess.DEVNULL, start_new_session=True)
    finally:
        if previous is not None:                 # None: set outside Python, nothing to give back
            signal.signal(signal.SIGINT, previous)
    started = threading.Event()
    err, out = [], []

    def read_out():
        for line in proc.stdout:
            out.append(line)
            if "solid coarse (rigid-arm)" in line and line.rstrip().endswith("..."):   # the static unit started
                started.set()
    readers = [threading.Thread(target=read_out, daemon=True),
               threading.Thread(target=lambda: err.extend(proc.stderr), daemon=True)]
    for reader in readers:
        reader.start()
    assert started.wait(300), "the solid step did not start"
    deadline = time.perf_counter() + 60
    while not _solid_jobs(tmp_path) and time.perf_counter() < deadline:           # its child is running
        time.sleep(0.02)
    time.sleep(0.5)                                               # the child is importing dolfinx, meshing
    assert not any(line.startswith("Report:") for line in out), "the campaign ended before the signal"
    t0 = time.perf_counter()
    (os.killpg if to_group else os.kill)(proc.pid, sig)
    code = proc.wait(timeout=30)
    seconds = time.perf_counter() - t0
    for reader in readers:                                        # to the end of both streams
        reader.join(timeout=10)
    return code, seconds, "".join(err), "".join(out[-12:])


TAG = "BOOMCHECK_TEST_CAMPAIGN"


def _tmp(tmp_path) -> Path:
    """The campaign's TMPDIR in `_start_and_interrupt`: where its solid jobs' folders are made."""
    folder = tmp_path / "tmp"
    folder.mkdir(exist_ok=True)
    return folder


def _solid_jobs(tmp_path) -> list[str]:
    """The campaign's running solid jobs (python -m reference): those of `_children_left`."""
    return [pid for pid in _children_left(tmp_path) if b"reference" in _command_line(pid)]


def _command_line(pid: str) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _children_left(tmp_path) -> list[str]:
    """The processes still running that the campaign of `_start_and_interrupt(tmp_path)` started (their
    environment holds its TAG): only that campaign's, not those of a test running beside it."""
    tag = f"{TAG}={tmp_path}".encode()
    left = []
    for proc in Path("/proc").iterdir():
        try:
            if proc.name.isdigit() and tag in (proc / "environ").read_bytes().split(b"\0"):
                left.append(proc.name)
        except OSError:                      # ended meanwhile, or not ours to read
            continue
    return left


@pytest.mark.solid
@pytest.mark.parametrize("to_group", [False, True], ids=["process", "group"])
def test_ctrl_c_ends_every_thread_and_child_within_two_seconds(tmp_path, to_group):
    code, seconds, stderr, stdout = _start_and_interrupt(tmp_path, to_group)
    assert code == 130 and seconds < 2.0, (code, seconds, stderr, stdout)
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("interrupted:") and "Traceback" not in stderr, stderr
    assert not _children_left(tmp_path)
    assert not list((tmp_path / "cache").rglob("*.partial"))
    assert not (tmp_path / "report").exists()


def test_importing_gmsh_keeps_ctrl_c():
    """Issue 32, 14: gmsh 4.8 (Debian 12) sets SIGINT to SIG_DFL when imported; through meshes.gmsh_import.import_gmsh
    (every import of it in the project) Ctrl-C stays KeyboardInterrupt, in a fresh process (its SIGINT set to Python's
    own first: a process started in the background of a shell inherits it ignored)."""
    code = ("import signal, meshes.gmsh_import as b; signal.signal(signal.SIGINT, signal.default_int_handler); "
            "before = signal.getsignal(signal.SIGINT); b.import_gmsh(); "
            "import reference.fenicsx; print(signal.getsignal(signal.SIGINT) is before is signal.default_int_handler)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120,
                         env=CLI_ENV)
    assert run.stdout.strip() == "True", run.stderr


@pytest.mark.solid
def test_ctrl_c_after_the_report_is_written_leaves_the_verdict(tmp_path):
    """Issue 32, 14: a Ctrl-C that lands once the report is written stops nothing: the exit status is the verdict's
    (this campaign FAILs: one level, its own error unknown), the report is whole, and stderr is empty or the one
    line that says so; before, the same Ctrl-C killed the process in its finalization (exit -2 or 120, no word)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        proc = subprocess.Popen([sys.executable, "-m", "verify", "campaign", "--quick",
                                 str(_write(tmp_path, SOLID + "[quick]\npicture = false\n")),
                                 "--out", str(tmp_path / "report"), "--cache", str(tmp_path / "cache")], cwd=ROOT,
                                env={**CLI_ENV, "TMPDIR": str(_tmp(tmp_path))}, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL, start_new_session=True)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    for line in proc.stdout:
        if line.startswith("Report:"):
            os.killpg(proc.pid, signal.SIGINT)
            break
    rest, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 1, (proc.returncode, stderr)
    assert stderr.strip() in ("", "interrupted after the report was written: the report and the verdict above are "
                              "complete"), stderr
    assert (tmp_path / "report" / "index.html").is_file()


@pytest.mark.solid
def test_sigterm_stops_the_campaign_as_ctrl_c_does(tmp_path):
    """Issue 32, 10: SIGTERM to the campaign: exit 130 with one line, every child ended within 2 s, no job
    folder left."""
    code, seconds, stderr, stdout = _start_and_interrupt(tmp_path, False, signal.SIGTERM)
    assert code == 130 and seconds < 2.0, (code, seconds, stderr, stdout)
    assert "interrupted:" in stderr and "Traceback" not in stderr, stderr
    assert not _children_left(tmp_path) and not list(_tmp(tmp_path).glob("boomcheck-job-*"))


@pytest.mark.solid
def test_a_campaign_killed_with_sigkill_leaves_no_child_and_no_folder(tmp_path):
    """Issue 32, 10: kill -9 of the campaign, which can clean up nothing: the kernel kills its running solid
    child at once (reference.jobs.die_with_parent; its watcher thread, reference/__main__.py watch_parent,
    had to wait for the GIL, more than 2 s under load), within 2 s; the job folders left are removed by the
    next campaign before its first solid job."""
    code, *_ = _start_and_interrupt(tmp_path, False, signal.SIGKILL)
    assert code == -signal.SIGKILL
    deadline = time.perf_counter() + 2.0
    while _children_left(tmp_path) and time.perf_counter() < deadline:
        time.sleep(0.05)
    assert not _children_left(tmp_path)
    from verify.solid_process import remove_stale_job_folders      # what the next campaign does first
    remove_stale_job_folders(_tmp(tmp_path))
    assert not list(_tmp(tmp_path).glob("boomcheck-job-*"))


def test_only_the_job_folders_of_campaigns_gone_are_removed(tmp_path):
    from verify.solid_process import remove_stale_job_folders
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f"boomcheck-job-{int(gone.stdout)}-x"
    alive, other = tmp_path / f"boomcheck-job-{os.getpid()}-y", tmp_path / "boomcheck-job-notapid"
    for folder in (stale, alive, other):
        folder.mkdir()
    assert remove_stale_job_folders(tmp_path) == [stale]
    assert alive.is_dir() and other.is_dir() and not stale.exists()


def test_a_failed_solid_job_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    """A solid subprocess that ends with an error (as the box's block Lanczos once did) stops the campaign
    with one line naming the job and where the finished steps are kept, not a traceback."""
    from verify import campaign as campaign_module
    from verify.__main__ import main
    from verify.solid_process import SolidFailed

    def fail(*args, **kwargs):
        raise SolidFailed("the modal solid of level 'fine' failed (exit 2): error: block Lanczos: 48 modes of "
                          "level 'fine' not converged with 576 vectors; ask for fewer modes")
    monkeypatch.setattr(campaign_module, "run_campaign", fail)
    code = main(["campaign", str(_write(tmp_path, ANCF_ONLY)), "--out", str(tmp_path / "r"),
                 "--cache", str(tmp_path / "c")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("error: the modal solid of level 'fine' failed") and str(tmp_path / "c") in err
    assert not (tmp_path / "r").exists()


def test_an_unreadable_campaign_file_is_one_line_and_exit_3(tmp_path, monkeypatch, capsys):
    """As a user without read permission sees it (the suite runs as root, which may read anything: the
    refusal is made by hand)."""
    from verify.__main__ import main
    campaign = _write(tmp_path, ANCF_ONLY)
    for method in ("read_text", "read_bytes"):
        def refuse(self, *args, real=getattr(Path, method), **kwargs):
            if self == campaign:
                raise PermissionError(errno.EACCES, "Permission denied", str(self))
            return real(self, *args, **kwargs)
        monkeypatch.setattr(Path, method, refuse)
    assert main(["campaign", str(campaign), "--out", str(tmp_path / "r"), "--cache", str(tmp_path / "c")]) == 3
    err = capsys.readouterr().err
    assert str(campaign) in err and "Permission denied" in err and len(err.strip().splitlines()) == 1


def test_the_dynamics_command_refuses_a_folder_for_its_output(tmp_path):
    out = subprocess.run([sys.executable, "-m", "ancf", "--nodes", "4", "--t-end", "0.01", "--output",
                          str(tmp_path)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert out.returncode == 3 and str(tmp_path) in out.stderr and "Traceback" not in out.stderr


def test_a_report_reads_its_series_only_from_its_own_archive(tmp_path):
    """results.json keeps its long series in results.npz (verify/stored.py): a report folder with the
    archive missing or another report's is refused, never read as if it belonged."""
    c = load_campaign(_write(tmp_path, ANCF_ONLY + "\n[dynamic]\nnode_counts = [4]\ntip_masses = [0.0]\n"
                             "dt = 2e-3\nt_end = 1.0\n"))
    results = run_campaign(c, cache=ResultCache(tmp_path / "cache"), progress=lambda s: None)
    out = write_report(results, evaluate(results), tmp_path / "report")
    skeleton = json.loads((out / "results.json").read_text())
    assert '"$array"' in (out / "results.json").read_text() and skeleton["archive"]["file"] == "results.npz"
    from verify.report import load_results
    again, _ = load_results(out / "results.json")
    assert again["dynamic"]["runs"]["ancf"][0]["w"] == results["dynamic"]["runs"]["ancf"][0]["w"]
    other = write_report({**results, "campaign": {**results["campaign"], "title": "other"}}, evaluate(results),
                         tmp_path / "other")
    (out / "results.npz").write_bytes((other / "results.npz").read_bytes() + b"\0")
    assert _boomcheck("report", out / "results.json", "--out", tmp_path / "x").returncode == 2
    (out / "results.npz").unlink()
    refused = _boomcheck("report", out / "results.json", "--out", tmp_path / "x")
    assert refused.returncode == 2 and "results.npz" in refused.stderr and "missing" in refused.stderr


# --- issue 32, 8 and 12: one-line refusals naming the file and table, exit 2, before any work ---------

_DYNAMIC = "\n[dynamic]\nnode_counts = [4]\ntip_masses = [0.0]\n"
_BAD_CAMPAIGNS = [      # (what is replaced in ANCF_ONLY, by what; the refusal)
    (("[static]\n", '[static]\nmethod = ["newton"]\n'), r"\[static\] unknown static method \['newton'\]"),
    (("tolerance = 0.5\n", "tolerance = 0.5\n" + _DYNAMIC + 'profiles = [["paper"]]\n'),
     r"dynamic.profiles: unknown profile \['paper'\]"),
    (("tolerance = 0.5\n", "tolerance = 0.5\n" + _DYNAMIC + "t_end = 1e7\n"), r"is 1e\+10 time steps"),
    (("tolerance = 0.5\n", "tolerance = 0.5\n" + _DYNAMIC + "dt = 1e-300\nt_end = 0.1\n"),
     r"dynamic.dt must lie in \[1e-07 s"),
    (("[static]\n", "[boom]\npoisson_ratio = 0.7\n[static]\n"), r"\[boom\] poisson_ratio must lie in \(-1, 0.5\)"),
    (("node_counts = [4, 10]", "node_counts = [1, 10]"), r"\[static\] node_counts: number of nodes must be at least 3"),
    (("tip_masses = [0.0, 50.0]", "tip_masses = [0.0, 1e12]"), r"far beyond the range of the models"),
]


@pytest.mark.parametrize("change,message", _BAD_CAMPAIGNS)
def test_bad_campaign_values_are_one_line_refusals(tmp_path, capsys, change, message):
    import re
    from verify.__main__ import main
    assert change[0] in ANCF_ONLY
    f = tmp_path / "c.toml"
    f.write_text(ANCF_ONLY.replace(change[0], change[1], 1))
    status = main(["campaign", str(f), "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "cache")])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1 and str(f) in err and re.search(message, err), err
    assert not (tmp_path / "out").exists() and not (tmp_path / "cache").exists()


@pytest.mark.parametrize("content,message", [(b"\xff\xfe[\x00c\x00", "is not UTF-8 text"), (None, "is a folder")])
def test_a_campaign_that_is_not_utf8_text_or_is_a_folder_is_named(tmp_path, capsys, content, message):
    from verify.__main__ import main
    f = tmp_path / "c.toml"
    if content is None:
        f.mkdir()
    else:
        f.write_bytes(content)
    assert main(["campaign", str(f), "--out", str(tmp_path / "out"), "--cache", str(tmp_path / "cache")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(f) in err and message in err


# --- issue 32, 9 and 11: nesting, encodings and places that cannot be written, refused up front ------

def test_json_nested_100000_deep_is_refused_in_one_line(tmp_path):
    from tests.cli import run_module
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100000 + "]" * 100000)
    for out in (_boomcheck("report", deep, "--out", tmp_path / "r"), _boomcheck("compare", deep, deep),
                run_module("reference", str(deep))):
        assert out.returncode == 2 and "nested too deeply" in out.stderr and "Traceback" not in out.stderr
        assert len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_a_job_that_is_not_utf8_is_named(tmp_path):
    from tests.cli import run_module
    job = tmp_path / "job.json"
    job.write_bytes(b'\xff{"kind": "static"}')
    out = run_module("reference", str(job))
    assert out.returncode == 2 and "is not UTF-8 text" in out.stderr and "Traceback" not in out.stderr


def test_places_where_nothing_can_be_made_are_refused_before_any_work(tmp_path):
    """--out under /proc and a job's output under a file: refused at once, with exit 3, naming the place."""
    from tests.cli import run_job
    campaign = _write(tmp_path, ANCF_ONLY)
    out = _boomcheck("campaign", campaign, "--out", "/proc/boomcheck-report", "--cache", tmp_path / "cache")
    assert out.returncode == 3 and "/proc" in out.stderr and "ANCF N=" not in out.stdout
    t0 = time.perf_counter()
    a_file = tmp_path / "a-file"
    a_file.write_text("x")
    out = run_job({"kind": "static", "level": "coarse", "output": str(a_file / "x.json")}, tmp_path)
    assert out.returncode == 3 and str(a_file) in out.stderr and "Traceback" not in out.stderr
    assert time.perf_counter() - t0 < 20                         # no solid was built first
