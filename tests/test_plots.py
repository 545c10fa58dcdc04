"""fri_mpc.plots: no matplotlib on import, no backend switch, error axes scaled to the error window."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from fri_mpc.plots import error_limit


def _python(code: str) -> str:
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def test_importing_the_plotting_modules_does_not_import_matplotlib():
    """fri_mpc.plots, the bench report and ude_response import matplotlib only when a figure is drawn."""
    out = _python("import sys, fri_mpc.plots, fri_mpc.bench.report, fri_mpc.bench.figures, fri_mpc.bench, fri_mpc.ude_response; "
                  "print('matplotlib' in sys.modules)")
    assert out == "False"


def test_drawing_keeps_the_backend_the_program_chose(tmp_path):
    """A program that picked the svg backend still has it after fri_mpc draws a figure (plots never call use())."""
    png = tmp_path / "f.png"
    out = _python(
        "import matplotlib; matplotlib.use('svg')\n"
        "from fri_mpc.build import build_run\n"
        "from fri_mpc.config import validate\n"
        "from fri_mpc.plots import plot_fri\n"
        "run = build_run(validate({}, ['simulation.duration_s=0.3', 'simulation.transient_s=0.1']))\n"
        "log, _ = run.simulate()\n"
        f"plot_fri(log, {str(png)!r})\n"
        "print(matplotlib.get_backend())"
    )
    assert out == "svg"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"  # savefig(format='png') does not need the Agg backend


def test_cli_picks_agg_without_a_display():
    """fri-mpc's main() sets MPLBACKEND=Agg when there is no display and the user chose none."""
    out = _python(
        "import os, sys\n"
        "os.environ.pop('DISPLAY', None); os.environ.pop('WAYLAND_DISPLAY', None); os.environ.pop('MPLBACKEND', None)\n"
        "from fri_mpc.cli import main\n"
        "main(['controllers'])\n"
        "print('matplotlib' in sys.modules, os.environ.get('MPLBACKEND'))"
    ).splitlines()[-1]
    # chosen through the variable matplotlib reads on import, without importing it for a command that draws nothing
    assert out == "False Agg"


def test_error_limit_ignores_the_transient():
    """An error of 10 before start_s and at most 0.2 after it: the axis half-height is 1.5 x 0.2 = 0.3."""
    t = np.linspace(0.0, 2.0, 201)
    err = np.where(t < 0.5, 10.0, 0.2 * np.sin(2 * np.pi * t))
    assert error_limit(t, err, 0.5) == pytest.approx(1.5 * np.max(np.abs(err[t >= 0.5])))
    assert error_limit(t, err, 0.5) < 0.31


def test_error_limit_without_a_window_sample_leaves_autoscale():
    """No finite non-zero sample after start_s (a fall before it, or a zero error): None."""
    t = np.linspace(0.0, 1.0, 11)
    assert error_limit(t, np.ones_like(t), 2.0) is None
    assert error_limit(t, np.zeros_like(t), 0.0) is None
    assert error_limit(t, np.full_like(t, np.nan), 0.0) is None


def test_signal_limits_let_the_start_up_spike_leave_the_frame():
    """Fig. 4: a ramp from 0 to 2.8 cm with a -6.6 cm spike before the 0.5 s transient ends: the limits are the
    ramp's, padded by 8 % of its 2.8 cm span, and the spike is marked at the lower edge with its value."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from fri_mpc.plots import mark_off_scale, signal_limits

    t = np.linspace(0.0, 10.0, 1001)
    ramp = 0.28 * t
    actual = np.where(t < 0.05, -6.6, ramp)
    lo, hi = signal_limits(t, ramp, actual, 0.5)
    assert (lo, hi) == pytest.approx((-0.08 * 2.8, 2.8 + 0.08 * 2.8))
    ax = Figure().subplots()
    ax.set_ylim(lo, hi)
    assert mark_off_scale(ax, t, actual, (lo, hi), "cm", "C0") == 1
    assert ax.texts[0].get_text() == "-6.6 cm, off scale"
    assert signal_limits(t, np.full_like(t, np.nan), np.full_like(t, np.nan), 0.5) is None
