"""``fri-mpc campaign FILE [--engine local|dask] [--scheduler ADDRESS] [--workers N] ...``.

Refusals (a bad campaign file, an output folder that cannot be written, a
scheduler that does not answer) raise :class:`~fri_mpc.errors.ConfigError`,
which the main command turns into exit code 2 and one line.
"""

from __future__ import annotations

import sys

from ..errors import ConfigError


def add_parser(sub) -> None:
    """Add the ``campaign`` subcommand to ``fri-mpc``'s subparsers."""
    from .engines import DEFAULT_CONNECT_TIMEOUT_S, ENGINES

    p = sub.add_parser("campaign", help="randomised robustness campaign: survival statistics with intervals")
    p.add_argument("file", help="campaign TOML file (see configs/campaign_push.toml)")
    p.add_argument("--engine", choices=ENGINES, default="local", help="local process pool (default) or Dask")
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler (tcp://host:8786 or tls://host:8786)")
    p.add_argument("--workers", type=int, default=2, metavar="N", help="worker processes of the local pool or LocalCluster (default 2)")
    p.add_argument("--samples", type=int, metavar="N", help="override [campaign] samples")
    p.add_argument("--controllers", metavar="A,B,...", help="override [campaign] controllers")
    p.add_argument("--out", metavar="DIR", help="output folder (default results/campaign/<file stem>/)")
    p.add_argument("--resume", action="store_true", help="read DIR/tasks.jsonl and run only the missing tasks")
    p.add_argument("--dashboard", action="store_true", help="Dask LocalCluster: serve its dashboard on 127.0.0.1")
    p.add_argument("--tls-ca-file", metavar="PEM", help="CA certificate of a TLS scheduler")
    p.add_argument("--tls-cert", metavar="PEM", help="client certificate for a TLS scheduler")
    p.add_argument("--tls-key", metavar="PEM", help="client private key for a TLS scheduler")
    p.add_argument("--connect-timeout", type=float, default=DEFAULT_CONNECT_TIMEOUT_S, metavar="S",
                   help=f"seconds to wait for --scheduler (default {DEFAULT_CONNECT_TIMEOUT_S:g})")
    p.add_argument("--no-figures", action="store_true", help="write summary.json and summary.md only")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_campaign)


def _tls_args(args):
    from .spec import TlsFiles, check_file

    given = {"--tls-ca-file": args.tls_ca_file, "--tls-cert": args.tls_cert, "--tls-key": args.tls_key}
    if not any(given.values()):
        return None
    for flag, v in given.items():
        if not v:
            raise ConfigError(flag, None, "a PEM file (all three of --tls-ca-file, --tls-cert, --tls-key)")
    return TlsFiles(*(check_file(flag, v) for flag, v in given.items()))


def cmd_campaign(args) -> int:
    from . import run_campaign

    controllers = [c.strip() for c in args.controllers.split(",") if c.strip()] if args.controllers else None
    res = run_campaign(
        args.file, engine=args.engine, workers=args.workers, scheduler=args.scheduler, tls=_tls_args(args),
        dashboard=args.dashboard, connect_timeout_s=args.connect_timeout, samples=args.samples,
        controllers=controllers, out=args.out, resume=args.resume, progress=False if args.quiet else None,
        figures=not args.no_figures,
    )
    s = res.summary
    print(f"campaign {res.spec.name} on {res.engine}: {s['tasks_recorded']} of {res.total} tasks recorded "
          f"({res.already_done} from before, {res.recorded} now, {s['errors']} errors"
          f"{f', {res.duplicates} duplicates ignored' if res.duplicates else ''}"
          f"{f', {res.refused_replies} replies refused' if res.refused_replies else ''}"
          f"{f', {res.dropped_lines} bad lines dropped from tasks.jsonl' if res.dropped_lines else ''}"
          f"{f', {res.foreign_records} records of other tasks ignored' if res.foreign_records else ''}"
          f"{f', worker pool restarted {res.pool_restarts} times after a worker died' if res.pool_restarts else ''})")
    for c in s["ranking"]:
        pc = s["per_controller"][c]
        sv, fit = pc["survival"], pc["logistic_impulse"]
        surv = f"{100 * sv['rate']:.1f} % [{100 * sv['ci95'][0]:.1f}, {100 * sv['ci95'][1]:.1f}]" if sv["rate"] is not None else "-"
        j50 = f"{fit['x50']:.2f} N s" if fit["x50"] is not None else (fit["note"] or "-")
        ff = pc["flat_foot"]
        ffs = ff["survival"]
        ffr = f"{100 * ffs['rate']:.1f} % [{100 * ffs['ci95'][0]:.1f}, {100 * ffs['ci95'][1]:.1f}]" if ffs["rate"] is not None else "-"
        x50 = ff["logistic_impulse"]["x50"]
        ffj = f"{x50:.2f} N s" if x50 is not None and x50 > 0 else "-"
        print(f"  {c:<12} survival {surv}  J50 {j50}  |  flat-footed {ffr}  J50 {ffj}")
    print(f"results in {res.out}/ (tasks.jsonl, summary.json, summary.md{'' if args.no_figures else ', figures'})")
    if res.interrupted:
        print(f"fri-mpc: interrupted; {s['tasks_recorded']} tasks kept, run again with --resume to complete the rest",
              file=sys.stderr)
        return 130
    return 0
