"""The benchmark matrix: every controller on every scenario, in worker processes.

A scenario is a configuration file among the packaged benchmark scenarios
(:func:`fri_mpc.resources.scenario_paths`, from ``benchmarks/scenarios/``), or
in the folder given as ``--scenario-dir``; its first comment line is its
title, and adding a file adds a scenario. Each cell of the matrix builds the
scenario with ``controller.name`` set, simulates it and returns a record: the
scenario, the controller, the whole ``metrics.json``, the wall time, a
decimated log for the plots, and the scenario's own desired FRI and true
disturbance over the whole duration (so a figure draws them to the end even
when every run fell early).

``results.json`` is rewritten atomically after every finished cell, so an
interrupted benchmark keeps every record that was complete.
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from ..build import build_run
from ..config import load_config
from ..errors import ConfigError
from ..paths import path_kind

#: log signals kept for the benchmark's plots, and the decimation
PLOT_SIGNALS = (
    "time_s",
    "fri_eq9_m",
    "reference_fri_m",
    "disturbance_mps2",
    "disturbance_estimate_mps2",
    "cop_demanded_m",
    "com_m",
)
PLOT_STRIDE = 10

#: what --quick shortens: simulated time of every scenario, in [s]
QUICK_DURATION_S = 3.0


@dataclass(frozen=True)
class Scenario:
    """A benchmark scenario: a configuration file and its title."""

    name: str
    path: Path
    title: str

    @classmethod
    def from_file(cls, path: Path) -> "Scenario":
        title = path.stem
        for line in path.read_text().splitlines():
            if line.startswith("#"):
                title = line.lstrip("# ").strip()
                break
        return cls(path.stem, path, title)


def _packaged() -> tuple[dict[str, Path], Path] | None:
    """The packaged scenario files and capability file, when :mod:`fri_mpc.resources` provides them."""
    try:
        from ..resources import capability_path, scenario_paths
    except ImportError:  # a tree without fri_mpc.resources: the source tree's benchmarks/
        return None
    return dict(scenario_paths()), Path(capability_path())


def default_scenario_dir() -> Path:
    """``benchmarks/scenarios`` of the source tree (used when no packaged scenarios exist)."""
    return Path(__file__).resolve().parents[2] / "benchmarks" / "scenarios"


def benchmarks_dir(scenario_dir: Path | None = None) -> Path:
    """The folder above the scenario folder (``benchmarks/``): the speed scripts live there."""
    if scenario_dir is not None:
        return Path(scenario_dir).resolve().parent
    return default_scenario_dir().resolve().parent


def capability_file(scenario_dir: Path | None = None, name: str = "sinusoid") -> Path:
    """A capability sweep's configuration: ``capability/<name>.toml`` beside given scenarios, else the packaged one."""
    if scenario_dir is not None:
        mine = Path(scenario_dir) / "capability" / f"{name}.toml"
        if mine.exists():
            return mine
    packaged = _packaged()  # its capability file sits in the packaged capability/ folder
    folder = packaged[1].parent if packaged is not None else default_scenario_dir() / "capability"
    return folder / f"{name}.toml"


def discover_scenarios(directory: Path | None = None, names: Sequence[str] | None = None) -> list[Scenario]:
    """The scenarios in ``directory`` (default: the packaged ones), sorted by name, optionally only ``names``."""
    packaged = _packaged() if directory is None else None
    if packaged is not None:
        paths = sorted(packaged[0].items())
        where = "the packaged scenarios"
    else:
        directory = Path(directory) if directory else default_scenario_dir()
        if path_kind(directory, "--scenario-dir") != "dir":
            raise ConfigError("--scenario-dir", str(directory), "a folder with scenario .toml files")
        paths = [(p.stem, p) for p in sorted(directory.glob("*.toml"))]
        where = str(directory)
    found = {name: Scenario.from_file(Path(p)) for name, p in paths}
    if not found:
        raise ConfigError("--scenario-dir", where, "a folder with scenario .toml files")
    if names:
        unknown = [n for n in names if n not in found]
        if unknown:
            raise ConfigError("--scenarios", unknown[0], "one of " + ", ".join(found))
        return [found[n] for n in names]
    return list(found.values())


def versions() -> dict[str, str]:
    """Versions of the package, its solvers and the interpreter."""
    out = {"python": platform.python_version()}
    for pkg in ("fri-mpc", "numpy", "scipy", "casadi", "osqp", "qpsolvers", "daqp", "mujoco", "pydantic", "dask",
                "distributed", "proxsuite", "clarabel", "piqp"):
        try:
            out[pkg] = importlib.metadata.version(pkg)
        except importlib.metadata.PackageNotFoundError:
            continue
    return out


@dataclass(frozen=True)
class Cell:
    """One controller on one scenario, with the overrides of the run."""

    scenario: Scenario
    controller: str
    overrides: tuple[str, ...] = ()

    def config_overrides(self) -> list[str]:
        return [f"controller.name={self.controller}", *self.overrides]


