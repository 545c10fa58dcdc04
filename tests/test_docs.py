"""The documents the code cites exist, and every cited section of docs/formulation.md is there."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FORMULATION = ROOT / "docs" / "formulation.md"


def _headings() -> dict[int, str]:
    """Section number -> heading text of docs/formulation.md (``## N. Heading``)."""
    out = {}
    for line in FORMULATION.read_text().splitlines():
        m = re.match(r"^## (\d+)\. (.+)$", line)
        if m:
            out[int(m.group(1))] = m.group(2).strip()
    return out


def _tracked_text_files() -> list[Path]:
    names = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    return [ROOT / n for n in names if n.endswith((".py", ".toml", ".md")) and (ROOT / n).is_file()]


def test_every_cited_section_exists_with_its_heading():
    """'docs/formulation.md, section N (Heading)' anywhere in the repository names a section that exists."""
    headings = _headings()
    assert len(headings) >= 14
    cited = 0
    pattern = re.compile(r"docs/formulation\.md,\s+sections?\s+(\d+)(?:\s*\(([^)]*)\)|,\s*([A-Z][a-z ]+[a-z]))?")
    for path in _tracked_text_files():
        text = " ".join(path.read_text(errors="replace").split())  # citations may wrap across lines
        for m in pattern.finditer(text):
            n = int(m.group(1))
            assert n in headings, f"{path.relative_to(ROOT)} cites section {n}, which docs/formulation.md lacks"
            named = (m.group(2) or m.group(3) or "").strip()
            if named and named != "heading":  # 'section N (heading)' is the pattern's own description
                assert headings[n].startswith(named) or named.startswith(headings[n][:12]), (
                    f"{path.relative_to(ROOT)} cites section {n} as {named!r}; its heading is {headings[n]!r}")
            cited += 1
    assert cited >= 10  # the code and configs do cite it


#: a path inside the repository as the docs and docstrings cite it: a top-level folder, then a name
CITED_PATH = re.compile(r"(?<![\w./\\-])((?:fri_mpc|ude|docs|benchmarks|configs|examples|tests)/[\w./-]*\w)(?![\w\\])")  # not a regex's "docs/formulation\.md"


def test_every_repository_path_the_files_cite_exists():
    """Each ``fri_mpc/...``, ``docs/...``, ``configs/...`` (etc.) path named in a tracked file is a file or folder.

    A renamed or split module leaves its old path in docstrings and the README;
    this names the file that still cites it. (The first release's version of
    this test guarded a phrase nobody writes.)
    """
    cited, missing = 0, []
    for path in _tracked_text_files():
        for m in CITED_PATH.finditer(path.read_text(errors="replace")):
            ref = m.group(1).rstrip(".")
            cited += 1
            if not (ROOT / ref).exists():
                missing.append(f"{path.relative_to(ROOT)} cites {ref}")
    assert cited >= 100  # the README, docs and docstrings do cite paths
    assert not missing, "; ".join(missing)
