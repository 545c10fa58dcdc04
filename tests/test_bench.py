"""The benchmark suite: matrix, records, report, capability sweep."""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from fri_mpc.bench import BenchOptions, run_bench
from fri_mpc.bench.capability import (
    bisect_capability,
    closed_form_bound_mps2,
    model_and_sole,
)
from fri_mpc.errors import ConfigError

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"


def _small_suite(tmp_path: Path, amplitude: float = 2.0) -> Path:
    """Two scenarios copied into a private folder (so a test may edit one)."""
    scen = tmp_path / "benchmarks" / "scenarios"
    scen.mkdir(parents=True)
    for name in ("paper_unbounded", "paper_double_support"):
        text = (BENCH / "scenarios" / f"{name}.toml").read_text()
        text = text.replace("sine_amplitude_mps2 = [2.0, 2.0]", f"sine_amplitude_mps2 = [{amplitude}, {amplitude}]")
        text = text.replace("duration_s = 10.0", "duration_s = 1.0")
        (scen / f"{name}.toml").write_text(text)
    return scen


def _bench(tmp_path, scen, out_name="out"):
    out = tmp_path / out_name
    rc = run_bench(BenchOptions(out=out, controllers=["sfc", "sfc_ude"], jobs=1, scenario_dir=scen,
                                capability=False, ude_sweep=False, speed=False, progress=False))
    assert rc == 0
    return out


def test_two_by_two_matrix_writes_records_and_tables(tmp_path):
    """2 scenarios x 2 controllers: 4 records with full metrics and versions; one table per scenario."""
    out = _bench(tmp_path, _small_suite(tmp_path))
    data = json.loads((out / "results.json").read_text())
    assert {(r["scenario"], r["controller"]) for r in data["records"]} == {
        (s, c) for s in ("paper_unbounded", "paper_double_support") for c in ("sfc", "sfc_ude")
    }
    for r in data["records"]:
        m = r["metrics"]
        assert m["controller"] == r["controller"] and "fri_error_rms_m" in m["axes"]["x"] and "support" in m
    assert "numpy" in data["header"]["versions"] and "fri-mpc" in data["header"]["versions"]
    md = (out / "results.md").read_text()
    assert "## Summary" in md and "## paper_unbounded" in md and "## paper_double_support" in md
    for png in ("paper_unbounded_fri.png", "paper_unbounded_cop.png", "paper_unbounded_ude.png", "step_time.png"):
        assert (out / png).read_bytes()[:4] == b"\x89PNG"


def test_table_numbers_come_from_the_runs(tmp_path):
    """Each table cell equals the record's metric; halving the disturbance changes the sfc cell."""
    out1 = _bench(tmp_path, _small_suite(tmp_path / "a"), "out1")
    out2 = _bench(tmp_path, _small_suite(tmp_path / "b", amplitude=1.0), "out2")
    cells = []
    for out in (out1, out2):
        data = json.loads((out / "results.json").read_text())
        rec = next(r for r in data["records"] if r["scenario"] == "paper_unbounded" and r["controller"] == "sfc")
        fri_x_mm = 1e3 * rec["metrics"]["axes"]["x"]["fri_error_rms_m"]
        md = (out / "results.md").read_text()
        section = md.split("## paper_unbounded")[1].split("\n## ")[0]
        row = next(line for line in section.splitlines() if line.startswith("| sfc |"))
        cell = row.split("|")[2].strip().strip("*")
        assert float(cell) == pytest.approx(fri_x_mm, rel=5e-3)
        cells.append(float(cell))
    # SFC's FRI error is linear in the disturbance (|e| = A |G(j1)|): half the amplitude, half the error
    assert cells[1] == pytest.approx(cells[0] / 2, rel=0.05)


