"""fri_mpc.progress: a bar on a terminal, plain lines elsewhere, silence on request."""

from __future__ import annotations

import io
import re

from fri_mpc.progress import fraction_callback, progress_bar


class _Terminal(io.StringIO):
    """A stream that says it is a terminal (with no size: the plain lines' case of a 0-column tty)."""

    def isatty(self) -> bool:
        return True


def test_off_a_terminal_the_count_arrives_as_plain_lines_ending_at_the_total():
    """4 items, a line at most every hour: only the last update writes, '4/4 runs, 100 %'."""
    out = io.StringIO()
    bar = progress_bar(4, "bench", stream=out, plain_every_s=3600.0)
    for _ in range(4):
        bar.update(1)
    bar.close()
    lines = out.getvalue().splitlines()
    assert len(lines) == 1
    assert re.fullmatch(r"bench: 4/4 runs, 100 % after \d+ s", lines[0])


def test_every_update_writes_when_the_interval_is_zero_and_the_percentages_are_the_counts():
    """plain_every_s = 0: one line per update; item k of 4 reads k/4 and 25 k %."""
    out = io.StringIO()
    bar = progress_bar(4, "sweep", stream=out, unit="case", plain_every_s=0.0)
    for _ in range(4):
        bar.update(1)
    lines = out.getvalue().splitlines()
    assert [re.match(r"sweep: (\d)/4 cases, (\d+) %", line).groups() for line in lines] == [
        ("1", "25"), ("2", "50"), ("3", "75"), ("4", "100")]


def test_a_stopped_count_says_where_it_stopped_on_close():
    """Closed at 3 of 10 (an interrupted stage): close() writes the 3/10 line that the throttle held back."""
    out = io.StringIO()
    bar = progress_bar(10, "runs", stream=out, plain_every_s=3600.0)
    bar.update(3)
    assert out.getvalue() == ""
    bar.close()
    assert "runs: 3/10 runs, 30 %" in out.getvalue()


def test_disabled_progress_writes_nothing_but_still_counts():
    """enabled=False: no output at all, on a terminal or not, while n counts the updates."""
    for stream in (io.StringIO(), _Terminal()):
        bar = progress_bar(5, "quiet", enabled=False, stream=stream)
        bar.update(2)
        bar.close()
        assert stream.getvalue() == "" and bar.n == 2


def test_a_terminal_without_a_size_gets_plain_lines():
    """A tty reporting no size (a StringIO has no file descriptor) is treated as a log: plain lines, no tqdm."""
    out = _Terminal()
    bar = progress_bar(2, "tty", stream=out, plain_every_s=0.0)
    bar.update(2)
    assert out.getvalue().startswith("tty: 2/2 runs, 100 %")
    assert "\r" not in out.getvalue()  # a tqdm frame would redraw with carriage returns


def test_forced_bar_is_tqdm():
    """enabled=True draws tqdm's bar whatever the stream: its frame has the total and the unit."""
    out = io.StringIO()
    bar = progress_bar(3, "forced", enabled=True, stream=out, unit="task")
    bar.update(3)
    bar.close()
    assert "forced" in out.getvalue() and "3/3" in out.getvalue() and "task" in out.getvalue()


def test_a_fraction_callback_rounds_to_its_resolution_and_closes_at_one():
    """Fractions 0.004 .. 1.0 on a resolution of 100: percentages only, never above 100, one last line at 1.0;
    a fraction past 1 or below 0 is clipped."""
    out = io.StringIO()
    report = fraction_callback("run", stream=out)
    for f in (-0.5, 0.004, 0.5, 0.994, 1.7):
        report(f)
    text = out.getvalue()
    assert text.splitlines()[-1].startswith("run: 100 % after")
    assert "/" not in text  # a percentage bar does not print item counts
    assert all(int(p) <= 100 for p in re.findall(r"(\d+) %", text))
