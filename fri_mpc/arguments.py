"""Command-line arguments refused in one line: the parser of ``fri-mpc`` and of the repository's scripts.

argparse prints its usage block above an error; every refusal of the
project is one line naming the option, the value and what was expected, with
exit code 2 (:class:`OneLineParser`). :func:`check_output_file` refuses a
``--json`` (or other output file) path before any work, as
:func:`fri_mpc.io.check_output_dir` does for a folder.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .errors import ConfigError
from .io import check_output_dir
from .paths import path_kind

#: the exit code of every refusal
EXIT_REFUSED = 2


class OneLineParser(argparse.ArgumentParser):
    """argparse's parser whose refusals are one line (no usage block), exit code 2.

    Its sub-commands' parsers are of the same class (argparse makes them with ``type(self)``).
    """

    def error(self, message: str):
        self.exit(EXIT_REFUSED, f"{self.prog}: option refused: {' '.join(message.split())} (see {self.prog} --help)\n")


def check_output_file(path: str | Path, key: str = "--json") -> Path:
    """Refuse an output file that cannot be written (a folder, a parent that cannot be made), creating nothing."""
    p = Path(path)
    if not str(path).strip() or path_kind(p, key) == "dir":
        raise ConfigError(key, str(path), "a file name (not a folder)")
    try:
        check_output_dir(p.parent, key)
    except ConfigError as exc:  # the refusal names the path given, not its folder
        raise ConfigError(key, str(path), exc.expected) from None
    return p


def check_number(key: str, value: float, low: float, high: float, what: str = "a number") -> None:
    """Refuse ``value`` outside ``[low, high]`` (NaN included) as ``key``."""
    if not (low <= value <= high):
        raise ConfigError(key, value, f"{what} in [{_text(low)}, {_text(high)}]")


def _text(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:g}"
