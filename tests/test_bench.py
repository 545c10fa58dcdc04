"""The benchmark suite: matrix, records, report, capability sweep."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from fri_mpc.bench import BenchOptions, run_bench
from fri_mpc.bench.capability import bisect_capability, closed_form_bound_mps2, model_and_sole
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
    for p in scen.glob("*.toml"):  # long enough that the interrupt lands mid-matrix
        p.write_text(p.read_text().replace("duration_s = 1.0", "duration_s = 6.0"))
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fri_mpc.cli", "bench", "--scenario-dir", str(scen), "--out", str(out),
         "--controllers", "sfc,sfc_ude", "--jobs", str(jobs), "--quiet"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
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
