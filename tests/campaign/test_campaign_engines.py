"""Faults and engines on a 2-worker LocalCluster: killed workers, Ctrl-C and resume, bad schedulers, loopback only."""

from __future__ import annotations

import json
import os
import signal
import time

import psutil
import pytest
from conftest import records_without_timing

from fri_mpc.campaign import DaskEngine, LocalEngine, load_spec, plan_tasks, run_campaign
from fri_mpc.cli import main


def _ids(path):
    return [json.loads(line)["task_id"] for line in path.read_text().splitlines()]


def test_local_and_dask_give_the_same_records(tmp_path, write_campaign, dask_engine):
    """Sorted by task id, timings removed, the records are equal bit for bit."""
    path = write_campaign(tmp_path, samples=4, controllers=("sfc", "sfc_ude"))
    with LocalEngine(2) as local:
        a = run_campaign(path, engine=local, out=tmp_path / "local", progress=False, figures=False)
    b = run_campaign(path, engine=dask_engine, out=tmp_path / "dask", progress=False, figures=False)
    assert a.recorded == b.recorded == 8
    assert records_without_timing(tmp_path / "local" / "tasks.jsonl") == records_without_timing(tmp_path / "dask" / "tasks.jsonl")


def test_interrupt_keeps_finished_and_resume_runs_only_the_rest(tmp_path, write_campaign, dask_engine):
    """Ctrl-C (a KeyboardInterrupt from the record callback) after 3 tasks; --resume submits only the other 5."""
    path = write_campaign(tmp_path, samples=4, controllers=("sfc", "sfc_ude"))
    out = tmp_path / "out"

    def stop_after_three(rec, done, total):
        if done == 3:
            raise KeyboardInterrupt

    first = run_campaign(path, engine=dask_engine, out=out, progress=False, figures=False, on_record=stop_after_three)
    assert first.interrupted and first.recorded == 3
    kept = (out / "tasks.jsonl").read_text()
    assert len(kept.splitlines()) == 3
    assert json.loads((out / "summary.json").read_text())["complete"] is False

    second = run_campaign(path, engine=dask_engine, out=out, resume=True, progress=False, figures=False)
    assert second.already_done == 3 and second.recorded == 5 and not second.interrupted
    finished_first = _ids(out / "tasks.jsonl")[:3]
    assert len(second.submitted_ids) == 5 and set(second.submitted_ids).isdisjoint(finished_first)  # none recomputed
    assert (out / "tasks.jsonl").read_text().startswith(kept)  # the kept records are untouched
    all_ids = _ids(out / "tasks.jsonl")
    assert sorted(all_ids) == sorted(t["task_id"] for t in plan_tasks(load_spec(path)))  # every task exactly once
    assert json.loads((out / "summary.json").read_text())["complete"] is True
    third = run_campaign(path, engine=dask_engine, out=out, resume=True, progress=False, figures=False)
    assert third.submitted_ids == [] and third.already_done == 8


def test_worker_killed_mid_campaign_every_task_exactly_once(tmp_path, write_campaign):
    """SIGKILL one of two Dask workers after the first record: Dask reruns its tasks; each is recorded once."""
    path = write_campaign(tmp_path, samples=8, duration_s=1.5)
    with DaskEngine(workers=2) as eng:
        before = eng.worker_pids()
        killed = []

        def kill_one(rec, done, total):
            if not killed:
                os.kill(before[0], signal.SIGKILL)
                killed.append(before[0])

        res = run_campaign(path, engine=eng, out=tmp_path / "out", progress=False, figures=False, on_record=kill_one)
        # the campaign may finish on the surviving worker before the nanny has restarted the killed one: wait for it
        deadline = time.monotonic() + 30.0
        while len(after := eng.worker_pids()) != 2 and time.monotonic() < deadline:
            time.sleep(0.2)
    assert killed and before[0] not in after and len(after) == 2  # the nanny replaced the killed worker
    ids = _ids(tmp_path / "out" / "tasks.jsonl")
    assert len(ids) == len(set(ids)) == 8 == res.recorded
    assert sorted(ids) == sorted(t["task_id"] for t in plan_tasks(load_spec(path)))


