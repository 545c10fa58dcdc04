"""Where tasks run: a local process pool (default) or Dask.

Both engines offer one operation, ``map(fn, items)``: it yields
``(index, ok, value)`` as each item finishes, in completion order, where
``value`` is ``fn(item)`` when ``ok`` and an error message otherwise. Closing
the iterator (Ctrl-C, an exception in the consumer) cancels what is still
queued. :func:`map_tasks` wraps both for any caller (the benchmark can use it
for its matrix).

- :class:`LocalEngine`: a :class:`concurrent.futures.ProcessPoolExecutor`.
  Workers ignore SIGINT (the client handles Ctrl-C). A worker process that
  dies breaks the pool; the engine starts a new pool and resubmits the items
  that had not finished, counting the restarts.
- :class:`DaskEngine`: a :class:`distributed.LocalCluster` of single-threaded
  worker processes, or a running scheduler at ``scheduler`` (optionally over
  TLS with :class:`distributed.security.Security`). The embedded cluster
  binds its scheduler, nannies and workers to 127.0.0.1, and its dashboard is
  off unless ``dashboard=True`` (then on 127.0.0.1 too). Dask reschedules the
  tasks of a worker that dies. The client deserialises results with msgpack
  only (never pickle), so a worker can hand back data but no code to run.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import threading
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterator, Sequence

from ..errors import ConfigError

#: a local pool that breaks this many times in a row without finishing an item gives up on the rest
MAX_POOL_RESTARTS = 3

#: seconds a Dask client waits for a scheduler to answer
DEFAULT_CONNECT_TIMEOUT_S = 10.0

LOOPBACK = "127.0.0.1"

#: attempts at starting the embedded LocalCluster
START_ATTEMPTS = 2

ENGINES = ("local", "dask")


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored in this process while the block runs (then restored), so that the processes it starts
    inherit the ignored disposition: a Python started with SIGINT ignored installs no KeyboardInterrupt
    handler, so Ctrl-C in the terminal, which reaches every process of the group, is handled by the client
    alone (the Dask workers printed a KeyboardInterrupt traceback each). Outside the main thread, where a
    handler cannot be set, it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class LocalEngine:
    """A process pool of ``workers`` processes on this machine."""

    name = "local"

    def __init__(self, workers: int = 2) -> None:
        self.workers = workers
        self.pool_restarts = 0
        self._pool: ProcessPoolExecutor | None = None

    def __enter__(self) -> "LocalEngine":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def describe(self) -> str:
        return f"local process pool, {self.workers} workers"

    def worker_pids(self) -> list[int]:
        return [p.pid for p in getattr(self._pool, "_processes", {}).values()] if self._pool else []

    def _kill_pool(self) -> None:
        if self._pool is None:
            return
        for proc in list(getattr(self._pool, "_processes", {}).values()):
            proc.terminate()
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = None

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def map(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, bool, Any]]:
        pending = list(range(len(items)))
        breaks = 0
        try:
            while pending:
                self._pool = ProcessPoolExecutor(max_workers=self.workers, initializer=_ignore_sigint)
                futures = {self._pool.submit(fn, items[i]): i for i in pending}
                finished: set[int] = set()
                broken = False
                for fut in as_completed(futures):
                    i = futures[fut]
                    try:
                        value = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        break
                    except Exception as exc:  # fn raised: the item's error, not the map's
                        finished.add(i)
                        yield i, False, f"{type(exc).__name__}: {exc}"
                        continue
                    finished.add(i)
                    breaks = 0
                    yield i, True, value
                if broken:
                    # results that completed before the break are still held by their futures
                    for fut, i in futures.items():
                        if i not in finished and fut.done() and not fut.cancelled() and fut.exception() is None:
                            finished.add(i)
                            yield i, True, fut.result()
                    self._kill_pool()
                    self.pool_restarts += 1
                    breaks += 1
                    pending = [i for i in pending if i not in finished]
                    if breaks >= MAX_POOL_RESTARTS:
                        for i in pending:
                            yield i, False, f"worker process died {breaks} times in a row; not retried"
                        pending = []
                else:
                    pending = []
                    self.close()
        finally:
            self._kill_pool()


class DaskEngine:
    """Dask: an embedded LocalCluster of ``workers`` processes, or the scheduler at ``scheduler``."""

    name = "dask"

    def __init__(
        self,
        workers: int = 2,
        scheduler: str | None = None,
        security: Any = None,
        dashboard: bool = False,
        connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
    ) -> None:
        self.workers = workers
        self.scheduler = scheduler
        self.security = security
        self.dashboard = dashboard
        self.connect_timeout_s = connect_timeout_s
        self.cluster = None
        self.client = None
        self.start_failures: list[str] = []  # start-up attempts of the embedded cluster that failed

    def describe(self) -> str:
        if self.scheduler:
            return f"dask scheduler {self.scheduler}"
        return f"dask LocalCluster, {self.workers} workers on {LOOPBACK}"

    @property
    def dashboard_link(self) -> str | None:
        return getattr(self.cluster, "dashboard_link", None) if self.dashboard else None

    def __enter__(self) -> "DaskEngine":
        self.start()
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def start(self) -> None:
        if self.client is not None:
            return
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ConfigError("--engine", "dask", "the distributed package installed (pip install 'dask[distributed]')") from None

        # results come back as JSON text: msgpack suffices and pickle is never used to read them
        opts = dict(deserializers=["msgpack", "error"], serializers=["msgpack", "dask", "pickle"])
        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=self.connect_timeout_s, security=self.security, **opts)
            except Exception as exc:  # refused, timed out, or something that is no Dask scheduler answered
                text = str(exc).splitlines()[0][:200] if str(exc) else ""
                first = f"{type(exc).__name__}: {text}" if text else type(exc).__name__
                raise ConfigError(
                    "--scheduler", self.scheduler,
                    f"a Dask scheduler that answers within {self.connect_timeout_s:g} s ({first})",
                ) from None
            return
        options = dict(
            n_workers=self.workers,
            threads_per_worker=1,
            processes=True,
            host=LOOPBACK,
            scheduler_port=0,
            dashboard_address=f"{LOOPBACK}:0" if self.dashboard else None,
            worker_dashboard_address=None,
            silence_logs=logging.ERROR,
            # without a dashboard the scheduler still serves its health routes over HTTP, on port 8787 by
            # default: bind them to a free loopback port
            scheduler_kwargs={"dashboard_address": f"{LOOPBACK}:0", "dashboard": self.dashboard},
        )
        for attempt in range(1, START_ATTEMPTS + 1):
            try:
                with _sigint_ignored():  # the worker processes inherit it: Ctrl-C is the client's alone
                    self.cluster = LocalCluster(**options)
                break
            except Exception as exc:
                # on a saturated machine Dask's event-loop thread can miss its 10 s start-up window
                # (an AssertionError inside distributed.utils); a second attempt then succeeds
                self.start_failures.append(f"{type(exc).__name__}: {exc}")
                if attempt == START_ATTEMPTS:
                    raise
        self.client = Client(self.cluster, **opts)

    def worker_pids(self) -> list[int]:
        """Process ids of the workers (for fault tests)."""
        self.start()
        return sorted(self.client.run(os.getpid).values())

    def close(self) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None
        if self.cluster is not None:
            self.cluster.close()
            self.cluster = None

    def map(self, fn: Callable, items: Sequence) -> Iterator[tuple[int, bool, Any]]:
        from distributed import as_completed as dask_as_completed

        self.start()
        futures = self.client.map(fn, list(items), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in dask_as_completed(futures):
                i = index[fut.key]
                try:
                    value = fut.result()
                except Exception as exc:  # the task failed (KilledWorker after repeated deaths) or its reply was refused
                    first = str(exc).splitlines()[0] if str(exc) else ""
                    yield i, False, f"{type(exc).__name__}: {first}"
                else:
                    yield i, True, value
                finally:
                    fut.release()
        finally:
            self.client.cancel([f for f in futures if not f.done()])


def make_engine(
    name: str,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    security: Any = None,
    dashboard: bool = False,
    connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
):
    """An engine by name (``local`` or ``dask``); refuses bad combinations before anything starts."""
    if name not in ENGINES:
        raise ConfigError("--engine", name, "one of " + ", ".join(ENGINES))
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ConfigError("--workers", workers, "an integer >= 1")
    if name == "local":
        if scheduler:
            raise ConfigError("--scheduler", scheduler, "only with --engine dask")
        if security is not None:
            raise ConfigError("--tls-ca-file", "given", "TLS files only with --engine dask --scheduler tls://...")
        if dashboard:
            raise ConfigError("--dashboard", True, "only with --engine dask")
        return LocalEngine(workers)
    if not (connect_timeout_s > 0):
        raise ConfigError("--connect-timeout", connect_timeout_s, "a time > 0 in [s]")
    if scheduler is not None:
        if not isinstance(scheduler, str) or not scheduler.strip():
            raise ConfigError("--scheduler", scheduler, "an address such as tls://host:8786")
        if security is not None and not scheduler.startswith("tls://"):
            raise ConfigError("--scheduler", scheduler, "a tls://host:port address when TLS files are given")
        if dashboard:
            raise ConfigError("--dashboard", True, "only for the embedded cluster (a remote scheduler has its own)")
    return DaskEngine(workers, scheduler, security, dashboard, connect_timeout_s)


def tls_security(ca_file: str, cert_file: str, key_file: str):
    """Dask TLS security from PEM files: encryption required, the scheduler's certificate checked against the CA."""
    from distributed.security import Security

    return Security(tls_ca_file=ca_file, tls_client_cert=cert_file, tls_client_key=key_file, require_encryption=True)


def map_tasks(fn: Callable, items: Sequence, *, engine: str = "local", workers: int = 2, **engine_options):
    """Yield ``(index, ok, value)`` of ``fn`` over ``items`` on the named engine, as they finish.

    A generic entry point for other commands (``fri-mpc bench --engine dask``):
    ``fn`` must be importable by the workers, and with Dask its return value
    must be msgpack data (numbers, strings, lists, dicts).
    """
    eng = make_engine(engine, workers=workers, **engine_options)
    try:
        if isinstance(eng, DaskEngine):
            eng.start()
        yield from eng.map(fn, items)
    finally:
        eng.close()
