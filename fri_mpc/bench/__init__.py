"""The benchmark suite: every controller on every scenario, side by side, in one command.

``fri-mpc bench`` runs the matrix (:mod:`.runner`, on a process pool or Dask),
the capability sweeps of every disturbance shape (:mod:`.capability`), the UDE
frequency sweep (:mod:`fri_mpc.ude_response`), the LIPM-vs-MuJoCo section
(:mod:`.engines`), the speed stage (the MPC step-time tables of
:mod:`.speed`, and when the ``peers`` extra is installed
``benchmarks/peers.py``); then writes ``results.json``, ``results.md`` and the
figures (:mod:`.report`).

The parts: :mod:`.options`, :mod:`.suite` (:func:`run_bench`), :mod:`.stages`
(what runs after the matrix), :mod:`.scripts` (repository scripts run as a
subprocess), :mod:`.cli` (``fri-mpc bench``), :mod:`.report` (``results.md``,
one function per section), :mod:`.cells` (what a number reads as),
:mod:`.figures`, :mod:`.bisection` (the one bisection rule of every capability
search) and :mod:`.stagetime` (the wall and CPU time of each stage, printed
after it and kept in ``results.json``'s header as ``stages``).

Every stage shows its progress (:mod:`fri_mpc.progress`: a bar on a terminal,
plain lines otherwise). The output folder is checked before any work. A
benchmark narrowed with ``--controllers`` runs the speed stage only when an
MPC controller is among them (the tables time ``mpc_ude``'s backends) and says
so; ``--no-speed`` skips it.
"""

from __future__ import annotations

from .cli import add_parser, cmd_bench
from .options import BenchOptions
from .stages import BENCH_SPEED_BACKENDS, REPRODUCIBLE, SPEED_CONTROLLERS, package_speed_stage
from .suite import clear_earlier_bench, machine_description, run_bench

__all__ = [
    "BENCH_SPEED_BACKENDS",
    "REPRODUCIBLE",
    "SPEED_CONTROLLERS",
    "BenchOptions",
    "add_parser",
    "clear_earlier_bench",
    "cmd_bench",
    "machine_description",
    "package_speed_stage",
    "run_bench",
]
