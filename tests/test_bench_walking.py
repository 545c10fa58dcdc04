"""fri_mpc.bench.walking: the bench's humanoid-walking section (the G1 and the exact LIPM on one plan)."""

from __future__ import annotations

import math

import pytest

from fri_mpc.bench import walking
from fri_mpc.bench.humanoid import g1_config
from fri_mpc.build import build_run
from fri_mpc.config import load_config


def test_the_quick_walk_lasts_what_its_plan_lasts():
    """walk_duration_s is the plan's own length (an independent route: the built plan's phases), so --quick's
    duration (that plus 0.5 s) covers the whole shortened walk."""
    ov = walking._overrides(True)
    run = build_run(load_config(g1_config(walking.WALK_CONFIG), [*ov, "plant.engine=lipm"]))
    plan = run.reference.plan
    r = run.config.reference
    assert plan.n_steps == walking.QUICK_STEPS
    assert walking.walk_duration_s(plan.n_steps, r.single_support_s, r.double_support_s, r.initial_double_support_s,
                                   r.final_double_support_s) == pytest.approx(plan.duration_s, abs=1e-12)
    assert run.config.simulation.duration_s == pytest.approx(plan.duration_s + 0.5)


def test_the_lipm_run_of_the_walk_and_its_table_row():
    """The LIPM engine's run of the shortened walk stands, tracks to well under a millimetre (the exact LIPM
    under mpc_ude: README's walk rows are tenths of a mm), and its row reads what the record holds."""
    rec = walking.walk_job(("mpc_ude", "lipm", walking._overrides(True)))
    assert rec["fell"] is False and 0.0 < rec["fri_rms_m"] < 1e-3
    assert len(rec["com_path_m"]) == len(rec["cop_path_m"]) > 100
    fake = {"config": walking.WALK_CONFIG, "overrides": [], "ratio_g1_to_lipm": {"mpc_ude": 2.0},
            "records": [{**rec, "engine": "humanoid", "walking": None}, rec]}
    lines = walking.walking_lines(fake)
    rows = [line for line in lines if line.startswith("| mpc_ude |")]
    assert len(rows) == 2 and f"{1e3 * rec['fri_rms_m']:.3f}" in rows[1] and "| 2.00 |" in rows[0]
    stripped = walking.without_paths(fake)
    assert all(not set(walking.PATH_KEYS) & set(r) for r in stripped["records"])
    assert math.isclose(stripped["records"][1]["fri_rms_m"], rec["fri_rms_m"])


def test_the_walking_push_search_brackets_a_survived_and_a_felled_force_on_the_lipm():
    """On the exact LIPM (cheap) the search's two ends are a run that walked on and one that fell, PUSH_TOLERANCE_N
    apart, inside [0, PUSH_HIGH_N]: the rule of fri_mpc.bench.bisection, applied to g1_walk_push."""
    rec = walking._push_job(("sfc_ude", "lipm", ()))
    assert not rec["saturated"] and 0.0 < rec["force_N"] < rec["felled_N"] <= walking.PUSH_HIGH_N
    assert rec["felled_N"] - rec["force_N"] <= walking.PUSH_TOLERANCE_N * (1 + 1e-9)
    assert not walking.walk_push_survives("sfc_ude", "lipm", rec["felled_N"])  # the felled end is a run that fell
