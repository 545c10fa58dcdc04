"""The speed tables run from the package and return records of the documented shape (no timing is asserted)."""

from __future__ import annotations

import re

from fri_mpc.bench.speed import SCENARIOS, speed_tables


def test_speed_tables_records_and_markdown():
    """A tiny pass over DAQP and OSQP: the 'fastest' is the recorded minimum, the tables are what the records say.

    Which backend is faster is the machine's business and is not asserted;
    what is asserted is the bookkeeping: ``fastest`` is the backend with the
    smallest median step on the constrained ("tight") case, the tables list
    the backends in the order of their medians, and each row's "x fastest"
    ratio is its median over the fastest one's (1.00 for that one).
    """
    seen = []
    # slow_case_steps = case_steps: a backend the probe finds slow (> 1 ms a step, the machine's load decides)
    # gets as many steps as a fast one, so the step count asserted below does not depend on the machine
    res = speed_tables(backends=["daqp", "osqp"], steps=200, case_steps=40, slow_case_steps=40, case_budget_s=30.0,
                       progress=lambda f, label: seen.append(f))
    rec = res.records
    backends = rec["backends"]
    assert set(backends) == {"daqp/daqp", "osqp/osqp"}
    medians = {k: e["tight"]["step_us"]["median"] for k, e in backends.items()}
    assert rec["fastest"] == min(medians, key=medians.get)
    for key, entry in backends.items():
        assert set(entry) == set(SCENARIOS)
        for e in entry.values():
            s = e["step_us"]
            assert e["steps"] == 40 and s["median"] <= s["p99"] <= s["max"]
            assert 0.0 <= s["share_over_1ms"] <= s["share_over_500us"] <= 1.0  # over 1 ms implies over 0.5 ms
    # the "polygon active" table: rows in median order, ratio = median / fastest's median (to its 2 decimals)
    table = res.markdown.split("## polygon active")[1].split("\n## ")[0]
    rows = [line.split("|")[1:-1] for line in table.splitlines() if re.match(r"^\| \w+/\w+ \|", line)][1:]  # not the header
    assert [r[0].strip() for r in rows] == sorted(medians, key=medians.get)
    best = medians[rec["fastest"]]
    for r in rows:
        assert float(r[7]) == round(medians[r[0].strip()] / best, 2)
    assert set(rec["horizon_sweep"]["step_us"]) == {25, 40, 50, 100, 200}
    assert len(rec["long_run"]["rss_mb"]) == 10
    assert seen[-1] == 1.0 and seen == sorted(seen)
    assert "> 1 ms" in res.markdown
