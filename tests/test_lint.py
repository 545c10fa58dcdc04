"""The code passes the linter configured in pyproject.toml (ruff, [tool.ruff]), run the way CI runs the tests."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_finds_nothing():
    """``python -m ruff check`` over the repository with the project's rule set reports no finding.

    ruff is in the ``test`` extra, so this runs wherever ``pip install -e '.[test]'``
    was done; its report names each file, line and rule.
    """
    rules = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["ruff"]["lint"]["select"]
    assert {"F", "I"} <= set(rules)  # pyflakes and import order at least
    done = subprocess.run([sys.executable, "-m", "ruff", "check", "--no-cache", "--output-format", "concise", "."],
                          cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
