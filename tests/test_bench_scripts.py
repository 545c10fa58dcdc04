"""fri_mpc.bench.scripts: a repository script run as a bench stage; its exit code 3 means "extra not installed"."""

from __future__ import annotations

import pytest

from fri_mpc.bench.scripts import run_script_table


def _script(tmp_path, body: str):
    path = tmp_path / "peers.py"
    path.write_text("import sys\n" + body)
    return path


def test_a_missing_extra_is_said_in_one_line_not_silently(tmp_path, capsys):
    """Exit 3 (the script's own "extra missing" code): no table, and one printed line that names the extra."""
    table = run_script_table(_script(tmp_path, "sys.exit(3)\n"), tmp_path, quick=True,
                             progress=lambda *a: None, optional=True)
    out = capsys.readouterr().out.strip().splitlines()
    assert table is None
    assert len(out) == 1 and "peers.py skipped" in out[0] and "fri-mpc[bench]" in out[0]


@pytest.mark.parametrize("optional", [True, False])
def test_a_failing_script_is_reported_with_its_exit_code(tmp_path, optional):
    """Any other non-zero exit is a failure the report shows (exit code and stderr), optional or not."""
    table = run_script_table(_script(tmp_path, "print('boom', file=sys.stderr)\nsys.exit(1)\n"), tmp_path,
                             quick=True, progress=lambda *a: None, optional=optional)
    assert "failed (exit 1)" in table and "boom" in table


def test_the_bench_passes_its_arguments_after_the_json_path(tmp_path):
    """The command is ``<script> --json PATH [args]``: a script that echoes its argv as its table shows them."""
    body = "print(' '.join(sys.argv[3:]))\n"
    table = run_script_table(_script(tmp_path, body), tmp_path, quick=False, progress=lambda *a: None,
                             args=("--steps", "100"))
    assert table.strip() == "--steps 100"