def test_best_value_is_bold(tmp_path):
    """In the double-support table, sfc_ude's FRI error (the smaller) is the bold one."""
    out = _bench(tmp_path, _small_suite(tmp_path))
    section = (out / "results.md").read_text().split("## paper_double_support")[1].split("\n## ")[0]
    rows = {line.split("|")[1].strip(): line for line in section.splitlines() if line.startswith("| sfc")}
    assert re.fullmatch(r"\*\*[0-9.e-]+\*\*", rows["sfc_ude"].split("|")[2].strip())
    assert "**" not in rows["sfc"].split("|")[2]


def test_unknown_scenario_or_controller_is_refused(tmp_path):
    """--scenarios and --controllers names are checked before anything runs."""
    scen = _small_suite(tmp_path)
    with pytest.raises(ConfigError, match="--scenarios"):
        run_bench(BenchOptions(out=tmp_path / "o", scenarios=["nope"], scenario_dir=scen, progress=False))
    with pytest.raises(ConfigError, match="--controllers"):
        run_bench(BenchOptions(out=tmp_path / "o", controllers=["nope"], scenario_dir=scen, progress=False))
    assert not (tmp_path / "o").exists()


def test_capability_sweep_recovers_the_closed_form_bound():
    """oracle_dcm knows d: bisection finds A_max = 0.050 (w2 + 1) = 1.583 m/s^2 within 0.02."""
    path = BENCH / "scenarios" / "capability" / "sinusoid.toml"
    params, sole = model_and_sole(path)
    bound = closed_form_bound_mps2(params, sole)
    assert bound == pytest.approx(0.050 * (9.81 / 0.32 + 1), rel=1e-12)
    res = bisect_capability(path, "oracle_dcm", tol=0.01)
    assert not res.saturated
    assert abs(res.amplitude_mps2 - bound) <= 0.02 and res.amplitude_mps2 <= bound + 1e-9 <= res.upper_mps2 + 0.02


@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_keeps_the_complete_records(tmp_path, jobs):
    """SIGINT during bench: exit 130, results.json valid and holding only complete records."""
    import signal
    import subprocess
    import sys
    import time

    scen = _small_suite(tmp_path)
    for p in scen.glob("*.toml"):  # long enough that the interrupt lands mid-matrix (a 30 s run: about 0.6 s)
        p.write_text(p.read_text().replace("duration_s = 1.0", "duration_s = 30.0"))
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fri_mpc.cli", "bench", "--scenario-dir", str(scen), "--out", str(out),
         "--controllers", "sfc,sfc_ude", "--jobs", str(jobs), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        # a test run started in the background (``cmd &``) has SIGINT ignored, and a child would inherit that
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    results = out / "results.json"
    deadline = time.time() + 120
    while not results.exists() and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    assert results.exists(), proc.communicate()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    data = json.loads(results.read_text())
    assert 1 <= len(data["records"]) < 4
    assert all("fri_error_rms_m" in r["metrics"]["axes"]["x"] for r in data["records"])
    assert data["header"]["interrupted"] is True


def _children(pid: int) -> list[str]:
    """The child processes of ``pid`` (Linux: /proc/<pid>/task/<pid>/children)."""
    try:
        return Path(f"/proc/{pid}/task/{pid}/children").read_text().split()
    except OSError:
        return []


def test_sigint_stops_the_capability_stage_even_when_started_ignoring_it(tmp_path):
    """SIGINT on a bench started with SIGINT ignored (``cmd &`` in a script), mid capability sweep on 2 workers.

    Python raises no KeyboardInterrupt for an inherited SIG_IGN, so before the
    CLI restored the handler this bench ran on until SIGTERM. Now: exit 130
    within seconds, the bench's one interrupted line, no traceback.
    """
    import signal
    import subprocess
    import sys
    import time

    scen = _small_suite(tmp_path)
    (scen / "paper_double_support.toml").unlink()
    shutil.copytree(BENCH / "scenarios" / "capability", scen / "capability")
    proc = subprocess.Popen(
        [sys.executable, "-m", "fri_mpc.cli", "bench", "--scenario-dir", str(scen), "--out", str(tmp_path / "out"),
         "--controllers", "sfc", "--jobs", "2", "--no-ude-sweep", "--no-engines", "--no-speed", "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
        start_new_session=True,  # so that a failure can stop the workers too (they hold the pipes open)
    )
    deadline = time.time() + 120  # the matrix runs in this process (1 cell); the capability pool is the first child
    while len(_children(proc.pid)) < 2 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.1)
    assert len(_children(proc.pid)) >= 2, proc.communicate()
    time.sleep(1.0)  # the workers are bisecting (a sweep takes minutes)
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail("SIGINT did not stop the capability stage within 30 s")
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1] == "bench: interrupted; the records already complete are kept"


