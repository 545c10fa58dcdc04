"""fri-mpc run: the files it writes and what is in them."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from fri_mpc.cli import main

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

AXIS_KEYS = {"fri_error_rms_m", "fri_error_max_m", "com_error_rms_m", "com_error_max_m", "ude_error_rms_mps2", "ude_error_max_mps2"}


def test_run_writes_every_output(tmp_path, capsys):
    """A short paper run writes metrics.json, log.csv, config.toml and the three figures."""
    rc = main(["run", str(CONFIGS / "paper.toml"), "--set", "simulation.duration_s=1.0", "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {"metrics.json", "log.csv", "config.toml", "fig4_fri.png", "fig5_ude.png", "support.png"} <= names
    for png in ("fig4_fri.png", "fig5_ude.png", "support.png"):
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    out = capsys.readouterr().out
    assert "fri_error_rms_m" in out


def test_metrics_json_has_the_documented_keys(tmp_path):
    """metrics.json carries every key of the contract, with values from the run."""
    main(["run", str(CONFIGS / "paper.toml"), "--set", "simulation.duration_s=1.0", "--out", str(tmp_path), "--quiet"])
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["controller"] == "sfc_ude" and m["config"] == "paper.toml"
    assert m["window_s"] == [0.5, 1.0]
    for axis in "xy":
        assert set(m["axes"][axis]) >= AXIS_KEYS
        assert all(isinstance(m["axes"][axis][k], float) for k in AXIS_KEYS)
    assert set(m["support"]) >= {"cop_outside_fraction", "cop_outside_time_s", "cop_outside_max_m"}
    assert m["fell"] is False and m["fall_time_s"] is None
    assert set(m["controller_step_us"]) >= {"median", "p95", "max"}


def test_sfc_has_null_estimation_errors(tmp_path):
    """Without an estimator the UDE error keys are null, not zero."""
    main(["run", str(CONFIGS / "paper.toml"), "--set", "controller.name=sfc", "--set", "simulation.duration_s=0.6", "--out", str(tmp_path), "--quiet"])
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["controller"] == "sfc"
    assert m["axes"]["x"]["ude_error_rms_mps2"] is None and m["axes"]["y"]["ude_error_max_mps2"] is None


def test_log_csv_has_one_row_per_control_step(tmp_path):
    """log.csv: a header with units and one row per control step (0.2 s at 1 ms: 201 rows)."""
    main(["run", str(CONFIGS / "paper.toml"), "--set", "simulation.duration_s=0.2", "--set", "simulation.transient_s=0.1", "--out", str(tmp_path), "--quiet"])
    with (tmp_path / "log.csv").open() as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    assert "time_s" in header and "fri_eq9_x_m" in header and "disturbance_estimate_y_mps2" in header
    assert len(rows) - 1 == 201
    t_col = header.index("time_s")
    assert float(rows[-1][t_col]) == 0.2


# ---------------------------------------------------------------------------
# refusals: exit code 2, one line, before any work
# ---------------------------------------------------------------------------

import pytest  # noqa: E402


def _no_work(monkeypatch):
    """Make any simulation or sweep fail the test: a refusal must come before them."""
    import fri_mpc.build
    import fri_mpc.ude_response

    monkeypatch.setattr(fri_mpc.build.Run, "simulate", lambda *a, **k: pytest.fail("a run started"))
    monkeypatch.setattr(fri_mpc.ude_response, "sweep", lambda *a, **k: pytest.fail("the sweep started"))


def _refused(capsys, argv) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    return err[0]


@pytest.mark.parametrize("command", [
    ["run", str(CONFIGS / "paper.toml")],
    ["ude-response", "--filters", "first_order"],
    ["bench", "--scenarios", "paper_unbounded", "--controllers", "sfc", "--no-capability", "--no-ude-sweep"],
])
def test_an_output_path_that_is_a_file_is_refused_before_any_work(tmp_path, capsys, monkeypatch, command):
    """--out naming an existing file, or a folder below one: exit 2, one line naming --out; nothing ran."""
    _no_work(monkeypatch)
    f = tmp_path / "a_file"
    f.write_text("x")
    line = _refused(capsys, [*command, "--out", str(f)])
    assert "--out" in line and "a_file" in line and "not an existing file" in line
    line = _refused(capsys, [*command, "--out", str(f / "sub")])
    assert "--out" in line and "can be created" in line
    assert f.read_text() == "x"  # untouched


def _exit_code(argv) -> int:
    """main's exit code, whether returned or raised by argparse (SystemExit)."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize("argv, words", [
    # an empty file: valid TOML, but no section to run (a failed write, most often); the defaults are `config` alone
    (["run", "{empty}"], ["config", "empty.toml", "at least one [section]"]),
    (["config", "{empty}"], ["config", "empty.toml", "at least one [section]"]),
    # argparse's own refusals (a wrong type, an unknown argument): one line, not the usage block above the error
    (["bench", "--jobs", "x"], ["--jobs", "'x'", "invalid int value"]),
    (["ude-response", "--corner", "x"], ["--corner", "'x'", "invalid float value"]),
    (["controllers", "extra"], ["unrecognized arguments", "extra"]),
    (["no_such_command"], ["invalid choice", "no_such_command"]),
    # paths the system refuses outright, and a folder where a file is expected
    (["run", "paper", "--out", "/proc/no/such/dir"], ["--out", "/proc/no/such/dir", "a folder that can be created"]),
    (["campaign", "{folder}"], ["campaign", "dir.toml", "not a directory"]),
    # a name longer than the file system allows (255 bytes): Path.exists() raises OSError there, not False
    (["run", "{long}.toml"], ["config", "aaaa", "File name too long"]),
    (["campaign", "{long}.toml"], ["campaign", "aaaa", "File name too long"]),
    (["run", "paper", "--out", "{long}"], ["--out", "aaaa", "File name too long"]),
    (["bench", "--scenario-dir", "{long}"], ["--scenario-dir", "aaaa", "File name too long"]),
    (["run", "g1_stand", "--set", "humanoid.urdf={long}.urdf"], ["humanoid.urdf", "aaaa", "File name too long"]),
])
def test_bad_files_and_argument_types_are_refused_in_one_line(tmp_path, capsys, monkeypatch, argv, words):
    """Exit 2 and one line naming the option or file, the value and what was expected; nothing ran."""
    _no_work(monkeypatch)
    (tmp_path / "empty.toml").write_text("")
    (tmp_path / "dir.toml").mkdir()
    subs = {"empty": tmp_path / "empty.toml", "folder": tmp_path / "dir.toml", "long": tmp_path / ("a" * 300)}
    assert _exit_code([a.format(**subs) for a in argv]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0] and "usage:" not in err[0], err
    assert all(w in err[0] for w in words), err[0]


