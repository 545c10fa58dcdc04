"""The one bisection rule of the benchmark: the largest disturbance a controller survives, as a bracket.

Every capability search of the benchmark (the LIPM sweeps of :mod:`.capability`,
MuJoCo's in :mod:`.engines`, the G1's pushes in :mod:`.humanoid`, the stepping
sweep of :mod:`.stepping` and ``benchmarks/stepping_capability.py``) is
:func:`bisect_survival` on a ``survives(amplitude) -> bool`` of its own.

The rule
--------
``low`` is taken as survived without a run (no disturbance at all, or a value
already shown to survive). The answer is a :class:`Bracket`: ``low`` the
largest amplitude that a run survived (or the given ``low``), ``high`` the
smallest that a run failed, ``high - low <= tol``; or, when a run survives the
top of the bracket, ``saturated`` with ``low`` at that top and ``high`` infinite
(no failing amplitude was found to bisect towards).

A ``guess`` of the threshold (a closed-form bound a controller is known to
realise, or a prediction from a probe run) is tried first: the two runs at
``guess -+ tol / 2`` close the bracket at once when the guess is within
``tol / 2`` of the threshold; otherwise the bracket they leave is bisected as
usual, at the price of at most two runs more than without the guess. Both
ends of every bracket are runs (or the given ``low``), so a guess never
changes what the answer means, only how many runs it takes.

Monotonicity
------------
Bisection assumes that survival is monotone in the amplitude: survived below
the threshold, failed above it. The bracket always holds one amplitude that
survived and, ``tol`` above it, one that failed; where survival is not
monotone it is *a* crossing, not necessarily the largest amplitude survived.
The G1's pelvis pushes are such a case near the edge of the support (a
stronger push can end in a foot tilt that a weaker one escapes, or the
reverse, by how the whole-body controller's contact forces redistribute):
its capability table gives one crossing per controller and direction, and a
guided and a plain search can find different crossings there.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from typing import Callable, Sequence

from ..errors import ConfigError

#: brackets this much wider than ``tol`` (relatively) count as closed: two runs ``tol`` apart differ by rounding
_ROUNDING = 1e-9


@dataclass(frozen=True)
class Bracket:
    """The result of :func:`bisect_survival`.

    ``low``: the largest amplitude survived (or the given ``low``); ``high``:
    the smallest failed (``inf`` when saturated); ``runs``: how many times
    ``survives`` was called; ``saturated``: the top of the bracket survived.
    """

    low: float
    high: float
    runs: int
    saturated: bool


def bisect_survival(
    survives: Callable[[float], bool],
    high: float,
    tol: float,
    low: float = 0.0,
    guess: float | None = None,
    progress: Callable[[float], None] | None = None,
    high_failed: bool = False,
) -> Bracket:
    """Bracket the largest amplitude in ``[low, high]`` that ``survives`` to within ``tol`` (module docstring).

    ``high_failed``: ``high`` is already a run that failed (it is not run again).
    ``progress(fraction)`` is called after each run (an estimate of the share
    done, capped below 1, then 1.0 at the end).
    """
    if not (math.isfinite(low) and math.isfinite(high) and high > low):
        raise ConfigError("bisection bracket", [low, high], "finite [low, high] with low < high")
    if not (math.isfinite(tol) and tol > 0.0):
        raise ConfigError("bisection tol", tol, "a positive finite number")
    lo, hi = float(low), float(high)
    runs = 0
    failed = high_failed  # hi is a run that failed (not the untested top)
    expected = 1 + max(1, math.ceil(math.log2(max((hi - lo) / tol, 1.0)))) + (2 if guess is not None else 0)

    def run(x: float) -> bool:
        nonlocal runs
        runs += 1
        ok = bool(survives(x))
        if progress is not None:
            progress(min(runs / expected, 0.99))
        return ok

    def closed() -> bool:
        return hi - lo <= tol * (1.0 + _ROUNDING)

    if guess is not None and math.isfinite(guess):
        below = min(max(guess - 0.5 * tol, lo), hi)
        for x in (below, below + tol):
            if lo < x < hi and not (failed and closed()):
                if run(x):
                    lo = x
                else:
                    hi, failed = x, True
    if not failed:
        if run(hi):
            if progress is not None:
                progress(1.0)
            return Bracket(hi, math.inf, runs, True)
        failed = True
    while not closed():
        mid = 0.5 * (lo + hi)
        if run(mid):
            lo = mid
        else:
            hi = mid
    if progress is not None:
        progress(1.0)
    return Bracket(lo, hi, runs, False)


def force_table(prog: str, first: str, items: Sequence[str], engines: Sequence[str],
                largest: Callable[[str, str], Bracket], high_N: float, tol_N: float, duration_s: float,
                push_end_s: float) -> int:
    """The command line of a push-force search (``benchmarks/humanoid_step_push.py``, ``humanoid_walk_push.py``).

    Refuses ``--high``, ``--tol`` and a ``--duration`` that ends before the
    push (``push_end_s``) in one line; then prints one Markdown row per
    ``(item, engine)`` of ``largest(item, engine)``'s bracket (survived, felled,
    runs) and its wall time, the first column headed ``first``. Returns the
    exit code: 0, or 2 after a one-line refusal (a ``ConfigError`` of a run's
    configuration included).
    """
    from ..arguments import check_number

    try:
        check_number("--high", high_N, 1e-9, 1e6, "a force in N")
        check_number("--tol", tol_N, 1e-9, 1e6, "a force in N")
        check_number("--duration", duration_s, push_end_s + 1e-9, 3600.0,
                     f"simulated seconds past the push's end at {push_end_s:g} s")
        print(f"| {first} | engine | largest push survived [N] | felled at [N] | runs | wall [s] |")
        print("|---|---|---|---|---|---|")
        for item in items:
            for engine in engines:
                t0 = time.perf_counter()
                b = largest(item, engine)
                wall_s = time.perf_counter() - t0
                print(f"| {item} | {engine} | {b.low:.0f} | {b.high:.0f} | {b.runs} | {wall_s:.0f} |", flush=True)
    except ConfigError as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    return 0
