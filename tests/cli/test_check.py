"""`smc check`, `smc --version`, `smc --help`: outputs are part of the interface."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

import smc
from smc.cli.main import cli
from smc.logic.parser import parse_formula

ROOT = Path(__file__).resolve().parents[2]
COFFEE = ROOT / "tasks" / "office" / "coffee.ltl"
TASK_FILES = sorted((ROOT / "tasks").glob("**/*.ltl"))


def run(*args: str, input: str | bytes | None = None):
    result = CliRunner().invoke(cli, list(args), input=input)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result


def test_text_report() -> None:
    result = run("check", str(COFFEE))
    assert result.exit_code == 0 and result.stderr == ""
    assert result.stdout.splitlines() == [
        "task          deliver coffee to the office without breaking decorations",
        "formula       F (coffee & X F office) & G !decoration",
        "propositions  coffee, office, decoration",
        "constraints   decoration",
        "class         neither",
        "  F (coffee & X F office): co-safe; it is a goal: the episode succeeds as soon as it is achieved.",
        "  G !decoration: safe; it is a safety conjunct: it is enforced until the task is achieved, "
        "and breaking it fails the episode.",
    ]


def test_text_report_without_headers() -> None:
    result = run("check", "-e", "F a")
    assert result.exit_code == 0
    assert result.stdout.splitlines()[:3] == ["formula       F a", "propositions  a", "class         co-safe"]
    assert "task" not in result.stdout and "constraints" not in result.stdout


def test_canonical_form_of_aliases() -> None:
    result = run("check", "-e", "<> (coffee /\\ () [] ~office)")
    assert result.stdout.splitlines()[0] == "formula       F (coffee & X G !office)"
    assert run("check", "-e", "true").stdout.splitlines()[1] == "propositions  (none)"


SCHEMA_FIELDS = {
    "schema": str,
    "file": str,
    "name": (str, type(None)),
    "env": (str, type(None)),
    "formula": str,
    "unicode": str,
    "propositions": list,
    "constraints": list,
    "class": str,
    "conjuncts": list,
    "explanation": str,
}


def test_json_report() -> None:
    result = run("check", "--json", str(COFFEE))
    assert result.exit_code == 0 and result.stderr == ""
    report = json.loads(result.stdout)
    assert set(report) == set(SCHEMA_FIELDS)
    for field, kind in SCHEMA_FIELDS.items():
        assert isinstance(report[field], kind), field
    assert report == {
        "schema": "smc.check/1",
        "file": str(COFFEE),
        "name": "deliver coffee to the office without breaking decorations",
        "env": "office",
        "formula": "F (coffee & X F office) & G !decoration",
        "unicode": "◇(coffee ∧ ○◇office) ∧ □¬decoration",
        "propositions": ["coffee", "office", "decoration"],
        "constraints": ["decoration"],
        "class": "neither",
        "conjuncts": [
            {"formula": "F (coffee & X F office)", "class": "co-safe",
             "meaning": "is a goal: the episode succeeds as soon as it is achieved"},
            {"formula": "G !decoration", "class": "safe",
             "meaning": "is a safety conjunct: it is enforced until the task is achieved, "
                        "and breaking it fails the episode"},
        ],
        "explanation": "`F (coffee & X F office)` is a goal: the episode succeeds as soon as it is achieved. "
                       "`G !decoration` is a safety conjunct: it is enforced until the task is achieved, "
                       "and breaking it fails the episode.",
    }


@pytest.mark.parametrize("path", TASK_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_shipped_task_checks(path: Path) -> None:
    report = json.loads(run("check", "--json", str(path)).stdout)
    formula = parse_formula(report["formula"])
    assert parse_formula(report["unicode"]) is formula
    assert report["class"] in {"propositional", "co-safe", "safe", "neither"}
    assert all(c["class"] in {"propositional", "co-safe", "safe", "neither"} for c in report["conjuncts"])
    assert set(report["constraints"]) <= set(report["propositions"])
    assert report["name"] and report["env"]


def test_formula_option_and_stdin() -> None:
    by_option = json.loads(run("check", "--json", "-e", "F a & G !b").stdout)
    by_stdin = json.loads(run("check", "--json", "-", input="# name: s\nF a & G !b\n").stdout)
    assert by_option["file"] == "<formula>" and by_option["name"] is None
    assert by_stdin["file"] == "<stdin>" and by_stdin["name"] == "s"
    assert by_option["formula"] == by_stdin["formula"] == "F a & G !b"
    assert by_option["class"] == "neither"


@pytest.mark.parametrize("args", [["check"], ["check", str(COFFEE), "-e", "F a"]])
def test_exactly_one_input(args: list[str]) -> None:
    result = run(*args)
    assert result.exit_code == 2
    assert result.stderr == "smc: error: give exactly one of TASK or --formula\n"


def test_version() -> None:
    result = run("--version")
    assert result.exit_code == 0 and result.stdout == f"smc {smc.__version__}\n"


def test_help_lists_every_command() -> None:
    result = run("--help")
    assert result.exit_code == 0
    commands = result.stdout.split("Commands:", 1)[1]
    listed = {line.split()[0] for line in commands.splitlines() if line.strip()}
    assert listed == set(cli.commands) and "check" in listed


def test_check_help() -> None:
    result = run("check", "--help")
    assert result.exit_code == 0
    assert "--json" in result.stdout and "--formula" in result.stdout and "smc.check/1" in result.stdout


def test_real_process() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "smc", "check", "--json", str(COFFEE)], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0 and result.stderr == ""
    assert json.loads(result.stdout)["schema"] == "smc.check/1"