def check_cells(cells: Sequence[Cell], on_checked: Callable[[], None] | None = None) -> None:
    """Validate every cell's configuration before any runs (refusals name the file).

    ``on_checked()`` is called after each cell (a progress bar's update).
    """
    for cell in cells:
        try:
            build_run(load_config(cell.scenario.path, cell.config_overrides()))
        except ConfigError as exc:
            raise ConfigError(f"{cell.scenario.path.name}: {exc.name}", exc.value, exc.expected) from None
        if on_checked is not None:
            on_checked()


def run_cell(cell: Cell) -> dict:
    """Simulate one cell; returns its record (picklable)."""
    cfg = load_config(cell.scenario.path, cell.config_overrides())
    run = build_run(cfg)
    t0 = time.perf_counter()
    log, metrics = run.simulate()
    wall = time.perf_counter() - t0
    metrics["wall_time_s"] = wall
    metrics["real_time_factor"] = metrics["simulated_time_s"] / wall if wall > 0 else None
    plot = {name: log[name][::PLOT_STRIDE].tolist() for name in PLOT_SIGNALS}
    plot.update(scenario_series(run))
    poly = run.support.polygon_at(0.0)
    plot["polygons_m"] = _polygons_over_run(run.support, log["time_s"])
    plot["initial_polygon_m"] = poly.vertices_m.tolist()
    return {
        "scenario": cell.scenario.name,
        "scenario_title": cell.scenario.title,
        "controller": cell.controller,
        "metrics": metrics,
        "plot": plot,
    }


def scenario_series(run) -> dict[str, list]:
    """The scenario's desired FRI and true disturbance over its whole duration, at the plots' stride.

    Both are functions of the scenario and time alone (not of the controller),
    so they exist where a run that fell has no log left.
    """
    T = run.settings.control_period_s
    n = int(round(run.settings.duration_s / T)) + 1
    t = np.arange(0, n, PLOT_STRIDE) * T
    return {
        "scenario_time_s": t.tolist(),
        "scenario_reference_fri_m": np.asarray(run.reference.sample(t).fri_m).tolist(),
        "scenario_disturbance_mps2": np.asarray(run.disturbance.value(t)).tolist(),
    }


def _polygons_over_run(support, times) -> list[list[list[float]]]:
    """The distinct polygons in force during the run (for drawing)."""
    seen, out = set(), []
    for t in np.linspace(times[0], times[-1], 200) if len(times) else []:
        verts = support.polygon_at(float(t)).vertices_m
        key = verts.tobytes()
        if key not in seen and len(verts):
            seen.add(key)
            out.append(verts.tolist())
    return out


@dataclass
class MatrixResult:
    """Records of the finished cells, in matrix order, and whether the run was cut short."""

    records: list[dict] = field(default_factory=list)
    interrupted: bool = False


def run_matrix(
    cells: Sequence[Cell],
    jobs: int = 1,
    on_record: Callable[[dict, int, int], None] | None = None,
    engine: str = "local",
) -> MatrixResult:
    """Run every cell (``jobs`` workers); ``on_record(record, done, total)`` after each.

    ``engine``: ``"local"`` (a process pool) or ``"dask"`` (a loopback-only
    Dask ``LocalCluster`` of ``jobs`` workers, :mod:`fri_mpc.campaign.engines`).
    Ctrl-C stops the workers; the records already complete are returned with
    ``interrupted = True``.
    """
    result = MatrixResult()
    order = {(c.scenario.name, c.controller): i for i, c in enumerate(cells)}
    done = 0
    total = len(cells)

    def _accept(rec: dict) -> None:
        nonlocal done
        done += 1
        result.records.append(rec)
        result.records.sort(key=lambda r: order[(r["scenario"], r["controller"])])
        if on_record is not None:
            on_record(rec, done, total)

    try:
        for rec in pool_map(run_cell, cells, jobs, engine):
            _accept(rec)
    except KeyboardInterrupt:
        result.interrupted = True
    return result


def pool_map(fn: Callable, items: Sequence, jobs: int, engine: str = "local"):
    """Yield ``fn(item)`` for each item as it finishes, on ``jobs`` workers (in this process for one job).

    The workers are the campaign's engines (:mod:`fri_mpc.campaign.engines`):
    ``"local"`` a process pool whose workers ignore SIGINT, are terminated at
    once on Ctrl-C in the parent (the KeyboardInterrupt propagates) and are
    replaced if one dies; ``"dask"`` a loopback ``LocalCluster``. An item whose
    function raised is a :class:`RuntimeError` naming it: a benchmark run
    never fails silently.
    """
    if jobs <= 1 and engine == "local":
        for item in items:
            yield fn(item)
        return
    from ..campaign.engines import map_tasks

    for _, ok, value in map_tasks(fn, items, engine=engine, workers=max(1, jobs)):
        if not ok:
            raise RuntimeError(f"a benchmark run failed on the {engine} engine: {value}")
        yield value


def default_jobs() -> int:
    return max(1, min(2, os.cpu_count() or 1))
