"""fri_mpc.paths.path_kind: what a user's path is, and a refusal for one the system will not look up."""

from __future__ import annotations

import pytest

from fri_mpc.errors import ConfigError
from fri_mpc.paths import path_kind


def test_each_kind_of_path(tmp_path):
    """A folder, a regular file, a device (/dev/null), nothing there, and a path through a file (ENOTDIR)."""
    f = tmp_path / "f.toml"
    f.write_text("")
    assert path_kind(tmp_path, "k") == "dir"
    assert path_kind(f, "k") == "file"
    assert path_kind("/dev/null", "k") == "other"
    assert path_kind(tmp_path / "none", "k") == "missing"
    assert path_kind(f / "below", "k") == "missing"  # a parent that is a file: not there, as Path.exists() says


def test_a_name_the_system_refuses_is_bad_input_named_by_its_key(tmp_path):
    """255 bytes is the longest name Linux file systems take: 300 makes os.stat raise ENAMETOOLONG."""
    with pytest.raises(ConfigError) as err:
        path_kind(tmp_path / ("a" * 300), "--out")
    assert err.value.name == "--out" and "File name too long" in str(err.value)
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    with pytest.raises(ConfigError):  # ELOOP: a symbolic link to itself
        path_kind(loop, "--out")
