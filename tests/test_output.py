"""What the campaign prints: its progress lines, not FFCx's compiler log, unless --verbose."""
import logging

import pytest

from verify import solid_process


@pytest.fixture()
def root_log():
    """The root logger as ffcx leaves it (basicConfig, INFO), restored afterwards."""
    root = logging.getLogger()
    level, filters = root.level, list(root.filters)
    root.setLevel(logging.INFO)
    yield root
    root.setLevel(level)
    root.filters[:] = filters
    solid_process.compiler_log(False)


def test_the_compiler_log_is_silenced_unless_verbose(root_log, caplog):
    solid_process.compiler_log(False)
    with caplog.at_level(logging.INFO):
        logging.info("x86_64-linux-gnu-gcc -Wno-unused-result -c libffcx_forms_abc.c")
        logging.warning("a real warning")
    assert [r.getMessage() for r in caplog.records] == ["a real warning"]
    caplog.clear()
    solid_process.compiler_log(True)
    with caplog.at_level(logging.INFO):
        logging.info("x86_64-linux-gnu-gcc -c libffcx_forms_abc.c")
    assert any("gcc" in r.getMessage() for r in caplog.records)


def test_a_subprocess_passes_its_lines_on_without_the_compiler_log(tmp_path, monkeypatch):
    """verify.solid_process.run_job with a stand-in for `python -m reference JOB.json` that logs like the
    JIT and writes its result to the job's output."""
    (tmp_path / "standin.py").write_text(
        "import json, sys\n"
        "job = json.load(open(sys.argv[1]))\n"
        "print('INFO:root:x86_64-linux-gnu-gcc -c libffcx.c', flush=True)\n"
        "print('level coarse: 1234 dofs', flush=True)\n"
        "json.dump({'ok': 1, 'kind': job['kind']}, open(job['output'], 'w'))\n")
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    for verbose, expect_gcc in ((False, False), (True, True)):
        solid_process.compiler_log(verbose)
        lines = []
        result = solid_process.run_job({"kind": "static"}, solid_process.SERIAL, lines.append, "stand-in",
                                       entry="standin")
        assert result == {"ok": 1, "kind": "static"}
        assert any("1234 dofs" in line for line in lines)
        assert any("gcc" in line for line in lines) is expect_gcc
    solid_process.compiler_log(False)
