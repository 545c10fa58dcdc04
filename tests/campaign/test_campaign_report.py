"""campaign/report: summary.json and summary.md with both survival definitions, and the figures."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fri_mpc.campaign import load_spec, plan_tasks
from fri_mpc.campaign.report import plot_survival_vs_direction, plot_survival_vs_impulse, summarize, summary_markdown
from fri_mpc.campaign.task import RECORD_FIELDS


def _records(spec, outcomes):
    """Records of the spec's tasks with ``outcomes[i] = (fell, foot_rotation_time_s, impulse, direction)``."""
    out = []
    for task, (fell, rot, impulse, direction) in zip(plan_tasks(spec), outcomes):
        r = {k: None for k in RECORD_FIELDS}
        r.update(task_id=task["task_id"], controller=task["controller"], sample=task["sample"], engine="lipm",
                 params=task["params"], fell=fell, fall_time_s=1.0 if fell else None, fri_rms_m={"x": 0.01, "y": 0.01},
                 cop_outside_max_m=0.0, foot_rotation_time_s=rot, push_impulse_Ns=impulse, peak_force_N=10.0,
                 push_direction_rad=direction, simulated_time_s=1.0, wall_time_s=0.1, cpu_time_s=0.1)
        out.append(r)
    return out


@pytest.fixture
def spec(tmp_path, write_campaign):
    return load_spec(write_campaign(tmp_path, samples=20, controllers=("sfc", "mpc_ude")))


def _outcomes(rng, n):
    """Falls above 6 N s; of the survivors, the foot rotates above 3 N s (0.2 s of rotation), so the two
    definitions of survival have thresholds near 6 and 3 N s; a foot rotation of None (not measured) is flat."""
    out = []
    for i in range(n):
        j = float(rng.uniform(0, 10))
        rot = None if i == 0 else (0.2 if j > 3 else 0.0)
        out.append((j > 6, rot, j, float(rng.uniform(0, 2 * math.pi))))
    return out


def test_flat_footed_survival_is_reported_beside_survival(spec):
    """Counts and intervals of both definitions: survival = no fall; flat-footed = no fall and no foot rotation."""
    outcomes = _outcomes(np.random.default_rng(3), 40)
    records = _records(spec, outcomes)
    s = summarize(spec, records, complete=True, engine="local")
    for c in ("sfc", "mpc_ude"):
        pc = s["per_controller"][c]
        part = [o for o, r in zip(outcomes, records) if r["controller"] == c]
        survived = sum(not f for f, _, _, _ in part)
        flat = sum(not f and not (rot or 0) > 0 for f, rot, _, _ in part)
        assert pc["survival"]["survived"] == survived and pc["survival"]["n"] == 20
        assert pc["flat_foot"]["survival"]["survived"] == flat and pc["flat_foot"]["survival"]["n"] == 20
        assert pc["survived_foot_rotated"] == survived - flat
        lo, hi = pc["flat_foot"]["survival"]["ci95"]
        assert lo <= flat / 20 <= hi  # a Wilson interval holds its rate
        # bins of the two definitions count the same runs; flat-footed survivors are a subset in every bin
        for b, bf in zip(pc["vs_impulse"], pc["flat_foot"]["vs_impulse"]):
            assert b["n"] == bf["n"] and bf["survived"] <= b["survived"]
        assert sum(d["n"] for d in pc["flat_foot"]["vs_direction"]) == 20
    md = summary_markdown(s)
    assert "flat-footed survival" in md and "## Flat-footed survival against push impulse" in md
    row = next(line for line in md.splitlines() if line.startswith("| ") and "| sfc |" in line)
    fs = s["per_controller"]["sfc"]["flat_foot"]["survival"]
    assert f"{100 * fs['rate']:.1f} %" in row


def test_flat_footed_j50_is_the_lower_threshold():
    """Fits on 400 synthetic runs: J50 near the 6 N s fall threshold, flat-footed J50 near the 3 N s rotation one."""
    from fri_mpc.campaign.stats import controller_summary

    rng = np.random.default_rng(5)
    recs = []
    for i, (fell, rot, j, d) in enumerate(_outcomes(rng, 400)):
        # a soft threshold (a logistic of width 0.3 N s around each), so that a maximum-likelihood fit exists
        fell = bool(rng.random() < 1 / (1 + math.exp(-(j - 6) / 0.3)))
        rot = 0.2 if rng.random() < 1 / (1 + math.exp(-(j - 3) / 0.3)) else 0.0
        recs.append({"error": None, "fell": fell, "foot_rotation_time_s": rot, "push_impulse_Ns": j,
                     "push_direction_rad": d, "sample": i, "wall_time_s": 0.1, "cpu_time_s": 0.1,
                     "fri_rms_m": {"x": 0.0, "y": 0.0}, "task_id": str(i), "peak_force_N": 1.0, "fall_time_s": 1.0,
                     "params": {}})
    s = controller_summary(recs, np.linspace(0, 10, 11), lambda r: "")
    assert s["logistic_impulse"]["x50"] == pytest.approx(6.0, abs=0.3)
    assert s["flat_foot"]["logistic_impulse"]["x50"] == pytest.approx(3.0, abs=0.3)


@pytest.fixture
def captured(monkeypatch):
    """The Figure objects the plotting functions save (nothing is written)."""
    from matplotlib.figure import Figure

    figs = []
    monkeypatch.setattr(Figure, "savefig", lambda self, *a, **k: figs.append(self))
    return figs


def test_impulse_figure_legend_is_outside_the_axes(spec, captured, tmp_path):
    """The legend belongs to the figure, below the axes, so it cannot cover a band; flat-footed fits are drawn."""
    s = summarize(spec, _records(spec, _outcomes(np.random.default_rng(8), 40)), complete=True, engine="local")
    plot_survival_vs_impulse(s, tmp_path / "x.png")
    fig = captured[-1]
    ax = fig.axes[0]
    assert ax.get_legend() is None and len(fig.legends) == 1
    fig.canvas.draw()
    legend_box = fig.legends[0].get_window_extent()
    assert legend_box.y1 <= ax.get_window_extent().y0  # wholly below the axes
    assert any(line.get_linestyle() == ":" for line in ax.get_lines())


def test_direction_figure_counts_runs_and_separates_equal_curves(spec, captured, tmp_path):
    """n per sector is printed, and two controllers with equal rates are drawn apart (turned, other marker)."""
    per_sample = _outcomes(np.random.default_rng(9), 20)
    # both controllers meet the same outcome on each sample
    s = summarize(spec, _records(spec, [per_sample[t["sample"]] for t in plan_tasks(spec)]), complete=True, engine="local")
    plot_survival_vs_direction(s, tmp_path / "x.png")
    ax = captured[-1].axes[0]
    counts = [int(t.get_text()[2:]) for t in ax.texts if t.get_text().startswith("n=")]
    assert counts == [d["n"] for d in s["per_controller"]["sfc"]["vs_direction"]] and sum(counts) == 20
    a, b = [line for line in ax.get_lines() if line.get_label() in ("sfc", "mpc_ude")]
    np.testing.assert_array_equal(a.get_ydata(), b.get_ydata())  # equal rates ...
    assert np.all(np.abs(a.get_xdata() - b.get_xdata()) > 0.05)  # ... drawn at different angles
    assert a.get_marker() != b.get_marker()