# ---------------------------------------------------------------------------
# results.md formatting rules and figure scaling (synthetic records: no runs)
# ---------------------------------------------------------------------------

from fri_mpc.bench import cells, figures, report  # noqa: E402
from fri_mpc.bench.suite import _speed_applies  # noqa: E402


def _metrics(fri_m=0.001, fell=False, step_us=40.0, cop_out_m=0.0, rtf=1.0):
    axis = {"fri_error_rms_m": fri_m, "fri_error_max_m": fri_m, "com_error_rms_m": fri_m, "com_error_max_m": fri_m,
            "ude_error_rms_mps2": None, "ude_error_max_mps2": None}
    return {"axes": {"x": dict(axis), "y": dict(axis)}, "fell": fell, "fall_time_s": 1.0 if fell else None,
            "support": {"cop_outside_max_m": cop_out_m, "cop_outside_fraction": 0.0},
            "controller_step_us": {"median": step_us, "p95": step_us}, "real_time_factor": rtf}


def _row(lines, name):
    return next(line for line in lines if line.startswith(f"| {name} |")).split("|")[2:-1]


@pytest.mark.parametrize("value, kind, text", [
    (9.43e-10, "mm", "< 0.001"),   # below the 1 um resolution of a length column
    (2.46e14, "mm", "diverged"),   # beyond DIVERGED_MM = 1e4 mm: a run-away, not a distance
    (1419.3, "mm", "1419"),        # three significant digits, but no fewer integer digits
    (0.0752, "mm", "0.075"),       # 3 significant digits would be 0.0752: capped at the 0.001 mm resolution
    (33.64, "mm", "33.6"),
    (38.26, "us", "38.3"),
    (0.0, "mm", "0"),
    (None, "mm", "-"),
    (float("nan"), "us", "-"),
    (0.005, "", "0.005"),          # a ratio without a unit: three significant digits, no padding zeros
])
def test_table_numbers_follow_the_formatting_rules(value, kind, text):
    """Each cell reads what the measurement supports (see report's module docstring for the rules)."""
    assert cells.fmt_value(value, kind) == text


def test_capability_amplitudes_one_tolerance_apart_read_differently():
    """Bisection to 0.01 m/s^2: 1.0156 and 1.0234 need three decimals (1.016 / 1.023), not 1.02 twice."""
    nd = cells.digits_for(0.01)
    assert nd == 3 and f"{1.0156:.{nd}f}" != f"{1.0234:.{nd}f}"
    assert cells.digits_for(0.1) == 2


def test_a_lone_survivor_is_not_marked_best():
    """One controller stood, two fell: nothing is bold, not even its (slowest) step time."""
    recs = [{"controller": "a", "metrics": _metrics(fell=True, step_us=10.0)},
            {"controller": "b", "metrics": _metrics(fell=True, step_us=20.0)},
            {"controller": "c", "metrics": _metrics(step_us=90.0)}]
    lines = report.scenario_table(recs)
    assert not any("**" in line for line in lines)


def test_bold_is_the_best_among_runs_that_stood():
    """Two stood: the smaller FRI error and the faster step are bold; the fallen run's smaller numbers are not."""
    recs = [{"controller": "a", "metrics": _metrics(fri_m=0.002, step_us=50.0)},
            {"controller": "b", "metrics": _metrics(fri_m=0.001, step_us=80.0)},
            {"controller": "c", "metrics": _metrics(fri_m=0.0001, step_us=5.0, fell=True)}]
    lines = report.scenario_table(recs)
    a, b, c = _row(lines, "a"), _row(lines, "b"), _row(lines, "c")
    assert b[0].strip() == "**1.00**" and "**" not in a[0]     # FRI RMS x: 1 mm beats 2 mm
    assert a[6].strip() == "**50.0**" and "**" not in b[6]     # step median: 50 us beats 80 us
    assert "**" not in "".join(c)                                # 0.1 mm and 5 us, but it fell
    assert "did not fall" in cells.BOLD_RULE


