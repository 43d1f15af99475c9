"""Progress of long steps (verify/progress.py): elapsed time and an estimate of what remains, a bar on
a terminal, plain lines otherwise; the campaign's Runner feeds it."""
import io
import time

from verify.cache import ResultCache
from verify.campaign import Runner
from verify.progress import Progress, Timings, bar, describe


def test_plain_lines_name_the_step_its_elapsed_time_and_what_remains(tmp_path):
    timings = Timings(tmp_path / "timings.json")
    timings.put("solid-units", "solid paper", 60.0)
    lines = []
    p = Progress(lines.append, tty=False, timings=timings, interval=0.05, plain_after=0.1)
    token = p.start("solid paper", "solid-units")
    time.sleep(0.4)
    p.finish(token)
    ticks = [ln for ln in lines if "solid paper" in ln]
    assert ticks and all("\r" not in ln for ln in ticks)
    assert "elapsed, about" in ticks[-1] and "left" in ticks[-1]
    # a step under a second is not worth an estimate: the last long duration stays
    assert Timings(tmp_path / "timings.json").get("solid-units", "solid paper") == 60.0


def test_on_a_terminal_the_bar_is_redrawn_in_place_and_cleared_for_lines():
    out = io.StringIO()
    lines = []
    p = Progress(lines.append, tty=True, stream=out, interval=0.05)
    p.timings.put("k", "step", 10.0)
    token = p.start("step", "k")
    time.sleep(0.2)
    p.line("a subprocess line")
    p.finish(token)
    drawn = out.getvalue()
    assert "\r\x1b[K[" in drawn and "step: 0 s elapsed, about 10 s left" in drawn
    assert drawn.endswith("\r\x1b[K")                    # nothing left on the line when no step runs
    assert lines == ["a subprocess line"]


def test_the_bar_and_the_words():
    assert bar(0.5, 10) == "[#####.....]  50 %" and bar(None, 4) == "[    ]"
    assert describe("x", 5, None).startswith("x: 5 s elapsed (no earlier run")
    assert describe("x", 150, 100) == "x: 2 min 30 s elapsed, past the 1 min 40 s of the last run"


def test_the_runner_keeps_the_duration_of_a_step_for_the_next_estimate(tmp_path):
    lines = []
    runner = Runner(ResultCache(tmp_path), force=False, progress=lines.append)
    runner("a long step", "test-kind", {"x": 1}, "code", lambda: (time.sleep(1.05), {"value": 1})[1])
    assert 1.0 <= Timings(tmp_path / "timings.json").get("test-kind", "a long step") < 5
    assert lines[0] == "[  1] a long step ..." and "done in" in lines[-1]