def test_config_set_without_a_file_is_validated_against_the_defaults(capsys):
    """`config --set` alone: a bad value or a misspelt key exits 2 naming it; a good one prints the full config."""
    assert "plant.mass_kg" in _refused(capsys, ["config", "--set", "plant.mass_kg=1e9"])
    assert "plant.mas_kg" in _refused(capsys, ["config", "--set", "plant.mas_kg=1"])
    assert main(["config", "--set", "plant.mass_kg=10"]) == 0
    out = capsys.readouterr().out
    assert "mass_kg = 10.0" in out and "[simulation]" in out


def test_any_bad_input_error_of_fri_mpc_is_one_line(capsys, monkeypatch):
    """A ParameterError (a ValueError of fri_mpc, not a ConfigError) raised by a command: exit 2 and its message."""
    import fri_mpc.config
    from fri_mpc.errors import ParameterError

    def refuse(*a, **k):
        raise ParameterError("plant.com_height_m", -1.0, "a number > 0 [m]")

    monkeypatch.setattr(fri_mpc.config, "load_config", refuse)
    line = _refused(capsys, ["run", str(CONFIGS / "paper.toml")])
    assert line == "fri-mpc: configuration refused: plant.com_height_m = -1.0: expected a number > 0 [m]"


def test_run_shows_progress_as_plain_lines_off_a_terminal(tmp_path, capsys):
    """stderr is not a terminal under pytest: the run's progress arrives as plain lines ending at 100 %."""
    assert main(["run", str(CONFIGS / "paper.toml"), "--set", "simulation.duration_s=0.3",
                 "--set", "simulation.transient_s=0.1", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err
    assert "100 %" in err.splitlines()[-1] and "nan" not in err


def test_ude_response_table_columns_align():
    """Every row of the printed table has the same width, and each column's cells end at the same place."""
    import numpy as np

    from fri_mpc.ude_response import SweepResult, sweep_table

    om = np.array([0.1, 1.0, 50.0])
    # values of very different widths (2.5e-05 next to 0.928): the case that misaligned
    res = SweepResult(om, {"first_order": np.array([0.005, 0.05, 0.928]), "double_zero_error": np.array([2.5e-5, 0.0025, 0.86])},
                      {"first_order": np.array([0.005, 0.0499, 0.929]), "double_zero_error": np.array([3.01e-5, 0.0025, 0.862])}, 20.0)
    table = sweep_table(res).splitlines()
    assert len(table) == 2 + len(om)
    assert len({len(row) for row in table}) == 1   # right-justified columns: equal widths
    ends = lambda row: [i for i in range(1, len(row) + 1) if row[i - 1] != " " and (i == len(row) or row[i] == " ")]  # noqa: E731
    assert len({tuple(ends(row)) for row in table[2:]}) == 1  # column ends coincide on every data row
    assert len(ends(table[2])) == 5  # om + 2 filters x (closed form, simulated)


def test_a_fall_before_the_error_window_is_explained():
    """Fell at 0.414 s with the window opening at 0.5 s: the note names both; a later fall gets no note."""
    from fri_mpc.cli import fall_note

    note = fall_note({"fell": True, "fall_time_s": 0.414, "window_s": [0.5, 0.414]})
    assert "0.414 s" in note and "transient_s = 0.5 s" in note
    assert fall_note({"fell": True, "fall_time_s": 4.4, "window_s": [0.5, 4.4]}) is None
    assert fall_note({"fell": False, "fall_time_s": None, "window_s": [0.5, 10.0]}) is None


def _mpc_metrics(**mpc):
    """The smallest metrics record the summary table reads, with an ``mpc`` section of ``mpc``."""
    axis = dict.fromkeys(("fri_error_rms_m", "fri_error_max_m", "com_error_rms_m", "ude_error_rms_mps2",
                          "ude_error_max_mps2"), 0.0)
    base = {"fallback_steps": 0, "slack_steps": 0, "deadline_misses": 0, "deadline_overruns": 0,
            "deadline_enforced": False, "deadline_s": 1e-3}
    return {"axes": {"x": axis, "y": axis}, "support": {"cop_outside_fraction": 0.0, "cop_outside_max_m": 0.0},
            "fell": False, "fall_time_s": None, "window_s": [0.5, 1.0],
            "controller_step_us": {"median": 1.0, "p95": 2.0}, "mpc": {**base, **mpc}}


def test_late_solves_give_one_warning_line_only_when_the_deadline_is_not_enforced():
    """Overruns without the deadline: one line naming the count and the option; none without overruns or when enforced."""
    from fri_mpc.cli import deadline_note, metrics_table

    note = deadline_note(_mpc_metrics(deadline_overruns=512))
    assert "\n" not in note and "512" in note and "controller.enforce_deadline = true" in note and "--realtime" in note
    assert deadline_note(_mpc_metrics(deadline_overruns=0)) is None
    assert deadline_note(_mpc_metrics(deadline_enforced=True, deadline_overruns=0, deadline_misses=7)) is None
    assert deadline_note({"fell": False}) is None  # no MPC: nothing to say
    # enforced, the misses are a row of the table (their effect, a fall, is the row "fell"); not enforced, no row
    assert "mpc deadline misses" in metrics_table(_mpc_metrics(deadline_enforced=True, deadline_misses=7))
    assert "deadline" not in metrics_table(_mpc_metrics(deadline_overruns=512))


def test_realtime_enforces_the_deadline_and_the_default_does_not(tmp_path):
    """``--realtime`` sets controller.enforce_deadline (even over a --set false); without it every solve finishes."""
    args = ["run", str(CONFIGS / "paper_mpc.toml"), "--set", "simulation.duration_s=0.6", "--quiet"]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    assert main(args + ["--set", "controller.enforce_deadline=false", "--realtime", "--out", str(tmp_path / "b")]) == 0
    plain = json.loads((tmp_path / "a" / "metrics.json").read_text())["mpc"]
    realtime = json.loads((tmp_path / "b" / "metrics.json").read_text())["mpc"]
    assert plain["deadline_enforced"] is False and plain["deadline_misses"] == 0
    assert realtime["deadline_enforced"] is True and realtime["deadline_overruns"] == 0  # misses are counted instead


@pytest.mark.parametrize("script, argv, words", [
    ("soak.py", ["--controller", "nope"], ["controller.name", "'nope'", "one of"]),
    ("soak.py", ["--minutes", "-1"], ["--minutes", "-1.0", "[0.1, 60]"]),
    ("campaign_throughput.py", ["--rounds", "0"], ["--rounds", "0", "[1, 100]"]),
    ("mpc_step.py", ["--backends", "nope"], ["--backends", "'nope'", "installed backend"]),
    ("mpc_step.py", ["--case-steps", "-3"], ["--case-steps", "-3", "an integer"]),
    ("mujoco_speed.py", ["--repeats", "0"], ["--repeats", "0", "[1, 100]"]),
    ("sim_speed.py", ["--json", "{folder}"], ["--json", "a file name"]),
    ("peers.py", ["--json", "{folder}/no/such/y.json", "--steps", "1"], ["--json", "y.json", "can be created"]),
    ("soak.py", ["--minutes", "x"], ["--minutes", "'x'", "invalid float value"]),
    ("humanoid_step_push.py", ["--tol", "-1"], ["--tol", "-1.0", "a force in N"]),
    ("humanoid_walk_push.py", ["--duration", "4"], ["--duration", "4.0", "the push's end at 5 s"]),
    ("humanoid_walk.py", ["--configs", "nosuch.toml"], ["--configs", "'nosuch.toml'", "packaged configuration"]),
    ("humanoid_walk.py", ["--controllers", "nope"], ["controller.name", "'nope'", "one of"]),
])
def test_benchmark_scripts_refuse_bad_arguments_in_one_line(tmp_path, script, argv, words):
    """Each repository script refuses a bad value, name or --json path at once: exit 2, one line, no traceback."""
    import subprocess
    import sys

    bench = Path(__file__).resolve().parents[1] / "benchmarks"
    blocker = tmp_path / "no"
    blocker.write_text("a file where a folder would have to be")  # so {folder}/no/such/ cannot be created
    args = [a.format(folder=tmp_path) for a in argv]
    proc = subprocess.run([sys.executable, str(bench / script), *args], capture_output=True, text=True, timeout=120)
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert all(w in err[0] for w in words), err[0]
