"""The peer formulations of ``benchmarks/peers.py`` solve our MPC problem (optional ``peers`` extra)."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest


def _peers():
    spec = importlib.util.spec_from_file_location("peers_bench", Path(__file__).resolve().parents[1] / "benchmarks" / "peers.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["peers_bench"] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def case():
    mod = _peers()
    problem = mod.default_problem()
    seq = mod.make_sequence("sole", 1, problem)
    step, qp = mod._ours(problem)
    return mod, problem, seq[0], step(seq[0]), qp


def test_qpmpc_first_cop_agrees(case):
    pytest.importorskip("qpmpc")
    mod, problem, st, ours, qp = case
    assert ours.slack <= mod.SLACK_ZERO_M  # hard terminal rows are the same problem only then
    peer = mod.QpmpcPeer(problem, st, fast=True)
    sol = peer.solution(st, peer.step(st))
    assert np.max(np.abs(sol.cops[0] - ours.cops[0])) <= mod.COP_TOL_M
    assert peer.affine_residual < 1e-9


def test_do_mpc_first_cop_agrees(case):
    pytest.importorskip("do_mpc")
    mod, problem, st, ours, qp = case
    peer = mod.DoMpcPeer(problem, st, fast=True)
    sol = peer.solution(st, peer.step(st))
    assert np.max(np.abs(sol.cops[0] - ours.cops[0])) <= mod.COP_TOL_M
