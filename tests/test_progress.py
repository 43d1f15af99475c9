"""Progress of long steps (verify/progress.py): elapsed time and an estimate of what remains, a bar on
a terminal, plain lines otherwise; the campaign's Runner feeds it. The tests drive the tracker's clock
and its ticks themselves (Progress(clock=..., ticker=False)): no test waits on the wall clock."""
import pytest
import io

from verify.cache import ResultCache
from verify.runner import Runner
from verify.progress import Progress, Timings, bar, describe


class FakeClock:
    """A clock that moves only when told to (seconds)."""

    def __init__(self, now: float = 1000.0):
        self.now = now

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += seconds


def test_plain_lines_name_the_step_its_elapsed_time_and_what_remains(tmp_path):
    timings = Timings(tmp_path / "timings.json")
    timings.put("solid-units", "solid paper", 60.0)
    lines, clock = [], FakeClock()
    p = Progress(lines.append, tty=False, timings=timings, interval=15.0, plain_after=10.0, clock=clock,
                 ticker=False)
    token = p.start("solid paper", "solid-units")
    for seconds in (5.0, 7.0, 8.0, 7.0, 8.0):     # ticks at 5, 12, 20, 27 and 35 s after the start
        clock.advance(seconds)
        p.tick()
    # none before plain_after (5 s) nor within an interval of the start (12 s) or of the last line (27 s)
    assert lines == ["      ... solid paper: 20 s elapsed, about 40 s left",
                     "      ... solid paper: 35 s elapsed, about 25 s left"]
    assert p.finish(token) == 35.0
    assert not p.tick()                            # nothing runs any more
    assert Timings(tmp_path / "timings.json").get("solid-units", "solid paper") == 35.0
    # a step under a second is not worth an estimate: the last long duration stays
    token = p.start("solid paper", "solid-units")
    clock.advance(0.5)
    assert p.finish(token) == 0.5
    assert Timings(tmp_path / "timings.json").get("solid-units", "solid paper") == 35.0


def test_on_a_terminal_the_bar_is_redrawn_in_place_and_cleared_for_lines():
    out, lines, clock = io.StringIO(), [], FakeClock()
    p = Progress(lines.append, tty=True, stream=out, interval=0.5, clock=clock, ticker=False)
    p.timings.put("k", "step", 10.0)
    token = p.start("step", "k")
    clock.advance(3.0)
    p.tick()
    assert out.getvalue() == "\r\x1b[K[#######.................]  30 % step: 3 s elapsed, about 7 s left"
    p.line("a subprocess line")                    # the bar cleared, the line emitted, the bar drawn again
    p.finish(token)
    drawn = out.getvalue()
    assert drawn.count("step: 3 s elapsed, about 7 s left") == 2
    assert drawn.endswith("\r\x1b[K")              # nothing left on the line when no step runs
    assert lines == ["a subprocess line"]


def test_the_bar_and_the_words():
    assert bar(0.5, 10) == "[#####.....]  50 %" and bar(None, 4) == "[    ]"
    assert describe("x", 5, None).startswith("x: 5 s elapsed (no earlier run")
    assert describe("x", 150, 100) == "x: 2 min 30 s elapsed, past the 1 min 40 s of the last run"


def test_the_runner_keeps_the_duration_of_a_step_for_the_next_estimate(tmp_path):
    lines, clock = [], FakeClock()
    runner = Runner(ResultCache(tmp_path), force=False, progress=lines.append)
    # the Runner's own tracker (its line sink and its timings file beside the cache) on the fake clock
    runner.tracker = Progress(runner.tracker.emit, timings=runner.tracker.timings, clock=clock, ticker=False)
    runner("a long step", "test-kind", {"x": 1}, "code", lambda: (clock.advance(75.0), {"value": 1})[1])
    assert Timings(tmp_path / "timings.json").get("test-kind", "a long step") == 75.0
    assert lines[0] == "[  1] a long step ..." and "done in" in lines[-1]


@pytest.mark.parametrize("damage", ["[]", "{", "\"text\"", "[" * 100000, b"\xff\xfe"])
def test_a_damaged_timings_file_only_costs_the_estimates(tmp_path, damage):
    """Issue 32, 7: timings.json that is a list, broken, a string, nested 100,000 deep or not UTF-8 is read
    as no estimates, and the next duration is written over it."""
    from verify.progress import Timings
    f = tmp_path / "timings.json"
    f.write_bytes(damage if isinstance(damage, bytes) else damage.encode())
    t = Timings(f)
    assert t.get("solid-units", "x") is None
    t.put("solid-units", "x", 2.5)
    assert Timings(f).get("solid-units", "x") == 2.5
