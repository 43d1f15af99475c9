"""The campaign cache cannot serve stale results: records are keyed by the code that builds them and
by the library versions; damaged records are named and recomputed; files are whole and readable."""
import json
import os
import shutil

import pytest

from verify import cache
from verify.cache import ResultCache, case_key, library_versions
from verify.campaign import load_campaign, run_campaign

CAMPAIGN = """
[campaign]
name = "tiny"
title = "ANCF only, one case"
[static]
angles_deg = [30]
tip_masses = [0.0]
node_counts = [4]
[reference]
solid_levels = []
[acceptance]
gated_nodes = 4
tolerance = 0.5
"""


def _run(tmp_path, cache_dir, lines=None):
    f = tmp_path / "c.toml"
    f.write_text(CAMPAIGN)
    return run_campaign(load_campaign(f), cache=ResultCache(cache_dir),
                        progress=(lines.append if lines is not None else lambda s: None))


def _copy_of_the_tree(tmp_path, monkeypatch):
    """The project's packages copied into tmp_path, and cache.ROOT pointed there (a digest reads the copy)."""
    root = tmp_path / "tree"
    for part in cache.PACKAGES:
        shutil.copytree(cache.ROOT / part, root / part, ignore=shutil.ignore_patterns("__pycache__", "cache"))
    monkeypatch.setattr(cache, "ROOT", root)
    return root


def test_changing_a_record_builder_recomputes_the_record(tmp_path, monkeypatch):
    """The code digest reads the tree at ROOT: a copy of the code in which verify/ancf_cases.py (the
    builder of the static ANCF records, not the solver) gains a line recomputes the record."""
    root = _copy_of_the_tree(tmp_path, monkeypatch)
    first = _run(tmp_path, tmp_path / "cache")
    assert first["run"]["reused"] == 0
    assert _run(tmp_path, tmp_path / "cache")["run"]["reused"] == 1
    with open(root / "verify" / "ancf_cases.py", "a") as f:
        f.write("\n# a change to the record builder\n")
    again = _run(tmp_path, tmp_path / "cache")
    assert again["run"]["reused"] == 0 and again["ancf"][0]["cache_key"] != first["ancf"][0]["cache_key"]


def test_a_code_digest_follows_the_imports_of_the_code_it_names(tmp_path, monkeypatch):
    """The solid units' digest names only verify.solid_process, the child's entry reference.__main__ and
    reference.solid: a change to a module they import, at the top (reference/load_cases.py, through
    reference.solid) or inside a function (meshes/boom_mesh.py, in solid_process.static_units; the job
    schema reference/jobs.py, in solid_process.run_job) changes it; a change to the ANCF solver, which
    the solid does not import, does not, and changes the ANCF records' digest instead."""
    from verify import ancf_cases, solid_process
    root = _copy_of_the_tree(tmp_path, monkeypatch)
    digests = lambda: (cache.code_digest(*solid_process.STATIC_CODE), cache.code_digest(*ancf_cases.CODE))
    solid0, ancf0 = digests()
    for path in ("reference/load_cases.py", "meshes/boom_mesh.py", "reference/jobs.py", "reference/__main__.py"):
        with open(root / path, "a") as f:
            f.write("\n# changed\n")
        solid1, ancf1 = digests()
        assert solid1 != solid0 and ancf1 == ancf0, path
        solid0 = solid1
    with open(root / "ancf" / "dynamics.py", "a") as f:
        f.write("\n# changed\n")
    solid1, ancf1 = digests()
    assert solid1 == solid0 and ancf1 != ancf0


def test_a_code_digest_follows_the_c_the_solver_builds(tmp_path, monkeypatch):
    """Issue 32, 1: a constant changed in ancf/constraints.c (built by ancf/compiled.py, which names it) or in
    a header it includes changes the ANCF records' digest; the solid's, which builds no C, stays."""
    from verify import ancf_cases, solid_process
    root = _copy_of_the_tree(tmp_path, monkeypatch)
    digests = lambda: (cache.code_digest(*ancf_cases.CODE), cache.code_digest(*solid_process.STATIC_CODE))
    ancf0, solid0 = digests()
    source = root / "ancf" / "constraints.c"
    text = source.read_text()
    assert "moment" in text
    source.write_text(text.replace("moment", "moment * 3.0", 1))
    ancf1, solid1 = digests()
    assert ancf1 != ancf0 and solid1 == solid0
    with open(root / "ancf" / "iteration.h", "a") as f:
        f.write("\n/* changed */\n")
    assert digests()[0] != ancf1


def test_keys_depend_on_the_c_compiler(monkeypatch):
    """The compiler's identity is part of every key (library_versions["cc"])."""
    versions = dict(library_versions())
    assert versions["cc"].startswith(("cc", "gcc", "clang")) or ":" in versions["cc"]
    key = case_key("x", {}, "c")
    monkeypatch.setattr(cache, "library_versions", lambda: versions | {"cc": "cc: another 1.0"})
    assert case_key("x", {}, "c") != key


