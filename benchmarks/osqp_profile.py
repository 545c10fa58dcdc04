"""Where an OSQP MPC step goes: ADMM iterations, polishing, rho updates, constraint-matrix updates.

``python benchmarks/osqp_profile.py [--config PATH] [--duration S] [--set OSQP_KEY=VALUE ...]`` runs the
configuration (default ``configs/paper_mpc_double_support.toml``, 6 s) with ``controller.backend=osqp`` and
prints, over every backend solve, the solve's thread CPU time (the machine's load inflates wall time, not this)
and OSQP's own figures: iterations, polish time and success, rho updates and ``update(Ax=)`` calls (a new
polygon window). ``--set`` overrides an OSQP setting (``--set polishing=false``, ``--set eps_abs=1e-5``) to
compare. A benchmark script, not a test.
"""

from __future__ import annotations

import argparse
import ast
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", type=Path, default=ROOT / "configs" / "paper_mpc_double_support.toml")
    ap.add_argument("--duration", type=float, default=6.0, help="simulated seconds")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an OSQP setting")
    args = ap.parse_args(argv)

    from fri_mpc.build import build_run
    from fri_mpc.config import load_config
    from fri_mpc.mpc.backends import osqp_

    options = {}
    for item in args.set:
        key, _, value = item.partition("=")
        options[key] = ast.literal_eval(value.replace("true", "True").replace("false", "False"))
    rows: list[tuple[float, object, bool]] = []
    inner_solve = osqp_.OSQPBackend.solve

    def solve(self, update, warm_start=None):
        new_window = self._prob is not None and update.G_version != self._version
        t = time.thread_time()
        res = inner_solve(self, update, warm_start)
        rows.append((time.thread_time() - t, self._last_info, new_window))
        return res

    inner_osqp = osqp_.osqp.OSQP.solve

    def osqp_solve(prob, *a, **k):
        res = inner_osqp(prob, *a, **k)
        osqp_solve.info = res.info
        return res

    osqp_.OSQPBackend.solve = solve
    osqp_.OSQPBackend._last_info = property(lambda self: osqp_solve.info)
    osqp_.osqp.OSQP.solve = osqp_solve
    osqp_.DEFAULT_SETTINGS.update(options)
    cfg = load_config(args.config, ["controller.backend=osqp", f"simulation.duration_s={args.duration}"])
    _, m = build_run(cfg).simulate()

    cpu = np.array([r[0] for r in rows]) * 1e6
    iters = np.array([r[1].iter for r in rows])
    polish = np.array([r[1].polish_time for r in rows]) * 1e6
    polished = np.array([r[1].status_polish for r in rows])
    rho = np.array([r[1].rho_updates for r in rows])
    pct = lambda a: f"median {np.median(a):.0f}, p95 {np.percentile(a, 95):.0f}, max {a.max():.0f}"  # noqa: E731
    print(f"{args.config.name}, {args.duration:g} s, OSQP settings {options or 'the backend defaults'}: "
          f"fell {m['fell']}, FRI RMS x {m['axes']['x']['fri_error_rms_m']:.4e} m")
    print(f"backend solves {len(rows)} (fast-path steps {m['mpc']['fast_path_steps']}); "
          f"update(Ax=) calls {sum(r[2] for r in rows)}; solves with a rho update {int(np.count_nonzero(rho))}")
    print(f"solve CPU time [us]: {pct(cpu)}")
    print(f"ADMM iterations: mean {iters.mean():.1f}, {pct(iters)}")
    print(f"polish time [us]: {pct(polish)}; polish succeeded {int(np.sum(polished == 1))}, "
          f"failed {int(np.sum(polished == -1))}, not run {int(np.sum(polished == 0))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
