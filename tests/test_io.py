"""fri_mpc.io: atomic writes whose mode follows the umask, JSON without NaN, the output-folder check."""

from __future__ import annotations

import json
import os
import stat

import numpy as np
import pytest

from fri_mpc.errors import ConfigError
from fri_mpc.io import atomic_write_text, current_umask, prepare_output_dir, write_json


@pytest.fixture
def umask():
    """Set a umask for one test and restore the previous one afterwards."""
    old = os.umask(0o022)
    os.umask(old)

    def set_(mask: int) -> None:
        os.umask(mask)

    yield set_
    os.umask(old)


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o077, 0o002])
def test_written_files_follow_the_umask(tmp_path, umask, mask):
    """A file is created 0o666 & ~umask, like open(): 0o644 under 0o022, 0o640 under 0o027, not mkstemp's 0o600."""
    umask(mask)
    path = tmp_path / "metrics.json"
    atomic_write_text(path, "{}\n")
    assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask
    # the same rule as a plain open() of a new file, the reference any other program follows
    with open(tmp_path / "plain.txt", "w") as fh:
        fh.write("x")
    assert stat.S_IMODE(path.stat().st_mode) == stat.S_IMODE((tmp_path / "plain.txt").stat().st_mode)


def test_current_umask_reads_without_changing_it(umask):
    """current_umask returns the mask that was set, and the mask is unchanged afterwards."""
    umask(0o037)
    assert current_umask() == 0o037
    assert current_umask() == 0o037  # reading twice: the first read did not alter it


def test_atomic_write_leaves_no_temporary_file(tmp_path):
    """After a write only the target exists in the folder (the temporary file was renamed into place)."""
    atomic_write_text(tmp_path / "a.txt", "hello")
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]
    assert (tmp_path / "a.txt").read_text() == "hello"


def test_write_json_turns_non_finite_into_null(tmp_path):
    """NaN and inf become null (valid JSON); numpy scalars and arrays become plain numbers and lists."""
    write_json(tmp_path / "m.json", {"a": float("nan"), "b": np.float64(1.5), "c": np.arange(3), "d": np.inf,
                                     "e": np.bool_(True)})
    assert json.loads((tmp_path / "m.json").read_text()) == {"a": None, "b": 1.5, "c": [0, 1, 2], "d": None, "e": True}


def test_prepare_output_dir_creates_nested_folders(tmp_path):
    """A missing folder (and its parents) is created; an existing one is accepted as it is."""
    out = prepare_output_dir(tmp_path / "a" / "b")
    assert out.is_dir()
    assert prepare_output_dir(out) == out
    assert list(out.iterdir()) == []  # the write probe leaves nothing behind


def test_prepare_output_dir_refuses_an_existing_file(tmp_path):
    """An existing file given as the folder is refused, naming the option and the path."""
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ConfigError, match=r"^--out = .*file.*not an existing file"):
        prepare_output_dir(f)


def test_prepare_output_dir_refuses_a_path_through_a_file(tmp_path):
    """A folder below a file cannot be created (ENOTDIR): refused as a ValueError naming the option."""
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(ValueError, match=r"^--out = .*can be created"):
        prepare_output_dir(f / "sub", "--out")


def test_check_output_dir_creates_nothing(tmp_path):
    """The early check accepts a missing folder under a writable one without creating it, and refuses a file."""
    from fri_mpc.io import check_output_dir

    assert check_output_dir(tmp_path / "new" / "deeper") == tmp_path / "new" / "deeper"
    assert not (tmp_path / "new").exists()
    (tmp_path / "f").write_text("x")
    with pytest.raises(ConfigError, match=r"^--out = .*f/sub.*is a file"):
        check_output_dir(tmp_path / "f" / "sub")