def test_local_pool_worker_killed_is_restarted(tmp_path, write_campaign):
    """The local pool breaks when a worker dies; the engine starts a new pool and finishes every task once."""
    path = write_campaign(tmp_path, samples=8, duration_s=1.5)
    eng = LocalEngine(2)
    killed = []

    def kill_one(rec, done, total):
        if not killed:
            pid = eng.worker_pids()[0]
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    res = run_campaign(path, engine=eng, out=tmp_path / "out", progress=False, figures=False, on_record=kill_one)
    ids = _ids(tmp_path / "out" / "tasks.jsonl")
    assert killed and eng.pool_restarts == 1 == res.pool_restarts
    assert len(ids) == len(set(ids)) == 8 == res.recorded
    assert res.errors == 0


def test_scheduler_that_does_not_answer_exits_2_in_one_line(tmp_path, capsys, write_campaign):
    """Nothing listens on 127.0.0.1:9: exit 2 and one line well within the issue's 30 s (the wait is 2 s)."""
    path = write_campaign(tmp_path)
    t0 = time.monotonic()
    rc = main(["campaign", str(path), "--engine", "dask", "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "2",
               "--out", str(tmp_path / "out"), "--quiet"])
    elapsed = time.monotonic() - t0
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "--scheduler" in err and "Traceback" not in err, err
    assert elapsed < 30
    assert not (tmp_path / "out" / "tasks.jsonl").exists()


def test_address_that_is_no_dask_scheduler_exits_2(tmp_path, capsys, write_campaign):
    """A server that answers the handshake with garbage bytes (here: a length of about 3e18) is refused in one line."""
    import socket
    import threading

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)

    def garbage():
        conn, _ = srv.accept()
        conn.sendall(b"HTTP/1.1 200 OK\r\n\r\n" + b"\xff" * 64)
        time.sleep(3)
        conn.close()

    threading.Thread(target=garbage, daemon=True).start()
    path = write_campaign(tmp_path)
    rc = main(["campaign", str(path), "--engine", "dask", "--scheduler", f"tcp://127.0.0.1:{srv.getsockname()[1]}",
               "--connect-timeout", "2", "--out", str(tmp_path / "out"), "--quiet"])
    srv.close()
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "--scheduler" in err, err


def _listening(pids):
    addrs = []
    for pid in pids:
        try:
            conns = psutil.Process(pid).net_connections(kind="inet")
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
        addrs += [(c.laddr.ip, c.laddr.port) for c in conns if c.status == psutil.CONN_LISTEN]
    return addrs


@pytest.mark.parametrize("dashboard", [False, True])
def test_embedded_cluster_listens_on_loopback_only(dashboard):
    """Every socket the cluster's processes listen on is bound to 127.0.0.1; the dashboard only when asked for."""
    me = psutil.Process()
    before = set(_listening([me.pid]))
    with DaskEngine(workers=2, dashboard=dashboard) as eng:
        pids = [me.pid] + eng.worker_pids() + [p.pid for p in me.children(recursive=True)]
        opened = [a for a in _listening(set(pids)) if a not in before]
        assert opened, ("the cluster opened no listening socket?", before, pids)
        assert all(ip == "127.0.0.1" for ip, _ in opened), opened
        link = eng.dashboard_link
        if dashboard:
            assert link and "127.0.0.1" in link
            port = int(link.split(":")[2].split("/")[0])
            assert ("127.0.0.1", port) in opened
        else:
            assert link is None and not any(port == 8787 for _, port in opened)


def test_a_worker_cannot_make_the_client_run_code(tmp_path, dask_engine):
    """A reply that would run code when unpickled is refused: the client reads results with msgpack only."""
    marker = tmp_path / "ran"

    def evil(_):
        class Payload:
            def __reduce__(self):
                return (open, (str(marker), "w"))

        return Payload()

    out = list(dask_engine.map(evil, [0]))
    assert len(out) == 1 and out[0][1] is False
    assert not marker.exists()


def test_dask_workers_ignore_sigint(dask_engine):
    """Ctrl-C reaches every process of the terminal's group: the workers ignore it and the client alone stops.

    Each worker process started with SIGINT ignored (Python then installs no
    KeyboardInterrupt handler), so it prints no traceback; the client's own
    handler is given back once they are started (whatever it was: a test run
    in the background may itself have SIGINT ignored).
    """
    from fri_mpc.campaign.engines import _sigint_ignored

    ignored = dask_engine.client.run(lambda: signal.getsignal(signal.SIGINT) == signal.SIG_IGN)
    assert len(ignored) == 2 and all(ignored.values())

    def mine(signum, frame):  # pragma: no cover - never called
        pass

    before = signal.signal(signal.SIGINT, mine)
    try:
        with _sigint_ignored():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        assert signal.getsignal(signal.SIGINT) is mine
    finally:
        signal.signal(signal.SIGINT, before)
