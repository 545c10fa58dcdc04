"""README.md's result tables are the committed benchmark run's, cell for cell (fri_mpc/bench/readme.py).

`docs/results.json` is the `results.json` of one full `fri-mpc bench`; the README's marked blocks must be what
`python -m fri_mpc.bench.readme docs/results.json README.md` writes from it, so a number typed into a table, or
a table left behind by a new run, fails here.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fri_mpc.bench import readme

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
RESULTS = json.loads((ROOT / "docs" / "results.json").read_text())


def test_the_readme_has_every_block():
    """The summary and the capability table each sit between their markers, and no block of another name is there."""
    assert set(readme.blocks_in(README)) == set(readme.BLOCKS) == {"summary", "capability"}


@pytest.mark.parametrize("name", sorted(readme.BLOCKS))
def test_each_block_is_drawn_from_the_committed_run(name):
    """Each marked block's text equals the table drawn from docs/results.json (which holds the capability stage)."""
    blocks = readme.blocks_in(README)
    if name == "capability":
        assert RESULTS["capability"]["sweeps"]  # the committed run is a full bench, capability stage included
    assert blocks[name] == readme.BLOCKS[name](RESULTS)


def test_the_committed_run_is_the_main_commands_matrix():
    """Not --quick, not interrupted, every benchmark controller on every packaged scenario, one record each:
    the README's summary describes the main command's matrix."""
    from fri_mpc.bench.runner import discover_scenarios
    from fri_mpc.controllers import benchmark_controller_names

    h = RESULTS["header"]
    assert h["quick"] is False and not h.get("interrupted")
    assert h["controllers"] == benchmark_controller_names()
    assert sorted(h["scenarios"]) == sorted(s.name for s in discover_scenarios(None, None))
    assert sorted((r["scenario"], r["controller"]) for r in RESULTS["records"]) == sorted(
        (s, c) for s in h["scenarios"] for c in h["controllers"])


def test_a_changed_number_is_caught():
    """fill() rewrites a block whose cell was edited by hand back to the run's value."""
    cell = next(line for line in readme.blocks_in(README)["summary"].splitlines() if line.startswith("| mpc_ude |"))
    parts = cell.split(" | ")
    parts[1] = "9.99"  # mpc_ude's first scenario, typed over
    edited = README.replace(cell, " | ".join(parts), 1)
    assert edited != README
    assert readme.fill(edited, RESULTS) == README