def _capture_figure(monkeypatch):
    """Replace save_figure so a test can read the figure's axes instead of a PNG."""
    figs = []
    monkeypatch.setattr(figures, "save_figure", lambda fig, path: figs.append(fig))
    return figs


def _plot_record(name, t_end, estimate, fell):
    t = np.arange(0.0, t_end + 1e-9, 0.01)
    d = np.column_stack([2 * np.sin(t), 2 * np.cos(t)])
    full_t = np.arange(0.0, 10.0 + 1e-9, 0.01)
    return {"controller": name,
            "metrics": {"fell": fell, "fall_time_s": t_end if fell else None},
            "plot": {"time_s": t, "disturbance_estimate_mps2": estimate(t, d), "disturbance_mps2": d,
                     "fri_eq9_m": 0.01 * d, "reference_fri_m": np.zeros_like(d),
                     "scenario_time_s": full_t, "scenario_disturbance_mps2": np.column_stack([2 * np.sin(full_t), 2 * np.cos(full_t)]),
                     "scenario_reference_fri_m": np.zeros((full_t.size, 2))}}


def test_estimate_panels_scale_to_the_runs_that_stood(monkeypatch):
    """An estimate clipped at +-100 m/s^2 in a fall does not set the scale: |d| = 2, so the limits stay within +-3."""
    import matplotlib

    matplotlib.use("Agg")
    figs = _capture_figure(monkeypatch)
    stood = _plot_record("stood", 10.0, lambda t, d: d, fell=False)
    fell = _plot_record("fell", 3.0, lambda t, d: np.where(t[:, None] > 2.0, 100.0, d), fell=True)
    figures.plot_ude_overlay([stood, fell], "s", Path("unused.png"))
    for ax in figs[0].axes:
        lo, hi = ax.get_ylim()
        # signal_limits: [-2, 2] padded by 15 % of the 4 m/s^2 span = [-2.6, 2.6]
        assert lo == pytest.approx(-2.6, abs=0.01) and hi == pytest.approx(2.6, abs=0.01)
        # the fall is marked by a vertical line at 3.0 s
        assert any(len(line.get_xdata()) == 2 and np.allclose(line.get_xdata(), [3.0, 3.0]) for line in ax.get_lines())
    assert "fell at 3.00 s" in " ".join(t.get_text() for t in figs[0].legends[0].get_texts())


def test_reference_is_drawn_over_the_whole_scenario(monkeypatch):
    """Every run fell by 4.5 s; the desired FRI and true d still run to the scenario's 10 s."""
    import matplotlib

    matplotlib.use("Agg")
    figs = _capture_figure(monkeypatch)
    recs = [_plot_record("a", 4.4, lambda t, d: d, fell=True), _plot_record("b", 4.5, lambda t, d: d, fell=True)]
    figures.plot_fri_overlay(recs, "s", Path("unused.png"))
    figures.plot_ude_overlay(recs, "s", Path("unused.png"))
    fri_ref = next(ln for ln in figs[0].axes[0].get_lines() if ln.get_label() == "desired")
    true_d = next(ln for ln in figs[1].axes[0].get_lines() if ln.get_label() == "true d")
    assert fri_ref.get_xdata()[-1] == pytest.approx(10.0) and true_d.get_xdata()[-1] == pytest.approx(10.0)