def test_a_mesh_file_is_keyed_by_its_generators_code(monkeypatch):
    """Issue 32, 3: a mesh file's key carries a digest of meshes/boom_mesh.py itself (no version bumped by
    hand), so an edit of the generator (a transfinite progression, say) gives a new file."""
    import hashlib
    from pathlib import Path
    from meshes import boom_mesh
    assert boom_mesh.generator_digest() == hashlib.sha256(Path(boom_mesh.__file__).read_bytes()).digest()
    params = boom_mesh.mesh_parameters("coarse", boom_mesh.PAPER, False, True, boom_mesh.WALL_CELLS)
    key = boom_mesh.mesh_key(params)
    monkeypatch.setattr(boom_mesh, "generator_digest", lambda: b"the digest of an edited generator")
    assert boom_mesh.mesh_key(params) != key


def test_keys_depend_on_the_library_versions(monkeypatch):
    key = case_key("k", {"a": 1}, "code")
    versions = dict(library_versions())
    monkeypatch.setattr(cache, "library_versions", lambda: versions | {"numpy": "0.0.1"})
    assert case_key("k", {"a": 1}, "code") != key


def test_library_versions_are_read_without_importing_dolfinx():
    import subprocess
    import sys
    code = ("import sys; from verify.cache import library_versions; v = library_versions(); "
            "assert 'dolfinx' not in sys.modules, 'dolfinx imported'; print(v['dolfinx'], v['numpy'])")
    out = subprocess.run([sys.executable, "-c", code], cwd=cache.ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    import numpy
    assert out.stdout.split()[1] == numpy.__version__


@pytest.mark.parametrize("damage", [b"{\"half a rec", b"\xff\xfe", b"[1, 2]"])
def test_a_damaged_record_is_named_and_recomputed(tmp_path, damage):
    cache_dir = tmp_path / "cache"
    first = _run(tmp_path, cache_dir)
    key = first["ancf"][0]["cache_key"]
    (cache_dir / f"{key}.json").write_bytes(damage)
    lines = []
    again = _run(tmp_path, cache_dir, lines)
    assert again["run"]["reused"] == 0
    assert any(f"{key}.json is damaged; recomputed" in line for line in lines), lines
    assert json.loads((cache_dir / f"{key}.json").read_text())["w_ancf"] == first["ancf"][0]["w_ancf"]


def test_written_files_get_the_umasks_permissions(tmp_path):
    from problem.files import write_text_atomic
    mask = os.umask(0)
    os.umask(mask)
    write_text_atomic(tmp_path / "a.txt", "x")
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o666 & ~mask
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]           # no temporary file left


def test_an_interrupted_write_leaves_nothing(tmp_path):
    from problem.files import atomic_path
    with pytest.raises(KeyboardInterrupt):
        with atomic_path(tmp_path / "r.json") as tmp:
            tmp.write_text("{\"partial\"")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_the_suite_fails_a_test_that_writes_where_reports_go_by_default(tmp_path):
    """tests/conftest.py points problem.files.REPORTS at a temporary folder and fails the session if
    anything lands there (a test without its --out or --cache); the tree's reports/ is not watched, so
    a campaign running beside the suite in the same checkout is no error."""
    import subprocess
    import sys
    stray = tmp_path / "test_stray.py"
    stray.write_text("def test_writes():\n    from problem.files import REPORTS\n"
                     "    (REPORTS / 'cache').mkdir(parents=True, exist_ok=True)\n"
                     "    (REPORTS / 'cache' / 'stray.json').write_text('{}')\n")
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "tests.conftest",
                          str(stray)], cwd=root, capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert run.returncode != 0 and "tests wrote into the default reports folder" in run.stdout
    assert "cache/stray.json" in run.stdout


def test_an_edited_record_with_a_recomputed_plain_hash_is_damaged(tmp_path):
    """Issue 32, 4: a record rewritten with its SHA-256 recomputed, as anyone could, does not carry the
    keyed digest, so it is named damaged and computed again; the key lives outside the cache, made once,
    readable by its owner only (the suite's: tests/conftest.py)."""
    import hashlib
    c = ResultCache(tmp_path / "cache")
    stored = c.put("ancf-static-x", {"w_ancf": -0.0123})
    assert c.load("ancf-static-x") == (stored, "cached")
    forged = {k: v for k, v in stored.items() if k != "record_digest"} | {"w_ancf": -0.0100}
    forged["record_digest"] = hashlib.sha256(json.dumps(forged, sort_keys=True, default=float).encode()).hexdigest()
    (tmp_path / "cache" / "ancf-static-x.json").write_text(json.dumps(forged))
    assert c.load("ancf-static-x") == (None, "damaged")
    key = cache.record_key_file()
    assert key.is_file() and not key.is_relative_to(tmp_path / "cache") and key.stat().st_mode & 0o077 == 0
