"""``fri-mpc bench``: its options, read into :class:`~fri_mpc.bench.suite.BenchOptions`."""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from pathlib import Path

from ..controllers import benchmark_controller_names, controller_names
from ..errors import ConfigError
from ..io import check_output_dir
from .options import BenchOptions
from .runner import QUICK_DURATION_S, default_jobs
from .suite import run_bench


def add_parser(sub) -> None:
    b = sub.add_parser("bench", help="run every controller on every scenario and write results.md")
    b.add_argument("--quick", action="store_true",
                   help=f"shorter runs ({QUICK_DURATION_S:g} s), coarser sweeps, no speed tables: for smoke use")
    b.add_argument("--out", default="results/bench", metavar="DIR", help="output folder (default results/bench)")
    b.add_argument("--controllers",
                   help="comma-separated controller names (default: " + ", ".join(benchmark_controller_names())
                        + "; also registered: " + (", ".join(sorted(set(controller_names()) - set(benchmark_controller_names()))) or "none")
                        + ", which the capability sweep always includes as the reference)")
    b.add_argument("--scenarios", help="comma-separated scenario names (default: every packaged scenario)")
    b.add_argument("--scenario-dir", help="folder of scenario .toml files (default: the packaged ones)")
    b.add_argument("--jobs", type=int, default=default_jobs(), help="worker processes (default: up to 2)")
    b.add_argument("--no-capability", action="store_true", help="skip the disturbance capability sweep")
    b.add_argument("--no-stepping", action="store_true",
                   help="skip the stepping sweep (capability against step length; runs with the capability sweep)")
    b.add_argument("--no-humanoid", action="store_true",
                   help="skip the humanoid (G1) section: push capability, residual, payload, clips (run with the "
                        "capability stage)")
    b.add_argument("--no-ude-sweep", action="store_true", help="skip the UDE frequency sweep")
    b.add_argument("--no-engines", action="store_true", help="skip the LIPM-vs-MuJoCo section")
    b.add_argument("--engine", choices=("local", "dask"), default="local",
                   help="where the scenario matrix runs: a local process pool (default) or a loopback Dask cluster "
                        "of --jobs workers")
    b.add_argument("--no-speed", action="store_true",
                   help="skip the MPC step-time and peers tables (about two minutes; also left out by --quick and "
                        "when --controllers names no MPC controller)")
    b.add_argument("--quiet", action="store_true", help="no progress bars or lines")
    b.set_defaults(func=cmd_bench)


def cmd_bench(args) -> int:
    if args.jobs < 1 or args.jobs > 64:
        raise ConfigError("--jobs", args.jobs, "an integer in [1, 64]")
    split = lambda s: [x.strip() for x in s.split(",") if x.strip()] if s else None  # noqa: E731
    check_output_dir(args.out, "--out")  # the string itself: Path("") would read as the current folder
    opts = BenchOptions(
        out=Path(args.out),
        quick=args.quick,
        controllers=split(args.controllers),
        scenarios=split(args.scenarios),
        jobs=args.jobs,
        scenario_dir=Path(args.scenario_dir) if args.scenario_dir else None,
        capability=not args.no_capability,
        ude_sweep=not args.no_ude_sweep,
        stepping=not args.no_stepping,
        engines=not args.no_engines,
        humanoid=not args.no_humanoid,
        engine=args.engine,
        speed=not args.no_speed,
        progress=False if args.quiet else None,
    )
    with sigterm_as_interrupt() as terminated:
        code = run_bench(opts)
    return 128 + signal.SIGTERM if terminated() else code


@contextlib.contextmanager
def sigterm_as_interrupt():
    """SIGTERM handled as Ctrl-C while the block runs: the pool's workers and subprocesses are ended, the records
    already complete are written, then the command exits 143 (128 + SIGTERM). Yields ``terminated()``.

    Python's default SIGTERM ends the process at once, without the cleanup that
    a ``KeyboardInterrupt`` runs, which left the pool's workers running. A
    worker forked while the handler is installed inherits it; there the handler
    restores the default and ends that worker as before. Outside the main
    thread, where no handler can be set, it does nothing.
    """
    state = {"terminated": False}
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    owner = os.getpid()

    def handler(signum, frame):
        if os.getpid() != owner:  # a forked worker: die of SIGTERM, as without this handler
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            os.kill(os.getpid(), signal.SIGTERM)
            return
        state["terminated"] = True
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield lambda: state["terminated"]
    finally:
        signal.signal(signal.SIGTERM, previous)