def test_identical_estimates_say_they_hide_each_other(monkeypatch):
    """Two controllers with the same estimate: the second's legend entry names the first."""
    import matplotlib

    matplotlib.use("Agg")
    figs = _capture_figure(monkeypatch)
    recs = [_plot_record("a", 10.0, lambda t, d: d, fell=False), _plot_record("b", 10.0, lambda t, d: d, fell=False)]
    figures.plot_ude_overlay(recs, "s", Path("unused.png"))
    texts = [t.get_text() for t in figs[0].legends[0].get_texts()]
    assert "b (same as a, hidden under it)" in texts and "a" in texts


def test_a_narrowed_bench_narrows_its_speed_stage():
    """The speed tables time the MPC: left out (and said why) without an MPC controller, in --quick, with --no-speed."""
    base = dict(out=Path("unused"))
    assert "no MPC controller" in _speed_applies(BenchOptions(controllers=["sfc", "sfc_ude"], **base), ["sfc", "sfc_ude"])
    assert _speed_applies(BenchOptions(controllers=["sfc", "mpc_ude"], **base), ["sfc", "mpc_ude"]) is None
    assert _speed_applies(BenchOptions(**base), ["sfc"]) is None  # not narrowed: the full suite times the MPC
    assert "--quick" in _speed_applies(BenchOptions(quick=True, **base), ["mpc"])
    assert "--no-speed" in _speed_applies(BenchOptions(speed=False, **base), ["mpc"])


def test_speed_stage_is_a_callable_with_progress(tmp_path):
    """run_bench calls the given speed stage with a progress callback and puts its Markdown under ## Speed."""
    calls = []

    def stage(out, quick, progress):
        progress(1, 2, "case 1")
        progress(2, 2, "case 2")
        calls.append((out, quick))
        return "### fake speed table", None

    scen = _small_suite(tmp_path)
    out = tmp_path / "out"
    rc = run_bench(BenchOptions(out=out, controllers=["mpc"], scenarios=["paper_unbounded"], jobs=1, scenario_dir=scen,
                                capability=False, ude_sweep=False, speed=True, progress=False, speed_stage=stage))
    assert rc == 0 and calls == [(out, False)]
    assert "### fake speed table" in (out / "results.md").read_text().split("## Speed")[1]


def test_bench_refuses_an_output_file_before_any_run(tmp_path, monkeypatch):
    """--out naming an existing file: ConfigError naming --out, raised before the matrix starts."""
    import fri_mpc.bench.suite as bench

    monkeypatch.setattr(bench, "run_matrix", lambda *a, **k: pytest.fail("the matrix ran"))
    target = tmp_path / "file"
    target.write_text("x")
    with pytest.raises(ConfigError, match="^--out"):
        run_bench(BenchOptions(out=target, controllers=["sfc"], scenarios=["paper_unbounded"],
                               scenario_dir=_small_suite(tmp_path), progress=False))


def test_a_column_where_all_tie_has_no_bold():
    """Every run that stood has 0 mm outside the polygon: nobody is best there, so no bold in that column."""
    recs = [{"controller": "a", "metrics": _metrics(fri_m=0.002)}, {"controller": "b", "metrics": _metrics(fri_m=0.001)}]
    lines = report.scenario_table(recs)
    col = [c[0] for c in cells.COLUMNS].index("CoP outside max [mm]")
    assert _row(lines, "a")[col].strip() == "0" and _row(lines, "b")[col].strip() == "0"
    assert _row(lines, "b")[0].strip() == "**1.00**"  # the FRI column still has its best


