"""The one bisection rule (fri_mpc/bench/bisection.py): a bracket of the survival threshold, within tol."""

from __future__ import annotations

import math

import pytest

from fri_mpc.bench.bisection import Bracket, bisect_survival
from fri_mpc.errors import ConfigError


def step(threshold: float):
    """survives(a) = a <= threshold, counting its calls: a controller with a known capability."""
    calls = []

    def survives(a: float) -> bool:
        calls.append(a)
        return a <= threshold

    return survives, calls


@pytest.mark.parametrize("threshold", [0.0123, 0.5, 1.0, 3.14159, 3.99])
@pytest.mark.parametrize("tol", [0.1, 0.01, 1e-4])
def test_brackets_the_threshold_within_tol(threshold, tol):
    """low survived, high failed, the threshold between them, high - low <= tol (the definition of the answer)."""
    survives, calls = step(threshold)
    r = bisect_survival(survives, 4.0, tol)
    assert not r.saturated
    assert r.low <= threshold < r.high
    assert r.high - r.low <= tol * (1 + 1e-9)
    assert survives(r.low) and not survives(r.high)
    # plain bisection of [0, 4]: the top, then ceil(log2(4 / tol)) halvings at most
    assert r.runs == len(calls) - 2 <= 1 + math.ceil(math.log2(4.0 / tol))


def test_survives_the_top_returns_saturated():
    """A controller that survives the bracket's top: saturated after one run, no failing amplitude (high = inf)."""
    survives, calls = step(10.0)
    r = bisect_survival(survives, 4.0, 0.01)
    assert r == Bracket(4.0, math.inf, 1, True)
    assert calls == [4.0]


def test_fails_everything_returns_low():
    """Fails even the smallest amplitude tried: low stays at the given low (taken as survived), high within tol."""
    survives, _ = step(-1.0)
    r = bisect_survival(survives, 4.0, 0.01)
    assert r.low == 0.0 and 0.0 < r.high <= 0.01
    assert not r.saturated


@pytest.mark.parametrize("offset", [0.0, 0.004, -0.004])
def test_a_good_guess_closes_in_two_runs(offset):
    """A guess within tol / 2 of the threshold: the two runs guess -+ tol / 2 are the bracket; the top is not run."""
    threshold, tol = 1.2345, 0.01
    survives, calls = step(threshold)
    r = bisect_survival(survives, 4.0, tol, guess=threshold + offset)
    assert r.runs == 2 and len(calls) == 2
    assert r.low <= threshold < r.high and r.high - r.low <= tol * (1 + 1e-9)
    assert 4.0 not in calls


@pytest.mark.parametrize("guess", [0.0, 0.3, 2.9, 3.999, 7.0, -1.0])
def test_a_bad_guess_still_brackets_at_most_two_runs_more(guess):
    """Whatever the guess, the answer is the same kind of bracket, at most two runs dearer than plain bisection."""
    threshold, tol = 1.2345, 0.01
    plain = bisect_survival(step(threshold)[0], 4.0, tol)
    r = bisect_survival(step(threshold)[0], 4.0, tol, guess=guess)
    assert r.low <= threshold < r.high and r.high - r.low <= tol * (1 + 1e-9)
    assert r.runs <= plain.runs + 2


def test_guess_above_a_saturating_controller_still_saturates():
    """A guess does not hide saturation: surviving the top is reported as before."""
    r = bisect_survival(step(10.0)[0], 4.0, 0.01, guess=2.0)
    assert r.saturated and r.low == 4.0 and r.high == math.inf


def test_progress_ends_at_one_and_never_goes_past():
    """The progress fractions rise, stay <= 1 and end at exactly 1 (a bar never passes 100 %)."""
    seen = []
    bisect_survival(step(1.0)[0], 4.0, 1e-3, progress=seen.append)
    assert seen[-1] == 1.0
    assert all(0.0 < f <= 1.0 for f in seen)
    assert seen == sorted(seen)


@pytest.mark.parametrize("kwargs", [{"high": 0.0}, {"high": math.inf}, {"tol": 0.0}, {"tol": math.nan}])
def test_bad_bracket_or_tolerance_refused(kwargs):
    """A bracket that is empty or infinite, or a tolerance that is not positive, is refused in one line."""
    args = {"high": 4.0, "tol": 0.01, **kwargs}
    with pytest.raises(ConfigError, match="bisection"):
        bisect_survival(step(1.0)[0], **args)
