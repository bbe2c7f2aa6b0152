"""Every ``Example:`` in the package's docstrings runs as written.

The modules are found, not listed, so a new example is tested the day it is
written. Examples run in a scratch directory (some save pictures) that sees
the repository's ``tasks/`` (some read a task file by its relative path).
"""

from __future__ import annotations

import doctest
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _modules_with_examples() -> list[str]:
    found = []
    for path in sorted((ROOT / "smc").rglob("*.py")):
        if ">>>" in path.read_text(encoding="utf-8"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            found.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return found


MODULES = _modules_with_examples()


def test_examples_are_found() -> None:
    assert {"smc.pipeline", "smc.runtime.execute", "smc.envs", "smc.logic.parser"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "tasks").symlink_to(ROOT / "tasks")
    monkeypatch.chdir(tmp_path)
    results = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert results.failed == 0
    assert results.attempted > 0


def _resolves(name: str) -> bool:
    parts = name.split(".")
    for i in range(len(parts), 0, -1):
        try:
            target: object = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attribute in parts[i:]:
            fields = getattr(target, "__dataclass_fields__", {})
            if attribute in fields:
                return attribute == parts[-1]
            if not hasattr(target, attribute):
                return False
            target = getattr(target, attribute)
        return True
    return False


def test_every_reference_in_the_package_points_at_something_real() -> None:
    # Dotted smc names (not schema names such as smc.dfa/1) and docs/ pages.
    broken = []
    for path in sorted((ROOT / "smc").rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        for match in re.finditer(r"(?<!['\"])\bsmc(?:\.[A-Za-z_]\w*)+(?![\w/-])", text):
            if not _resolves(match.group(0)):
                broken.append(f"{path.relative_to(ROOT)}: {match.group(0)}")
        for page in re.findall(r"\bdocs/[\w-]+\.md\b", text):
            if not (ROOT / page).is_file():
                broken.append(f"{path.relative_to(ROOT)}: {page}")
        for page in re.findall(r"(?<![/\w])[A-Z]+\.md\b", text):
            if not (ROOT / page).is_file():
                broken.append(f"{path.relative_to(ROOT)}: {page} is not a path in this repository (docs/{page}?)")
    assert not broken, broken
