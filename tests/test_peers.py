"""The peer adapters of ``benchmarks/peers.py`` (benchmarks/peer_adapters/) solve our MPC problem.

qpmpc, do-mpc and clarabel are in the ``test`` extra, so these run wherever the README's test command runs.
"""

import importlib.util
import io
import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parents[1] / "benchmarks"

def _peers():
    spec = importlib.util.spec_from_file_location("peers_bench", BENCHMARKS / "peers.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["peers_bench"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def case():
    mod = _peers()
    problem = mod.default_problem()
    seq = mod.make_sequence("sole", 1, problem)
    step, qp = mod.our_solver(problem)
    return mod, problem, seq[0], step(seq[0]), qp


def test_the_peers_are_installed_where_the_tests_run():
    """The test extra brings both peers: the comparison the README reports is checked here, not skipped."""
    mod = _peers()
    assert mod.have("qpmpc") and mod.have("do_mpc") and mod.have("clarabel")


@pytest.mark.parametrize("fast", [True, False], ids=["fastest", "documented"])
def test_qpmpc_first_cop_agrees(case, fast):
    """On one sole with our slack 0 (hard terminal rows are then the same problem), qpmpc's first CoP is ours
    within COP_TOL_M, and the capture point's dynamics have no dhat term (the affine residual vanishes)."""
    mod, problem, st, ours, qp = case
    assert ours.slack <= mod.SLACK_ZERO_M
    peer = mod.QpmpcPeer(problem, st, fast=fast)
    sol = peer.solution(st, peer.step(st))
    tol = mod.COP_TOL_M if fast else 1e-3  # the documented row's Clarabel defaults are looser (README, peers note)
    assert np.max(np.abs(sol.cops[0] - ours.cops[0])) <= tol
    assert peer.affine_residual < 1e-9


def test_do_mpc_first_cop_agrees(case):
    """do-mpc (IPOPT told the problem is a QP) writes the same cost and rows: its first CoP is ours within COP_TOL_M."""
    mod, problem, st, ours, qp = case
    peer = mod.DoMpcPeer(problem, st, fast=True)
    sol = peer.solution(st, peer.step(st))
    assert np.max(np.abs(sol.cops[0] - ours.cops[0])) <= mod.COP_TOL_M


def test_the_objective_of_our_own_plan_compares_equal(case):
    """compare() on our plan against itself: zero first-CoP gap and zero objective gap on the compared step."""
    mod, problem, st, ours, qp = case
    cop_d, obj_d, n = mod.compare(qp, [st], [ours], [ours], hard_terminal=True)
    assert (cop_d, obj_d, n) == (0.0, 0.0, 1)


def test_a_short_run_writes_an_agreeing_table():
    """run() over 3 steps of double support: a row for ours and one per peer usage, the fastest rows agree, and
    the Markdown table has one line per row below its header."""
    mod = _peers()
    rows, notes = mod.run(3, ["double"], budget_s=60.0, log=io.StringIO())
    assert notes == []
    assert [r["peer"] for r in rows] == ["fri-mpc (ours)", "qpmpc", "qpmpc", "do-mpc", "do-mpc"]
    assert all("error" not in r for r in rows)
    fastest = [r for r in rows if r["usage"].startswith("fastest")]
    assert len(fastest) == 2 and all(r["agree"] for r in fastest)
    table = mod.markdown(rows, notes).split("\n\n")[0].splitlines()
    assert len(table) == 2 + len(rows)
