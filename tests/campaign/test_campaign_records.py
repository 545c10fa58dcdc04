"""Records are data: validated field by field before they are stored; a task is stored once."""

from __future__ import annotations

import json

import pytest

from fri_mpc.campaign import load_spec, plan_tasks
from fri_mpc.campaign.store import TaskStore
from fri_mpc.campaign.task import RecordError, run_task, validate_record


@pytest.fixture(scope="module")
def one_task(tmp_path_factory, write_campaign):
    spec = load_spec(write_campaign(tmp_path_factory.mktemp("c"), samples=1, duration_s=0.5))
    task = plan_tasks(spec)[0]
    return spec, task, run_task(task)


def test_a_task_gives_a_valid_record_with_its_push(one_task):
    spec, task, reply = one_task
    rec = validate_record(reply, task)
    p = task["params"]
    # impulse = force x duration of the sampled push; the peak force is the push force
    assert rec["push_impulse_Ns"] == pytest.approx(p["disturbance.push_force_N"] * p["disturbance.push_duration_s"], rel=1e-12)
    assert rec["peak_force_N"] == p["disturbance.push_force_N"]
    assert rec["error"] is None and isinstance(rec["fell"], bool)
    assert set(rec["fri_rms_m"]) == {"x", "y"}


@pytest.mark.parametrize("tamper, what", [
    (lambda r: r.update(task_id="0" * 16), "task_id"),
    (lambda r: r["params"].update({"disturbance.push_force_N": 1.0}), "params"),
    (lambda r: r.update(extra=1), "unexpected"),
    (lambda r: r.pop("fell"), "missing"),
    (lambda r: r.update(fell="yes"), "fell"),
    (lambda r: r.update(push_impulse_Ns=True), "push_impulse_Ns"),
    (lambda r: r.update(fri_rms_m={"x": 1.0, "z": 2.0}), "fri_rms_m"),
    (lambda r: r.update(params={"a.b": {"__class__": "os.system"}}), "params"),
])
def test_tampered_replies_are_refused(one_task, tamper, what):
    _, task, reply = one_task
    r = json.loads(reply)
    tamper(r)
    with pytest.raises(RecordError, match=what):
        validate_record(json.dumps(r), task)


def test_non_json_and_huge_replies_are_refused(one_task):
    _, task, _ = one_task
    for bad in ("not json", "[1, 2]", '{"fell": NaN}', "x" * 200_000):
        with pytest.raises(RecordError):
            validate_record(bad, task)


def test_store_records_a_task_once_and_survives_a_cut_line(tmp_path, one_task):
    _, task, reply = one_task
    rec = validate_record(reply, task)
    with TaskStore(tmp_path) as store:
        assert store.append(rec) is True
        assert store.append(dict(rec)) is False  # the same task completed twice
    assert store.duplicates == 1
    path = tmp_path / "tasks.jsonl"
    path.write_text(path.read_text() + reply[: len(reply) // 2])  # a kill in the middle of a write
    again = TaskStore(tmp_path)
    again.load()
    assert list(again.records) == [task["task_id"]] and again.dropped_lines == 1
    assert path.read_text().count("\n") == 1 and path.read_text().endswith("\n")