def _capability_two_robots():
    """A capability payload of two robots, one shape, two controllers (ratios chosen to tell the rows apart)."""
    robots = [{"robot": "nao", "label": "NAO", "file": "sinusoid.toml", "source": "Table I", "mass_kg": 5.18,
               "com_height_m": 0.32, "omega2_per_s2": 30.656, "sole_vertices_m": [], "sole_x_m": [-0.047, 0.11],
               "sole_y_m": [-0.05, 0.05]},
              {"robot": "hrp4", "label": "HRP-4", "file": "hrp4.toml", "source": "Kaneko 2011", "mass_kg": 39.0,
               "com_height_m": 0.78, "omega2_per_s2": 12.577, "sole_vertices_m": [], "sole_x_m": [-0.112, 0.112],
               "sole_y_m": [-0.065, 0.065]}]
    sweeps = []
    for robot, bound, mpc in (("nao", 1.533, 1.497), ("hrp4", 0.8175, 0.7983)):
        for c, a in (("mpc_ude", mpc), ("oracle_dcm", bound)):
            sweeps.append({"sweep": "constant_y", "description": "", "robot": robot, "controller": c,
                           "amplitude_mps2": a, "upper_mps2": a + 0.005, "bound_mps2": bound,
                           "ratio_to_bound": a / bound,
                           "ratio_to_oracle": a / bound if c == "mpc_ude" else float("nan"), "runs": 9,
                           "saturated": False})
    return {"description": "d", "bound_mps2": 1.583, "tolerance_mps2": 0.01, "robots": robots, "sweeps": sweeps,
            "controllers": [{"controller": "mpc_ude", "amplitude_mps2": 1.552, "upper_mps2": 1.558, "runs": 9,
                             "saturated": False}]}


def test_every_shape_table_has_a_robot_column_and_names_each_robots_numbers(tmp_path):
    """One row per (robot, shape, controller), the robot's label first; each robot's mass, z_c and sole listed."""
    header = {"date": "today", "machine": "m", "versions": {}}
    text = report.write_markdown(tmp_path / "r.md", [], [], [], header, _capability_two_robots())
    rows = [line for line in text.splitlines() if line.startswith(("| HRP-4 |", "| NAO |"))]
    # 0.7983 / 0.8175 = 0.977 (A / bound and A / oracle: the oracle here sits on the bound)
    assert "| HRP-4 | constant_y | mpc_ude | 0.798 | 0.818 | 0.977 | 0.977 |" in rows
    assert len(rows) == 4 and "| robot | shape | controller |" in text
    assert "**HRP-4** (`capability/hrp4.toml`): m = 39 kg, z_c = 0.78 m" in text
    assert "sole x in [-0.112, 0.112] m, y in [-0.065, 0.065] m; Kaneko 2011." in text


def test_capability_figure_has_one_panel_per_robot_with_the_ratios(monkeypatch, tmp_path):
    """Two robots: two panels; each bar's height is that robot's A / bound (mpc_ude 0.977 on HRP-4, oracle 1)."""
    figs = _capture_figure(monkeypatch)
    figures.plot_capability(_capability_two_robots(), tmp_path / "c.png")
    axes = figs[0].axes
    assert len(axes) == 2 and axes[1].get_title().startswith("HRP-4: m = 39 kg")
    heights = sorted(round(p.get_height(), 4) for p in axes[1].patches)
    assert heights == [round(0.7983 / 0.8175, 4), 1.0]


def test_a_bench_into_an_earlier_bench_clears_its_files_and_says_so(tmp_path, capsys):
    """An earlier bench's figures do not survive beside a smaller report; the user's own files do.

    The second bench runs one scenario of two: its folder holds exactly that scenario's figures afterwards.
    """
    scen = _small_suite(tmp_path)
    out = _bench(tmp_path, scen)
    assert (out / "paper_double_support_fri.png").exists()
    (out / "notes.txt").write_text("mine")
    (out / "capability.png").write_bytes(b"\x89PNG old")  # a section this bench does not run
    (out / "humanoid_step_mpc_ude.mp4").write_bytes(b"old clip")  # the full bench's stepping clip
    capsys.readouterr()
    rc = run_bench(BenchOptions(out=out, controllers=["sfc"], scenarios=["paper_unbounded"], jobs=1, scenario_dir=scen,
                                capability=False, ude_sweep=False, speed=False, engines=False, progress=False))
    assert rc == 0
    said = capsys.readouterr().out
    assert re.search(r"bench: removed \d+ files of an earlier bench from ", said)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["paper_unbounded_cop.png", "paper_unbounded_fri.png", "step_time.png"]  # sfc: no estimate figure
    assert (out / "notes.txt").read_text() == "mine"
    assert not (out / "humanoid_step_mpc_ude.mp4").exists()


