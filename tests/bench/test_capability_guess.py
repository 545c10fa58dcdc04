"""The capability sweeps' guided bisections (fri_mpc/bench/capability.py): the same brackets, fewer runs."""

from __future__ import annotations

import pytest

from fri_mpc.bench.capability import (
    LINEAR_CONTROLLERS,
    PROBE_FRACTION,
    SWEEPS,
    _simulate,
    bisect_capability,
    linear_prediction,
    model_and_sole,
)
from fri_mpc.bench.runner import capability_file

SHORT = ("controller.enforce_deadline=false", "simulation.duration_s=3.0")


@pytest.mark.parametrize("sweep", ["sine", "constant_x"])
def test_linear_prediction_agrees_with_plain_bisection(sweep):
    """sfc from rest is linear in d while its CoP is in the sole: one probe predicts the threshold that a plain
    bisection (10+ runs) brackets. The prediction is exact for a linear loop, so it must lie in the plain
    bracket widened by the plain tolerance; the guided search must then close in three runs (probe + 2)."""
    path = capability_file(None, "sinusoid")
    params, sole = model_and_sole(path)
    shape = SWEEPS[sweep].overrides
    bound = SWEEPS[sweep].bound(params, sole)
    tol = 0.01
    plain = bisect_capability(path, "sfc", 0.0, 2.0 * bound, tol, SHORT, shape=shape)
    probe = PROBE_FRACTION * bound
    run, log, _ = _simulate(path, "sfc", probe, SHORT, shape)
    guess = linear_prediction(run, log, probe)
    assert plain.amplitude_mps2 - tol <= guess <= plain.upper_mps2 + tol
    guided = bisect_capability(path, "sfc", 0.0, 2.0 * bound, tol, SHORT, shape=shape, probe=probe)
    assert guided.runs == 3 < plain.runs
    assert guided.upper_mps2 - guided.amplitude_mps2 <= tol * (1 + 1e-9)
    # both are brackets of one threshold of a monotone survival: they overlap
    assert guided.amplitude_mps2 < plain.upper_mps2 and plain.amplitude_mps2 < guided.upper_mps2
    assert "sfc" in LINEAR_CONTROLLERS


def test_oracle_bracket_starts_at_the_bound():
    """oracle_dcm realises the closed-form bound (docs/formulation.md, section 9): guessed there, its first two
    runs, tol / 2 either side of the bound, are the bracket (survived below, failed above), and it holds the
    bound."""
    path = capability_file(None, "sinusoid")
    params, sole = model_and_sole(path)
    bound = SWEEPS["sine"].bound(params, sole)
    tol = 0.01
    r = bisect_capability(path, "oracle_dcm", 0.0, 2.0 * bound, tol, SHORT, guess=bound)
    assert r.runs == 2 and not r.saturated
    assert r.amplitude_mps2 == pytest.approx(bound - 0.5 * tol, abs=1e-12)
    assert r.upper_mps2 == pytest.approx(bound + 0.5 * tol, abs=1e-12)
