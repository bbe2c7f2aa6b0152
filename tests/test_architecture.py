"""The architecture is stated once: the import-linter contract, drawn in docs/ARCHITECTURE.md, run by CI."""

from __future__ import annotations

import re
import sys
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def _contract_layers() -> list[str]:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (layers,) = [c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    return list(layers["layers"])


def _names(layers: list[str]) -> set[str]:
    return {name.strip().strip("()") for layer in layers for name in layer.split("|")}


def test_every_module_of_the_package_is_on_a_layer() -> None:
    children = {
        path.stem if path.is_file() else path.name
        for path in (ROOT / "smc").iterdir()
        if (path.suffix == ".py" and path.stem != "__init__") or (path / "__init__.py").is_file()
    }
    missing = children - _names(_contract_layers())
    assert not missing, f"put {sorted(missing)} on a layer of the contract in pyproject.toml and docs/ARCHITECTURE.md"


def test_the_architecture_page_draws_the_contract() -> None:
    page = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    drawn = re.search(r"```layers\n(.*?)```", page, flags=re.DOTALL)
    assert drawn, "docs/ARCHITECTURE.md has no ```layers block"
    assert drawn.group(1).splitlines() == _contract_layers()


def test_ci_runs_exactly_the_readme_test_command() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    commands = re.findall(r"^python3 -m venv \.venv && .*pytest -q$", readme, flags=re.MULTILINE)
    assert len(commands) == 1
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert commands[0] in ci
    for tool in ("ruff check", "mypy smc", "lint-imports"):
        assert tool in commands[0]
