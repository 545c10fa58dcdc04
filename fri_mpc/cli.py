"""The ``fri-mpc`` command.

``fri-mpc run CONFIG [--set section.key=value ...] [--out DIR]`` runs one
closed loop and writes its results; ``fri-mpc config --explain`` lists every
configuration key; ``fri-mpc controllers`` lists the registered controllers.

A configuration that is refused exits with code 2 and one line naming the
key, the value and what was expected; nothing runs.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from . import __version__
from .errors import ConfigError, UnknownNameError

EXIT_CONFIG = 2


class Progress:
    """A one-line progress bar on stderr (silent when stderr is not a terminal)."""

    def __init__(self, label: str, enabled: bool | None = None, stream=None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.label = label
        self.t0 = time.perf_counter()

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        width = 30
        n = int(round(width * fraction))
        elapsed = time.perf_counter() - self.t0
        eta = elapsed * (1 - fraction) / fraction if fraction > 0 else float("nan")
        self.stream.write(f"\r{self.label} [{'#' * n}{'.' * (width - n)}] {100 * fraction:5.1f} %  eta {eta:5.1f} s ")
        if fraction >= 1.0:
            self.stream.write("\n")
        self.stream.flush()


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
    rows.append(("cop_outside_max_m", _fmt(s["cop_outside_max_m"]), ""))
    rows.append(("fell", f"{m['fell']}" + (f" at {m['fall_time_s']:.3f} s" if m["fell"] else ""), ""))
    rows.append(("controller_step_us median/p95", f"{_fmt(m['controller_step_us']['median'])} / {_fmt(m['controller_step_us']['p95'])}", ""))
    if "mpc" in m:
        mp = m["mpc"]
        rows.append(("mpc fallback/slack steps", f"{mp.get('fallback_steps')} / {mp.get('slack_steps')}", ""))
    w = [max(len(r[i]) for r in rows) for i in range(3)]
    lines = [f"{r[0]:<{w[0]}}  {r[1]:>{w[1]}}  {r[2]:>{w[2]}}" for r in rows]
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def cmd_run(args) -> int:
    from .build import build_run
    from .config import load_config, to_toml
    from .io import atomic_write_text, write_json, write_log_csv
    from .plots import plot_fri, plot_support, plot_ude

    cfg = load_config(args.config, args.set or [])
    run = build_run(cfg)
    out = Path(args.out) if args.out else Path("results") / cfg.name
    label = f"{cfg.name} [{run.controller_name}]"
    log, metrics = run.simulate(Progress(label, enabled=None if not args.quiet else False))
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "metrics.json", metrics)
    write_log_csv(out / "log.csv", log)
    atomic_write_text(out / "config.toml", to_toml(cfg))
    title = f"{cfg.name}: {run.controller_name}"
    plot_fri(log, out / "fig4_fri.png", title=f"{title}: FRI trajectory tracking (grey: transient, not in metrics)")
    plot_ude(log, out / "fig5_ude.png", title=f"{title}: disturbance and its estimate")
    plot_support(log, run.support, out / "support.png", title=f"{title}: demanded CoP and the support polygon")
    print(f"{label}: {metrics['simulated_time_s']:.2f} s simulated")
    print(metrics_table(metrics))
    print(f"results in {out}/ (metrics.json, log.csv, config.toml, fig4_fri.png, fig5_ude.png, support.png)")
    return 0


def cmd_config(args) -> int:
    from .build import build_run
    from .config import explain, load_config, to_toml

    if args.explain or not args.config:
        print(explain())
        return 0
    cfg = load_config(args.config, args.set or [])
    build_run(cfg)
    print(to_toml(cfg))
    return 0


def cmd_ude_response(args) -> int:
    from .io import write_json
    from .ude_response import DEFAULT_FILTERS, plot_sweep, sweep

    import ude

    filters = [f.strip() for f in args.filters.split(",")] if args.filters else list(DEFAULT_FILTERS)
    for f in filters:
        if f not in ude.FILTERS:
            raise UnknownNameError("--filters", f, sorted(ude.FILTERS))
    if not (args.corner > 0 and args.corner < 1e4):
        raise ConfigError("--corner", args.corner, "a corner frequency in (0, 1e4) rad/s")
    out = Path(args.out)
    result = sweep(filters, corner_radps=args.corner, progress=Progress("ude-response", enabled=None))
    write_json(out / "ude_response.json", result.as_dict())
    plot_sweep(result, out / "ude_response.png")
    header = "om [rad/s] | " + " | ".join(f"{f} analytic / simulated" for f in filters)
    print(header)
    for i, w in enumerate(result.omegas_radps):
        cells = [f"{result.analytic[f][i]:.4g} / {result.simulated[f][i]:.4g}" for f in filters]
        print(f"{w:10.3g} | " + " | ".join(cells))
    print(f"written {out}/ude_response.png and ude_response.json")
    return 0


def cmd_controllers(args) -> int:
    from .controllers import CONTROLLERS

    for name, entry in sorted(CONTROLLERS.items()):
        print(f"{name:<14} {'UDE ' if entry.uses_estimator else '    '} {entry.summary}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fri-mpc", description="Robust FRI tracking for humanoid balance on the LIPM.")
    p.add_argument("--version", action="version", version=f"fri-mpc {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one closed loop from a TOML configuration")
    r.add_argument("config", help="TOML configuration file (see configs/)")
    r.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE", help="override a key (repeatable)")
    r.add_argument("--out", metavar="DIR", help="output folder (default results/<config name>/)")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("config", help="validate a configuration, or list every key with --explain")
    c.add_argument("config", nargs="?", help="TOML configuration to validate and print in full")
    c.add_argument("--set", action="append", metavar="SECTION.KEY=VALUE")
    c.add_argument("--explain", action="store_true", help="list every key: default, unit, range, meaning")
    c.set_defaults(func=cmd_config)

    u = sub.add_parser("ude-response", help="estimation-error frequency response of the UDE filters")
    u.add_argument("--filters", help="comma-separated filter names (default: all)")
    u.add_argument("--corner", type=float, default=20.0, help="common corner frequency 1/tau = wf in rad/s")
    u.add_argument("--out", default="results/ude_response", help="output folder")
    u.set_defaults(func=cmd_ude_response)

    from .bench import add_parser as add_bench_parser

    add_bench_parser(sub)
    from .campaign.cli import add_parser as add_campaign_parser
    add_campaign_parser(sub)

    k = sub.add_parser("controllers", help="list the registered controllers")
    k.set_defaults(func=cmd_controllers)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ConfigError, UnknownNameError) as exc:
        print(f"fri-mpc: configuration refused: {exc}", file=sys.stderr)
        return EXIT_CONFIG
    except KeyboardInterrupt:
        print("fri-mpc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