def test_the_figures_bar_counts_the_scenarios(tmp_path, capsys):
    """Two scenarios drawn: the plain progress line reads 2/2 scenarios (the step-time figure is not one)."""
    out = tmp_path / "out"
    rc = run_bench(BenchOptions(out=out, controllers=["sfc"], jobs=1, scenario_dir=_small_suite(tmp_path),
                                capability=False, ude_sweep=False, speed=False, engines=False, progress=None))
    assert rc == 0
    err = capsys.readouterr().err
    assert "figures: 2/2 scenarios" in err and "3/3 scenarios" not in err


def test_an_empty_out_is_refused(tmp_path, monkeypatch, capsys):
    """`--out ''` is not the current folder nor a default: exit 2 and one line naming --out."""
    from fri_mpc.cli import main

    monkeypatch.chdir(tmp_path)
    for argv in (["bench", "--quick", "--out", ""], ["run", "paper", "--out", ""]):
        assert main(argv) == 2
        assert "--out = '': expected a folder name" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_the_example_table_says_diverged_where_the_bench_does():
    """examples/compare_controllers.py formats lengths with the bench's cells: 7.8e10 m reads 'diverged' in both,
    a 5.3 m excursion (below the 10 m rule) reads its digits in both."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("example_compare", BENCH.parent / "examples" / "compare_controllers.py")
    compare = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(compare)

    def row(name, cop_out_m):
        m = _metrics(fell=True, cop_out_m=cop_out_m)
        m["controller_step_us"] = {"median": 10.0}
        return {"controller": name, "metrics": m}

    table = compare.format_table([row("runaway", 7.801e10), row("edge", 5.326)]).splitlines()
    runaway = next(line for line in table if line.startswith("runaway")).split()
    edge = next(line for line in table if line.startswith("edge")).split()
    assert runaway[3] == cells.fmt_value(7.801e13, "mm") == "diverged"
    assert edge[3] == cells.fmt_value(5326.0, "mm") == "5326"
    assert table[-1].startswith("diverged: beyond 10 m")
    # the plot's cut: the series stops at the first sample the same rule calls diverged
    t, mm, gone = compare._until_diverged(np.array([0.0, 1.0, 2.0]), np.array([1.0, 20.0, np.inf]))
    assert gone == 1.0 and t.tolist() == [0.0] and mm.tolist() == [1000.0]


def test_soak_reports_the_span_it_ran_not_whole_minutes():
    """benchmarks/soak.py --minutes 0.5: one drift window of 30 s, printed as 30 s = 0.5 min, not '1 minutes'."""
    import importlib.util
    import sys

    sys.path.insert(0, str(BENCH))
    try:
        spec = importlib.util.spec_from_file_location("soak_script", BENCH / "soak.py")
        soak = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(soak)
    finally:
        sys.path.remove(str(BENCH))
    line = soak.drift_line([[1e-3, -2e-3]], 30.0)
    assert "1 window over 30 s = 0.5 min" in line and "minutes" not in line
    assert "largest 2.00e-03" in line  # the larger |mean| of the two axes
    assert "3 windows over 150 s = 2.5 min" in soak.drift_line([[0, 0]] * 3, 150.0)


def test_a_fall_is_drawn_unlike_any_estimate(monkeypatch):
    """No estimate is dotted; a fall is a thin solid line with an X at the top, and the legend names the X."""
    import matplotlib

    matplotlib.use("Agg")
    figs = _capture_figure(monkeypatch)
    recs = [_plot_record(f"c{k}", 10.0 if k % 2 else 3.0, lambda t, d: d + 0.1, fell=not k % 2) for k in range(5)]
    figures.plot_ude_overlay(recs, "s", Path("unused.png"))
    ax = figs[0].axes[0]
    estimates = [line for line in ax.get_lines() if line.get_label().startswith("c")]
    assert len(estimates) == 5 and all(line.get_linestyle() != ":" for line in estimates)
    falls = [line for line in ax.get_lines() if line.get_marker() == "X"]
    assert len(falls) == 3 and all(line.get_xdata()[0] == 3.0 for line in falls)  # c0, c2, c4 fell at 3 s
    assert not any(line.get_marker() == "X" for line in estimates)
    assert "X: where a run fell" in [t.get_text() for t in figs[0].legends[0].get_texts()]


def test_runs_that_all_end_early_set_the_time_axis(monkeypatch):
    """Every run fell by 0.43 s of a 10 s scenario: the time axis ends at 1.03 x 0.43 s, not at 10 s; a run
    that went the whole way keeps the scenario's 10 s."""
    import matplotlib

    matplotlib.use("Agg")
    figs = _capture_figure(monkeypatch)
    early = [_plot_record("a", 0.40, lambda t, d: d, fell=True), _plot_record("b", 0.43, lambda t, d: d, fell=True)]
    figures.plot_fri_overlay(early, "s", Path("unused.png"))
    figures.plot_ude_overlay(early + [_plot_record("c", 10.0, lambda t, d: d, fell=False)], "s", Path("unused.png"))
    assert figs[0].axes[0].get_xlim() == pytest.approx((0.0, 1.03 * 0.43))
    assert figs[1].axes[0].get_xlim() == pytest.approx((0.0, 10.0))


