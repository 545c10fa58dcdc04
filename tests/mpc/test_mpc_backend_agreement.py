"""Every installed backend gives the same closed loop: same fall outcome, FRI RMS within 1 %.

Swapping ``controller.backend`` is a configuration choice that must not change
a result (issue 22 §1). Each installed backend of the registry
(``fri_mpc.mpc.backends``) runs ``paper_mpc_double_support`` for 5 s (the
heel's rows bind from about 4 s: the backend solves, not the fast path,
answer there) and ``walk`` for 2 s (four single-support phases, whose sole
binds in each) with ``mpc_ude``; DAQP, the default, is the reference.

The compared figure is the planar FRI RMS, ``sqrt(rms_x^2 + rms_y^2)`` (the
RMS length of the error vector). Per axis the 1 % test would be a test of the
last digits: on the double-support run the y error is 0.09 mm (x: 8.4 mm), and
qpOASES's and OSQP's answers differ from DAQP's there by 0.1-0.5 mm, the
solvers' own accuracy on this QP (its Hessian reaches 7e11).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.mpc.backends import BACKENDS

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
RUNS = {"paper_mpc_double_support": 5.0, "walk": 2.0}
INSTALLED = sorted(name for name, cls in BACKENDS.items() if cls.installed_solvers())
REFERENCE = "daqp"
#: OSQP on walk: ADMM stops at eps 1e-6 relative to ||q|| (2e11 here), which leaves CoPs centimetres from the
#: optimum on this ill-conditioned QP (measured over 2.5 s of walk: planar FRI RMS 12 mm against DAQP's 0.25 mm; eps 1e-7 still 3 mm)
KNOWN = {("osqp", "walk"): "ADMM's accuracy on the walk QP: FRI RMS 12 mm against 0.25 mm (README, MPC backends)"}

_results: dict[tuple[str, str], tuple[bool, float]] = {}


def _run(backend: str, config: str) -> tuple[bool, float]:
    key = (backend, config)
    if key not in _results:
        cfg = load_config(CONFIGS / f"{config}.toml", [f"controller.backend={backend}", "controller.name=mpc_ude",
                                                       f"simulation.duration_s={RUNS[config]}"])
        _, m = build_run(cfg).simulate()
        assert m["mpc"]["backend_solves"] > 0  # the constraints bound: a backend, not the fast path, answered
        _results[key] = (bool(m["fell"]), math.hypot(m["axes"]["x"]["fri_error_rms_m"], m["axes"]["y"]["fri_error_rms_m"]))
    return _results[key]


def test_every_core_backend_is_installed():
    """daqp, osqp, qpsolvers and casadi are core dependencies: the agreement below covers all four."""
    assert {"daqp", "osqp", "qpsolvers", "casadi"} <= set(INSTALLED)


@pytest.mark.parametrize("config", sorted(RUNS))
@pytest.mark.parametrize("backend", [b for b in INSTALLED if b != REFERENCE])
def test_backend_agrees_with_daqp(backend, config, request):
    """Same fall outcome as DAQP and planar FRI RMS within 1 % of DAQP's."""
    if (backend, config) in KNOWN:
        request.applymarker(pytest.mark.xfail(strict=True, reason=KNOWN[backend, config]))
    fell_ref, rms_ref = _run(REFERENCE, config)
    fell, rms = _run(backend, config)
    assert fell == fell_ref
    assert rms == pytest.approx(rms_ref, rel=0.01)
