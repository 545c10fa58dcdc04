"""Robustness campaigns: thousands of randomised runs, survival statistics with intervals.

``fri-mpc campaign FILE`` (or :func:`run_campaign`) reads a campaign file
(:mod:`.spec`), draws sample ``i`` from ``(seed, i)`` (:mod:`.sampling`), runs
every (controller, sample) task (:mod:`.task`) on a local process pool or on
Dask (:mod:`.engines`), appends each validated record to ``tasks.jsonl`` as it
arrives (:mod:`.store`) and writes the statistics (:mod:`.stats`) as
``summary.json``, ``summary.md`` and figures (:mod:`.report`).

Block diagram::

    campaign.toml --spec--> CampaignSpec --sampling--> tasks --engines--> workers: task.run_task
                                                                              |  JSON text
    summary.json/md, figures <--report/stats-- tasks.jsonl <--store-- task.validate_record
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from ..errors import ConfigError
from ..io import check_output_dir
from .engines import DEFAULT_CONNECT_TIMEOUT_S, DaskEngine, LocalEngine, make_engine, map_tasks, tls_security
from .sampling import draw_sample
from .spec import CampaignSpec, TlsFiles, load_spec, read_campaign_toml, same_tasks
from .store import TaskStore, check_out_dir
from .task import RecordError, error_record, run_task, task_input, validate_record

__all__ = [
    "CampaignResult", "CampaignSpec", "DaskEngine", "LocalEngine", "TlsFiles", "default_out", "draw_sample",
    "load_spec", "make_engine", "map_tasks", "plan_tasks", "run_campaign",
]


@dataclass
class CampaignResult:
    """What a campaign did: the folder, the counts, and whether it was cut short."""

    out: Path
    spec: CampaignSpec
    total: int
    already_done: int
    submitted_ids: list[str] = field(default_factory=list)  # the tasks handed to the engine, in order
    recorded: int = 0
    errors: int = 0
    refused_replies: int = 0
    duplicates: int = 0
    dropped_lines: int = 0
    foreign_records: int = 0
    pool_restarts: int = 0  # local engine: pools restarted after a worker process died
    interrupted: bool = False
    summary: dict[str, Any] | None = None
    engine: str = ""


def default_out(spec_path: str | Path) -> Path:
    """``results/campaign/<file stem>/``."""
    return Path("results") / "campaign" / Path(spec_path).stem


def check_same_campaign(out: Path, spec: CampaignSpec) -> None:
    """``--resume`` into a folder whose ``campaign.toml`` defines other tasks is refused (key ``--resume``).

    The folder keeps a copy of the campaign file its records came from; a
    resume must read the same file, up to ``samples`` and ``controllers``
    (:func:`~fri_mpc.campaign.spec.same_tasks`), or its records would join
    another campaign's in the same ``tasks.jsonl``.
    """
    kept = Path(out) / "campaign.toml"
    if not kept.is_file():
        return
    try:
        same = same_tasks(read_campaign_toml(kept), read_campaign_toml(spec.path))
    except ConfigError:
        same = False  # an unreadable copy cannot vouch for the records
    if not same:
        raise ConfigError("--resume", str(spec.path), f"the campaign that {out} holds ({kept}; another campaign "
                          "file would append its records to the same tasks.jsonl: choose another --out)")


def plan_tasks(spec: CampaignSpec) -> list[dict[str, Any]]:
    """Every task of the campaign, sample-major (sample 0 for each controller, then sample 1, ...)."""
    tasks = []
    for i in range(spec.samples):
        params = draw_sample(spec, i)
        for c in spec.controllers:
            tasks.append(task_input(spec, c, i, params))
    return tasks


def run_campaign(
    path: str | Path,
    *,
    engine: str | LocalEngine | DaskEngine = "local",
    workers: int = 2,
    scheduler: str | None = None,
    tls: TlsFiles | None = None,
    dashboard: bool = False,
    connect_timeout_s: float = DEFAULT_CONNECT_TIMEOUT_S,
    samples: int | None = None,
    controllers: Sequence[str] | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    progress: bool | None = None,
    on_record: Callable[[dict[str, Any], int, int], None] | None = None,
    figures: bool = True,
) -> CampaignResult:
    """Run (or resume) a campaign; every refusal happens before a task is submitted.

    ``engine`` is ``"local"``, ``"dask"`` or an engine object (tests pass one
    to reach its workers). ``on_record(record, done, total)`` is called after
    each record is appended; a ``KeyboardInterrupt`` from it (or Ctrl-C)
    stops the campaign with what finished kept (``interrupted = True``).
    """
    from ..progress import progress_bar
    from .report import summarize, write_report

    spec = load_spec(path, samples=samples, controllers=controllers)
    # the folder rule is fri-mpc run's, applied to the name as given (Path("") would already be ".")
    out = check_output_dir(out, "--out") if out is not None else default_out(path)
    check_out_dir(out, resume)
    if resume:
        check_same_campaign(out, spec)
    if isinstance(engine, str):
        if tls is not None and not (engine == "dask" and scheduler):
            raise ConfigError("--tls-ca-file", tls.ca_file, "TLS files only with --engine dask --scheduler tls://...")
        # the campaign file's [campaign.tls] applies to a remote scheduler only; the command line's wins
        files = tls or (spec.tls if engine == "dask" and scheduler else None)
        security = tls_security(files.ca_file, files.cert_file, files.key_file) if files else None
        eng = make_engine(engine, workers=workers, scheduler=scheduler, security=security, dashboard=dashboard,
                          connect_timeout_s=connect_timeout_s)
    else:
        eng = engine
    tasks = plan_tasks(spec)
    store = TaskStore(out)
    if resume:
        store.load()
    pending = [t for t in tasks if t["task_id"] not in store]
    result = CampaignResult(out, spec, len(tasks), len(tasks) - len(pending), dropped_lines=store.dropped_lines,
                            engine=eng.describe())
    if pending:
        if isinstance(eng, DaskEngine):
            eng.start()  # a scheduler that does not answer is refused here, before anything is submitted
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:  # checked above; a folder that went away or changed permissions since
            raise ConfigError("--out", str(out), f"a folder that can be created ({exc.strerror or exc})") from None
        if not (out / "campaign.toml").exists():  # the file the records came from, for provenance
            shutil.copyfile(spec.path, out / "campaign.toml")
        bar = progress_bar(len(pending), f"campaign {spec.name}", enabled=progress, unit="task")
        result.submitted_ids = [t["task_id"] for t in pending]
        results = eng.map(run_task, pending)
        try:
            with store:
                for i, ok, value in results:
                    task = pending[i]
                    if ok:
                        try:
                            rec = validate_record(value, task)
                        except RecordError as exc:
                            result.refused_replies += 1
                            rec = error_record(task, f"reply refused: {exc}")
                    else:
                        rec = error_record(task, str(value))
                    if store.append(rec):
                        result.recorded += 1
                        result.errors += rec["error"] is not None
                    bar.update(1)
                    if result.errors:
                        bar.set_postfix_str(f"{result.errors} errors")
                    if on_record is not None:
                        on_record(rec, result.already_done + result.recorded, len(tasks))
        except KeyboardInterrupt:
            result.interrupted = True
        finally:
            results.close()
            bar.close()
            if isinstance(engine, str):  # an engine passed in is the caller's to close
                eng.close()
    result.duplicates = store.duplicates
    result.pool_restarts = getattr(eng, "pool_restarts", 0)
    ids = [t["task_id"] for t in tasks]
    records = store.select(ids)
    result.foreign_records = len(store.records) - len(records)  # in tasks.jsonl, but not tasks of this campaign
    result.summary = summarize(spec, records, complete=len(records) == len(tasks), engine=eng.name)
    write_report(out, result.summary, figures=figures)
    return result

