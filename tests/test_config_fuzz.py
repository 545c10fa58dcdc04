"""Fuzzing the configuration: every mutated config is accepted and runs, or is refused cleanly."""

from __future__ import annotations

import io
import math
import random
import tomllib
from contextlib import redirect_stderr
from pathlib import Path

import numpy as np
import pytest

from fri_mpc.build import build_run
from fri_mpc.cli import main
from fri_mpc.config import SCHEMA, load_config, to_toml, validate
from fri_mpc.errors import ConfigError

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
N_CONFIGS = 600

_BAD_VALUES = [
    math.nan, math.inf, -math.inf, -1.0, 0.0, -1e300, 1e300, 1e-300, "text", True, [], [1.0], [1.0, 2.0, 3.0],
    [[0.0, 0.0]], {"a": 1}, 7, -7, "nao_middle", "unknown_name", [[0, 0], [1, 0], [0.5, 0.1], [1, 1], [0, 1]],
    [[0, 0], [0, 0], [0, 0]], [math.nan, 0.0], [0.0, math.inf],
]


def _mutations(seed: int):
    """Yield (description, raw TOML mapping, overrides) for N_CONFIGS seeded mutations of paper.toml."""
    rng = random.Random(seed)
    base = tomllib.loads(to_toml(load_config(CONFIGS / "paper.toml")))
    sections = list(SCHEMA)
    for i in range(N_CONFIGS):
        raw = {s: dict(b) for s, b in base.items()}
        kind = rng.choice(["delete", "bad", "bad", "scale", "unknown_key", "unknown_section", "pair", "polygon", "period"])
        sec = rng.choice(sections)
        key = rng.choice(list(SCHEMA[sec]))
        if kind == "delete":
            raw[sec].pop(key, None)
        elif kind == "bad":
            raw[sec][key] = rng.choice(_BAD_VALUES)
        elif kind == "scale":
            v = raw[sec].get(key)
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                raw[sec][key] = type(v)(v * rng.choice([-1, 0, 1e-6, 1e6, 10, 0.1]))
        elif kind == "unknown_key":
            raw[sec][key + "_typo"] = 1.0
        elif kind == "unknown_section":
            raw[sec + "s"] = {key: 1.0}
        elif kind == "pair":
            raw[sec][key] = [rng.uniform(-2, 2) for _ in range(rng.choice([1, 2, 3]))]
        elif kind == "polygon":
            raw["support"]["kind"] = "polygon"
            pts = [[rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)] for _ in range(rng.choice([0, 2, 3, 4, 6]))]
            raw["support"]["vertices_m"] = pts
        elif kind == "period":
            raw["simulation"]["control_period_s"] = rng.choice([1.5e-4, 2.5e-4, 1e-3, 2e-3, 0.0, 1e-7])
        yield f"#{i} {kind} {sec}.{key}", raw


def _try(raw):
    """'accepted' after a short run, or 'refused' with the ConfigError; anything else propagates."""
    try:
        cfg = validate(raw)
        cfg = validate(raw, ["simulation.duration_s=0.03", "simulation.transient_s=0.0"])
        run = build_run(cfg)
    except ConfigError as exc:
        return "refused", exc
    log, metrics = run.simulate()
    assert log.n >= 1 and isinstance(metrics["fell"], bool)
    return "accepted", None


def test_fuzzed_configs_are_accepted_or_refused_never_crash():
    """600 seeded mutations (deleted keys, wrong types, NaN, inf, huge, unknown names, bad polygons, periods)."""
    counts = {"accepted": 0, "refused": 0}
    for desc, raw in _mutations(seed=20261213):
        outcome, exc = _try(raw)
        counts[outcome] += 1
        if exc is not None:
            msg = str(exc)
            assert "\n" not in msg, desc
            assert exc.name and msg.startswith(exc.name), (desc, msg)
    print(f"fuzzed {N_CONFIGS} configs: {counts['accepted']} accepted, {counts['refused']} refused")
    assert counts["accepted"] + counts["refused"] == N_CONFIGS
    # the mutations are hostile enough to refuse many and mild enough to accept some
    assert counts["refused"] > N_CONFIGS // 3 and counts["accepted"] > N_CONFIGS // 10


def test_cli_gives_exit_2_and_one_line_on_fuzzed_refusals(tmp_path):
    """Through the CLI, 40 refused mutations each exit 2 with one stderr line and no traceback."""
    seen = 0
    for desc, raw in _mutations(seed=7):
        try:
            build_run(validate(raw))
            continue
        except ConfigError:
            pass
        path = tmp_path / "c.toml"
        try:
            path.write_text(to_toml_raw(raw))
        except ValueError:
            continue  # not expressible in TOML (e.g. NaN inside a table we cannot write); covered in-process
        err = io.StringIO()
        with redirect_stderr(err):
            rc = main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"])
        lines = err.getvalue().strip().splitlines()
        assert rc == 2 and len(lines) == 1 and "Traceback" not in err.getvalue(), (desc, err.getvalue())
        seen += 1
        if seen == 40:
            break
    assert seen == 40
    assert not (tmp_path / "out").exists()


def to_toml_raw(raw) -> str:
    """Minimal TOML writer for the fuzzed mappings (tables of scalars and arrays)."""

    def fmt(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v + '"'
        if isinstance(v, float):
            if math.isnan(v):
                return "nan"
            if math.isinf(v):
                return "inf" if v > 0 else "-inf"
            return repr(v)
        if isinstance(v, int):
            return str(v)
        if isinstance(v, list):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {fmt(x)}" for k, x in v.items()) + "}"
        raise ValueError(v)

    out = []
    for sec, body in raw.items():
        out.append(f"[{sec}]")
        out += [f"{k} = {fmt(v)}" for k, v in body.items()]
    return "\n".join(out) + "\n"


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_numbers_are_refused_everywhere(value):
    """NaN and inf are refused for every float key of every section (each named)."""
    for sec, keys in SCHEMA.items():
        for key in keys.values():
            if key.type != "float":
                continue
            with pytest.raises(ConfigError) as info:
                build_run(validate({sec: {key.name: float(value)}}))
            assert info.value.name == f"{sec}.{key.name}"
