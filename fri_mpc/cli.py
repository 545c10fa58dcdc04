"""The ``fri-mpc`` command.

``fri-mpc run CONFIG [--set section.key=value ...] [--out DIR] [--realtime] [--video]``
runs one closed loop and writes its results (``--realtime``: the MPC's
deadline enforced, as on a robot; ``--video``: also ``run.mp4``);
``fri-mpc config --explain`` lists every configuration key;
``fri-mpc controllers`` lists the registered controllers.

A configuration that is refused exits with code 2 and one line naming the
key, the value and what was expected; nothing runs.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from pathlib import Path
from typing import Sequence

from . import __version__
from .arguments import OneLineParser
from .bench import add_parser as add_bench_parser
from .errors import ConfigError, FriMpcError, UnknownNameError
from .io import prepare_output_dir
from .progress import fraction_callback

EXIT_CONFIG = 2


def _has_display() -> bool:
    """Whether a window could be opened (always on Windows and macOS; X11 or Wayland elsewhere)."""
    if sys.platform.startswith(("win", "darwin")):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def choose_matplotlib_backend() -> None:
    """The command only writes PNG files: without a display, matplotlib's Agg (no window toolkit).

    Chosen through ``MPLBACKEND``, the variable matplotlib reads when it is
    imported, so this imports nothing. A backend the user chose is kept, and
    so is any matplotlib a program embedding :func:`main` has already
    imported and configured (a notebook's inline backend): writing PNG files
    works under every backend.
    """
    if os.environ.get("MPLBACKEND") or _has_display() or "matplotlib" in sys.modules:
        return
    os.environ["MPLBACKEND"] = "Agg"


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and v != v):
        return "-"  # no estimator, or no sample in the error window (a fall before transient_s)
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def metrics_table(m: dict) -> str:
    """A short plain-text table of a metrics record."""
    rows = [("metric", "x", "y")]
    for key in ("fri_error_rms_m", "fri_error_max_m", "com_error_rms_m", "ude_error_rms_mps2", "ude_error_max_mps2"):
        rows.append((key, _fmt(m["axes"]["x"][key]), _fmt(m["axes"]["y"][key])))
    s = m["support"]
    rows.append(("cop_outside_fraction", _fmt(s["cop_outside_fraction"]), ""))
    # below the 1e-9 m at which the CoP counts as outside, a distance is round-off (9.9e-13 m), not a number
    out_m = s["cop_outside_max_m"]
    rows.append(("cop_outside_max_m", "< 1e-09" if out_m is not None and 0 < out_m < 1e-9 else _fmt(out_m), ""))
    rows.append(("fell", f"{m['fell']}" + (f" at {m['fall_time_s']:.3f} s" if m["fell"] else ""), ""))
    rows.append(("controller_step_us median/p95", f"{_fmt(m['controller_step_us']['median'])} / {_fmt(m['controller_step_us']['p95'])}", ""))
    if "mpc" in m:
        mp = m["mpc"]
        rows.append(("mpc fallback/slack steps", f"{mp.get('fallback_steps')} / {mp.get('slack_steps')}", ""))
        if mp.get("deadline_enforced"):
            # the robot's timing: a late solve was abandoned and the previous plan applied (a fallback step)
            rows.append(("mpc deadline misses", f"{mp.get('deadline_misses')}", ""))
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = [f"{r[0]:<{w[0]}}  {r[1]:>{w[1]}}  {r[2]:>{w[2]}}" for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def deadline_note(m: dict) -> str | None:
    """One warning line when solves finished after the deadline that a robot would have enforced (none: ``None``).

    Only without the deadline enforced (the default): the run is then the
    configuration's own result, and the line says how many of its solves a
    robot would have abandoned and which option makes the run do so.
    """
    mp = m.get("mpc")
    if not mp or mp.get("deadline_enforced") or not mp.get("deadline_overruns"):
        return None
    return (f"warning: {mp['deadline_overruns']} MPC solves finished after the {1e3 * mp['deadline_s']:g} ms deadline "
            f"(mpc.deadline_overruns); a robot would have abandoned them: controller.enforce_deadline = true "
            f"(fri-mpc run --realtime) runs with the deadline enforced")


def fall_note(m: dict) -> str | None:
    """One line that says why the tracking metrics are empty, when a fall came before the error window."""
    transient_s = m["window_s"][0]
    if m["fell"] and m["fall_time_s"] is not None and m["fall_time_s"] < transient_s:
        return (f"note: the run fell at {m['fall_time_s']:.3f} s, before the error window opens at "
                f"simulation.transient_s = {transient_s:g} s, so no tracking or estimation metric has a sample ('-')")
    return None


def walking_note(m: dict) -> str | None:
    """One line of a walk on a legged plant: steps landed, the largest landing error and stance slip, early and
    late landings (``metrics.json``'s ``walking``)."""
    w = m.get("walking")
    if not w:
        return None
    return (f"walking: {w['steps_landed']}/{w['steps_planned']} steps landed, landing error max "
            f"{1e3 * w['landing_error_max_m']:.2f} mm, stance slip max {1e3 * w['slip_max_m']:.2f} mm, "
            f"{w['early_landings']} early and {w['late_landings']} late landings")


def cmd_run(args) -> int:
    from .build import build_run
    from .config import load_config
    from .results import RUN_FILES, VIDEO_FILE, write_run

    # --realtime comes after every --set, so it wins over a --set controller.enforce_deadline=false
    cfg = load_config(args.config, (args.set or []) + (["controller.enforce_deadline=true"] if args.realtime else []))
    if args.video:
        from .render import prepare_gl

        prepare_gl("--video")  # before build_run imports MuJoCo
    run = build_run(cfg)
    if args.video:
        from .render import prepare_video

        prepare_video(run.plant, name="--video")  # refused before the run, else the plant records
    out = prepare_output_dir(args.out if args.out is not None else Path("results") / cfg.name, "--out")
    label = f"{cfg.name} [{run.controller_name}]"
    log, metrics = run.simulate(fraction_callback(label, enabled=False if args.quiet else None))
    write_run(out, cfg, run, log, metrics, video=args.video, quiet=args.quiet)
    print(f"{label}: {metrics['simulated_time_s']:.2f} s simulated")
    print(metrics_table(metrics))
    for note in (walking_note(metrics), deadline_note(metrics), fall_note(metrics)):
        if note:
            print(note)
    print(f"results in {out}/ ({', '.join(RUN_FILES + ((VIDEO_FILE,) if args.video else ()))})")
    return 0


def cmd_config(args) -> int:
    """``config [FILE] [--set ...] [--explain]``.

    With a file, or with ``--set`` alone (applied to the defaults), the
    configuration is validated and built (every refusal exits 2) and printed in
    full; with ``--explain`` every key is listed instead, after the same
    validation of whatever file and overrides were given. Neither: ``--explain``.
    """
    from .build import build_run
    from .config import explain, load_config, to_toml, validate

    overrides = args.set or []
    if not args.config and not overrides:
        print(explain())
        return 0
    cfg = load_config(args.config, overrides) if args.config else validate({}, overrides, source="<defaults>")
    build_run(cfg)
    print(explain() if args.explain else to_toml(cfg))
    return 0


def cmd_ude_response(args) -> int:
    import ude

    from .io import write_json
    from .ude_response import DEFAULT_FILTERS, plot_sweep, sweep, sweep_table

    filters = [f.strip() for f in args.filters.split(",")] if args.filters else list(DEFAULT_FILTERS)
    for f in filters:
        if f not in ude.FILTERS:
            raise UnknownNameError("--filters", f, sorted(ude.FILTERS))
    if not (args.corner > 0 and args.corner < 1e4):
        raise ConfigError("--corner", args.corner, "a corner frequency in (0, 1e4) rad/s")
    out = prepare_output_dir(args.out, "--out")
    result = sweep(filters, corner_radps=args.corner,
                   progress=fraction_callback("ude-response", enabled=False if args.quiet else None))
    write_json(out / "ude_response.json", result.as_dict())
    plot_sweep(result, out / "ude_response.png")
    print(f"estimation error amplitude |d - dhat| / A for d = A sin(om t), filters at corner {args.corner:g} rad/s")
    print(sweep_table(result))
    print(f"written {out}/ude_response.png and ude_response.json")
    return 0


def cmd_controllers(args) -> int:
    from .controllers import CONTROLLERS

    for name, entry in sorted(CONTROLLERS.items()):
        note = "" if entry.in_benchmark else " (not in the bench matrix by default)"
        print(f"{name:<14} {'UDE ' if entry.uses_estimator else '    '} {entry.summary}{note}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="fri-mpc", description="Robust FRI tracking for humanoid balance on the LIPM.")
    p.add_argument("--version", action="version", version=f"fri-mpc {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one closed loop from a TOML configuration")
    r.add_argument("config", help="TOML configuration file (see configs/)")
    r.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", help="override a key (repeatable)")
    r.add_argument("--out", metavar="DIR", help="output folder (default results/<config name>/)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.add_argument("--realtime", action="store_true",
                   help="enforce the MPC's deadline as a robot must (controller.enforce_deadline = true): a late "
                        "solve is abandoned, so the result depends on the machine's load")
    r.add_argument("--video", action="store_true",
                   help="also write run.mp4, the run drawn offscreen by MuJoCo (a MuJoCo plant.engine; needs OpenGL, "
                        "MUJOCO_GL=egl headless)")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("config", help="validate a configuration and print it in full, or list every key with --explain",
                       description="Validate a configuration (a file, or the defaults with --set overrides) and "
                                   "print it in full; every refusal exits 2 with one line. Without a file and "
                                   "without --set: the same as --explain.")
    c.add_argument("config", nargs="?", help="TOML configuration to validate (default: the built-in defaults)")
    c.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE",
                   help="override a key (repeatable); without a file, applied to the defaults and validated alike")
    c.add_argument("--explain", action="store_true",
                   help="list every key: default, unit, range, meaning (after validating any file and --set)")
    c.set_defaults(func=cmd_config)

    u = sub.add_parser("ude-response", help="estimation-error frequency response of the UDE filters")
    u.add_argument("--filters", help="comma-separated filter names (default: all)")
    u.add_argument("--corner", type=float, default=20.0, help="common corner frequency 1/tau = wf in rad/s")
    u.add_argument("--out", default="results/ude_response", help="output folder")
    u.add_argument("--quiet", action="store_true", help="no progress bar or lines")
    u.set_defaults(func=cmd_ude_response)

    add_bench_parser(sub)
    from .campaign.cli import add_parser as add_campaign_parser
    add_campaign_parser(sub)

    k = sub.add_parser("controllers", help="list the registered controllers")
    k.set_defaults(func=cmd_controllers)
    return p


def refusal_line(exc: ValueError) -> str:
    """The one line printed for a refused input: an option (``--out``) or a configuration key."""
    name = str(getattr(exc, "name", ""))
    what = "option" if name.startswith("--") else "configuration"
    return f"fri-mpc: {what} refused: {' '.join(str(exc).split())}"


def _catch_sigint() -> object | None:
    """Make SIGINT raise KeyboardInterrupt even when the command started with it ignored; the old handler.

    A command started in the background of a script (``fri-mpc bench &``) inherits
    SIGINT ignored, and Python then never raises KeyboardInterrupt: ``kill -INT``
    (or Ctrl-C reaching the script's process group) left the bench running
    until SIGTERM. Every command's interrupt path (records kept, one line, exit
    130) needs the default handler; the pool workers ignore SIGINT themselves.
    Returns the handler replaced (None when nothing was changed).
    """
    if threading.current_thread() is not threading.main_thread():
        return None
    if signal.getsignal(signal.SIGINT) is not signal.SIG_IGN:
        return None
    return signal.signal(signal.SIGINT, signal.default_int_handler)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    choose_matplotlib_backend()
    replaced = _catch_sigint()
    try:
        return args.func(args)
    except ValueError as exc:
        # every bad-input error of fri_mpc (ConfigError, ParameterError, ...) subclasses both
        if not isinstance(exc, FriMpcError):
            raise
        print(refusal_line(exc), file=sys.stderr)
        return EXIT_CONFIG
    except KeyboardInterrupt:
        print("fri-mpc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (``fri-mpc campaign ... | head``): stop quietly
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115  (so the interpreter's final flush cannot fail)
        except OSError:
            pass
        return 141
    finally:
        if replaced is not None:
            signal.signal(signal.SIGINT, replaced)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
