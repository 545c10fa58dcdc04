"""Progress reporting for every stage that takes more than a few seconds.

On a terminal a :mod:`tqdm` bar is drawn on stderr; when stderr is not a
terminal (a log file, CI) the same progress is written as plain lines, at most
one every ``plain_every_s`` seconds and at the end, so a captured log still
shows that the work moves. ``enabled=False`` silences both.

Two shapes are offered: :func:`progress_bar` counts items (runs, tasks), and
:func:`fraction_callback` adapts it to the ``progress(fraction)`` callback that
:meth:`fri_mpc.simulation.Simulator.run` calls.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Callable, TextIO

from tqdm import tqdm


class _PlainLines:
    """tqdm's ``update``/``close`` interface, written as plain lines."""

    def __init__(self, total: int, desc: str, unit: str, stream: TextIO, every_s: float) -> None:
        self.total, self.desc, self.unit, self.stream, self.every_s = total, desc, unit, stream, every_s
        self.n = 0
        self.t0 = self._last = time.perf_counter()
        self._closed = False

    def update(self, n: int = 1) -> None:
        self.n += n
        now = time.perf_counter()
        if self.n >= self.total or now - self._last >= self.every_s:
            self._last = now
            self._line(now)

    def set_postfix_str(self, text: str) -> None:  # tqdm's interface; shown on the next line
        self.postfix = text

    def _line(self, now: float) -> None:
        elapsed = now - self.t0
        rate = self.n / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.n) / rate if rate > 0 else None
        eta_text = f", eta {eta:.0f} s" if eta is not None and self.n < self.total else ""
        post = getattr(self, "postfix", "")
        count = "" if self.unit == "%" else f"{self.n}/{self.total} {self.unit}s, "
        self.stream.write(
            f"{self.desc}: {count}{100.0 * self.n / max(self.total, 1):.0f} % after "
            f"{elapsed:.0f} s{eta_text}{'; ' + post if post else ''}\n"
        )
        self.stream.flush()

    def close(self) -> None:
        if not self._closed and self.n < self.total and self.n > 0:
            self._line(time.perf_counter())
        self._closed = True

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class _Silent:
    n = 0

    def update(self, n: int = 1) -> None:
        self.n += n

    def set_postfix_str(self, text: str) -> None:
        pass

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        pass


def _has_size(stream: TextIO) -> bool:
    """A terminal that reports 0 columns (some ``script``, ``docker -t`` or CI set-ups) gets plain lines."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (OSError, ValueError, AttributeError):
        return False
    return size.columns > 0 and size.lines > 0


def progress_bar(total: int, desc: str, *, enabled: bool | None = None, unit: str = "run",
                 stream: TextIO | None = None, plain_every_s: float = 10.0):
    """A progress counter of ``total`` items: a tqdm bar on a terminal, plain lines otherwise.

    ``enabled``: ``None`` chooses by the stream (bar on a terminal, lines
    otherwise), ``True`` forces the bar, ``False`` is silent.
    """
    stream = stream or sys.stderr
    if enabled is False:
        return _Silent()
    if enabled is True or (enabled is None and stream.isatty() and _has_size(stream)):
        # no "nan" in the first frame: tqdm shows "?" until it has a rate
        return tqdm(total=total, desc=desc, unit=unit, file=stream, dynamic_ncols=True, leave=True)
    return _PlainLines(total, desc, unit, stream, plain_every_s)


def fraction_callback(desc: str, *, enabled: bool | None = None, stream: TextIO | None = None,
                      resolution: int = 100) -> Callable[[float], None]:
    """``progress(fraction)`` for :meth:`Simulator.run`, drawn as a bar of ``resolution`` steps."""
    bar = progress_bar(resolution, desc, enabled=enabled, unit="%", stream=stream)

    def report(fraction: float) -> None:
        target = int(round(min(max(fraction, 0.0), 1.0) * resolution))
        if target > bar.n:
            bar.update(target - bar.n)
        if fraction >= 1.0:
            bar.close()

    return report
