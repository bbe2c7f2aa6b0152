"""What the repository says about itself stays true for a reader who has only the repository.

A tracker's issue numbers mean nothing to someone reading a clone, and a
sentence about what smc "does not have yet" goes stale the day it gains it.
These checks read the words the way a newcomer meets them: the README, the
man pages, the docs, the task files, the benchmarks and the tests.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Where the repository speaks to its readers (the package, its tests and benchmarks, the docs and tasks).
READ_BY_PEOPLE = ("smc", "tests", "benchmarks", "docs", "man", "tasks", "grammars", "README.md", ".ci")

#: A citation of a tracker entry: "issue 12", "issues 4 and 5", "issue #3".
TRACKER_CITATION = re.compile(r"\bissues? #?\d+", re.IGNORECASE)


def _texts() -> list[Path]:
    found: list[Path] = []
    for name in READ_BY_PEOPLE:
        path = ROOT / name
        candidates = [path] if path.is_file() else sorted(path.rglob("*"))
        found += [p for p in candidates if p.is_file() and p.suffix != ".pyc" and "__pycache__" not in p.parts]
    return found


def _text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:  # a picture, an array file
        return ""


def test_no_file_cites_a_tracker_number() -> None:
    here = Path(__file__).resolve()
    cited = [
        f"{path.relative_to(ROOT)}:{text.count(chr(10), 0, match.start()) + 1}: {match.group()}"
        for path in _texts()
        if path.resolve() != here
        for text in [_text(path)]
        for match in TRACKER_CITATION.finditer(text)
    ]
    assert cited == []


@pytest.mark.parametrize("env", ["moving-targets", "safety-gym"])
def test_task_files_do_not_say_their_env_is_missing(env: str) -> None:
    """A task file for an env smc registers must not tell the reader smc lacks it."""
    from smc.envs import SHORT_NAMES

    assert env in SHORT_NAMES
    for path in sorted((ROOT / "tasks" / env).glob("*.ltl")):
        header = _text(path).lower()
        assert "predates" not in header and "does not have" not in header, path


def test_the_readme_gives_the_shipped_network_bundles_true_size() -> None:
    """The README quotes the moving-targets bundle's size; it must be the shipped one's, to the KiB."""
    from smc.skills import default_bundle

    folder = Path(default_bundle("moving-targets"))
    kib = sum(p.stat().st_size for p in folder.iterdir()) / 1024
    quoted = re.search(r"for `moving-targets` \((\d+) KiB", (ROOT / "README.md").read_text(encoding="utf-8"))
    assert quoted is not None, "the README no longer quotes the moving-targets bundle's size"
    assert int(quoted.group(1)) == round(kib)