def test_a_demand_beyond_the_frame_is_marked_at_its_edge_with_its_value():
    """A CoP demand that runs 4.79 m off a 16 cm sole: an arrow ends on the frame's top edge, over the demand's
    x, labelled with the distance outside (4788 mm); a demand inside the frame draws nothing."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    ax = Figure().subplots()
    ax.set_xlim(-5, 13)
    ax.set_ylim(-7, 10)
    cop_cm = np.array([[0.0, 0.0], [0.1, 5.0], [0.2, 479.0]])
    assert figures.mark_demand_off_frame(ax, cop_cm, 4.788)
    note = ax.texts[-1]
    assert "4788 mm" in note.get_text()
    assert note.xy == pytest.approx((0.2, 10.0))  # the frame's point nearest the farthest demand
    ax2 = Figure().subplots()
    ax2.set_xlim(-5, 13)
    ax2.set_ylim(-7, 10)
    assert not figures.mark_demand_off_frame(ax2, cop_cm[:2], 0.0) and not ax2.texts


def test_capability_labels_sit_inside_their_own_bars(monkeypatch, tmp_path):
    """Five controllers on five shapes: every value label's drawn extent lies within its bar's width (so none
    covers a neighbouring bar) and reads the bar's ratio to 3 decimals."""
    import matplotlib

    matplotlib.use("Agg")
    figs = _capture_figure(monkeypatch)
    shapes, ctrls = ["sine", "cx", "cy", "cd", "px"], ["sfc", "sfc_ude", "preview_ude", "mpc_ude", "oracle_dcm"]
    sweeps = [{"sweep": sh, "robot": "nao", "controller": c, "ratio_to_bound": 0.5 + 0.1 * j, "bound_mps2": 1.5}
              for sh in shapes for j, c in enumerate(ctrls)]
    figures.plot_capability({"sweeps": sweeps, "robots": [], "controllers": []}, tmp_path / "c.png")
    fig = figs[0]
    ax = fig.axes[0]
    renderer = fig.canvas.get_renderer()
    bars = [p for p in ax.patches if abs(p.get_height() - 0.8) < 1e-12]  # mpc_ude's: 0.5 + 0.1 * 3
    labels = [t for t in ax.texts if t.get_text()]
    assert len(bars) == len(labels) == 5
    for text in labels:
        box = text.get_window_extent(renderer)
        bar = min(bars, key=lambda b: abs(b.get_window_extent(renderer).x0 + b.get_window_extent(renderer).width / 2
                                          - (box.x0 + box.x1) / 2)).get_window_extent(renderer)
        assert bar.x0 - 0.5 <= box.x0 and box.x1 <= bar.x1 + 0.5
        assert text.get_text() == "0.800"
