"""A path the user gave, looked up once: a folder, a file, something else, or nothing there.

``Path.exists()`` / ``is_file()`` / ``is_dir()`` answer False for a path
that is not there, but raise ``OSError`` for one the system will not look up
at all (a name longer than the file system allows, a loop of symbolic
links, no permission to search a parent). Every check of a path from the
command line or a configuration file goes through :func:`path_kind`, which
turns those into the one-line refusal of bad input.
"""

from __future__ import annotations

import errno
import os
import stat
from pathlib import Path
from typing import Literal

from .errors import ConfigError

#: what the system says of a path that is simply not there (a parent that is a file included)
_NOT_THERE = (errno.ENOENT, errno.ENOTDIR)


def path_kind(path: str | Path, key: str) -> Literal["dir", "file", "other", "missing"]:
    """``"dir"``, ``"file"`` (a regular file), ``"other"`` (a device, a socket, ...) or ``"missing"``.

    A path the system refuses to look up is refused as ``key``, naming the
    path and the system's reason (``ConfigError``, a ``ValueError``).
    """
    try:
        mode = os.stat(path).st_mode
    except OSError as exc:
        if exc.errno in _NOT_THERE:
            return "missing"
        raise ConfigError(key, str(path), f"a path this system can look up ({exc.strerror or exc})") from None
    except ValueError:  # an embedded NUL byte
        raise ConfigError(key, str(path), "a path without NUL characters") from None
    if stat.S_ISDIR(mode):
        return "dir"
    return "file" if stat.S_ISREG(mode) else "other"
