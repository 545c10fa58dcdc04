"""The README's result tables, written from one benchmark run's ``results.json``.

README.md holds each table between two marker lines::

    <!-- results:summary -->
    ...
    <!-- /results:summary -->

:func:`fill` replaces what lies between them with the table this module
draws from a ``results.json``, so every number in those tables comes from
one run; ``tests/test_readme_numbers.py`` checks that README.md is what
:func:`fill` makes of the committed ``docs/results.json``. Only the blocks
present in README.md are filled. After a new benchmark::

    python -m fri_mpc.bench.readme results/bench/results.json README.md
    cp results/bench/results.json docs/results.json

The cells follow the bench's own rules (:mod:`.cells`), as in ``results.md``.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Callable

from .report import summary_table

#: the README's name of each capability sweep
SHAPE_LABELS = {
    "sine": "`d = A (sin t, cos t)`",
    "constant_x": "constant push along x",
    "constant_y": "constant push along y",
    "constant_diagonal": "constant push, diagonal",
    "pulse_0.2s_x": "0.2 s push along x",
}


def run_line(results: dict) -> str:
    """When and on what the run was made: date, machine and the versions that set the numbers."""
    h = results["header"]
    v = h.get("versions", {})
    keys = [k for k in ("fri-mpc", "numpy", "scipy", "casadi", "osqp", "qpsolvers", "daqp", "mujoco") if k in v]
    return (f"From the run of {h['date']} ({h['machine']}; " + ", ".join(f"{k} {v[k]}" for k in keys)
            + ("; quick" if h.get("quick") else "") + "), `docs/results.json`:")


def summary_block(results: dict) -> str:
    """Controllers x scenarios, the worse axis's FRI RMS error in mm or the fall time (results.md's summary)."""
    h = results["header"]
    return "\n".join([run_line(results), ""] + summary_table(results["records"], h["scenarios"], h["controllers"]))


def capability_block(results: dict) -> str:
    """Per robot and shape: the bound, mpc_ude's largest amplitude and its ratios, and sfc_ude's ratio."""
    cap = results.get("capability") or {}
    by = {(r["robot"], r["sweep"], r["controller"]): r for r in cap.get("sweeps", [])}
    labels = {rb["robot"]: rb["label"] for rb in cap.get("robots", [])}
    robots = list(dict.fromkeys(r for r, _, _ in by))
    shapes = list(dict.fromkeys(s for _, s, _ in by))
    lines = ["| robot | shape | bound [m/s^2] | `mpc_ude` [m/s^2] | `mpc_ude` / bound | `mpc_ude` / oracle | "
             "`sfc_ude` / bound |", "|---|---|---|---|---|---|---|"]
    for robot in robots:
        for shape in shapes:
            m, s = by.get((robot, shape, "mpc_ude")), by.get((robot, shape, "sfc_ude"))
            if m is None:
                continue
            oracle = m["ratio_to_oracle"]  # NaN when the oracle did not run
            oracle_text = "-" if oracle != oracle else f"{oracle:.3f}"
            sfc_text = "-" if s is None else f"{s['ratio_to_bound']:.3f}"
            lines.append(f"| {labels.get(robot, robot)} | {SHAPE_LABELS.get(shape, shape)} | {m['bound_mps2']:.3f} | "
                         f"{m['amplitude_mps2']:.3f} | {m['ratio_to_bound']:.3f} | {oracle_text} | {sfc_text} |")
    return "\n".join(lines)


#: block name -> what draws it from a results.json
BLOCKS: dict[str, Callable[[dict], str]] = {"summary": summary_block, "capability": capability_block}


def _pattern(name: str) -> re.Pattern:
    return re.compile(rf"(<!-- results:{re.escape(name)} -->\n)(.*?)(\n<!-- /results:{re.escape(name)} -->)", re.S)


def blocks_in(text: str) -> dict[str, str]:
    """The text between each pair of markers of :data:`BLOCKS` present in ``text``."""
    return {name: m.group(2) for name in BLOCKS if (m := _pattern(name).search(text))}


def fill(text: str, results: dict) -> str:
    """``text`` with every marked block replaced by its table drawn from ``results``."""
    for name, draw in BLOCKS.items():
        text = _pattern(name).sub(lambda m, d=draw: m.group(1) + d(results) + m.group(3), text)
    return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="fill README.md's result tables from a benchmark's results.json")
    ap.add_argument("results", type=Path, help="results.json of a full `fri-mpc bench`")
    ap.add_argument("readme", type=Path, nargs="?", default=Path("README.md"))
    args = ap.parse_args(argv)
    results = json.loads(args.results.read_text())
    text = args.readme.read_text()
    present = list(blocks_in(text))
    if not present:
        print(f"readme: {args.readme} has no block of {', '.join(BLOCKS)} (<!-- results:NAME --> ... "
              f"<!-- /results:NAME -->)", file=sys.stderr)
        return 2
    args.readme.write_text(fill(text, results))
    print(f"filled {', '.join(present)} in {args.readme} from {args.results}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
