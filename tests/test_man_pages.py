"""The man pages render cleanly, every command has one, and they document what the code does."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from smc.cli.main import COMMAND_MODULES
from smc.logic.parser import parse_formula
from smc.logic.report import check_report
from smc.logic.taskfile import read_task

ROOT = Path(__file__).resolve().parents[1]
MAN = ROOT / "man"
PAGES = sorted(p for p in MAN.glob("*.[1-9]"))

needs_groff = pytest.mark.skipif(shutil.which("groff") is None, reason="groff is not installed")


@needs_groff
@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_page_renders_without_warnings(page: Path) -> None:
    result = subprocess.run(
        ["groff", "-man", "-Tutf8", "-ww", "-z", str(page)], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0 and result.stdout == "" and result.stderr == "", result.stderr


def test_the_overview_page_exists() -> None:
    assert (MAN / "smc.1").is_file()


@pytest.mark.parametrize("command", sorted(COMMAND_MODULES))
def test_every_command_has_a_page(command: str) -> None:
    page = MAN / f"smc-{command}.1"
    assert page.is_file(), f"`smc {command}` has no man page {page.relative_to(ROOT)}"
    assert page.read_text(encoding="utf-8").startswith(f".TH SMC\\-{command.upper()} 1 ")


def _render(page: Path) -> str:
    # -P-cbu: plain text, no overstriking for bold or underline
    result = subprocess.run(
        ["groff", "-man", "-Tutf8", "-P-cbu", str(page)], capture_output=True, text=True, check=True
    )
    return result.stdout


def _section(text: str, start: str, end: str) -> str:
    return text[text.index(start) : text.index(end, text.index(start))]


#: The operator table of smc(1), loosest first, with every spelling.
LEVELS = [
    ("implication", {"->": "->", "=>": "->", "→": "->", "<->": "<->", "<=>": "<->", "↔": "<->"}),
    ("or", {"|": "|", "||": "|", "\\/": "|", "∨": "|"}),
    ("exclusive or", {"xor": "xor", "^": "xor"}),
    ("and", {"&": "&", "&&": "&", "/\\": "&", "∧": "&"}),
    ("binary temporal", {"U": "U", "R": "R", "V": "R", "W": "W", "M": "M"}),
    ("prefix", {"!": "!", "~": "!", "¬": "!", "X": "X", "()": "X", "○": "X", "WX": "WX",
                "F": "F", "<>": "F", "◇": "F", "G": "G", "[]": "G", "□": "G"}),
]
CONSTANTS = {"true": "true", "1": "true", "⊤": "true", "false": "false", "0": "false", "⊥": "false"}


def _tokens(text: str) -> set[str]:
    return {word.strip(",;.") for word in text.split()} | set(text.split())


@needs_groff
def test_operator_table_matches_the_parser() -> None:
    text = _section(_render(MAN / "smc.1"), "Operators", "Meaning on finite traces")
    positions = []
    for heading, spellings in LEVELS:
        match = re.search(rf"^\s+\d\.\s+{heading}\b", text, flags=re.MULTILINE)
        assert match, f"no level '{heading}' in the operator table"
        positions.append(match.start())
        paragraph = text[match.start() : text.find("\n\n", match.start())]
        for spelling, canonical in spellings.items():
            assert spelling in _tokens(paragraph), f"{spelling!r} is not documented under '{heading}'"
            if heading == "prefix":
                assert parse_formula(f"{spelling} a") is parse_formula(f"{canonical} a")
            else:
                assert parse_formula(f"a {spelling} b") is parse_formula(f"a {canonical} b")
    assert positions == sorted(positions), "levels are not listed loosest first"
    for spelling, canonical in CONSTANTS.items():
        assert spelling in _tokens(text), f"constant {spelling!r} is not documented"
        assert parse_formula(spelling) is parse_formula(canonical)


@needs_groff
def test_overview_sections() -> None:
    text = _render(MAN / "smc.1")
    for heading in ("SYNOPSIS", "COMMANDS", "TASK FILES", "THE TASK LANGUAGE", "EXIT STATUS", "FILES", "SEE ALSO"):
        assert re.search(rf"^{heading}$", text, flags=re.MULTILINE), heading
    for header in ("# name:", "# env:", "# constraints:"):
        assert header in text
    statuses = _section(text, "EXIT STATUS", "FILES")
    assert all(re.search(rf"^\s+{n}\s", statuses, flags=re.MULTILINE) for n in "012")
    assert "GFa is G F a" in " ".join(text.split())
    for heading in ("SYNTAXES", "WARNINGS"):
        assert re.search(rf"^{heading}$", text, flags=re.MULTILINE), heading
    commands = _section(text, "COMMANDS", "OPTIONS")
    for command in COMMAND_MODULES:
        assert re.search(rf"^\s+{command}\b", commands, flags=re.MULTILINE), (
            f"smc(1) does not list `smc {command}`: add it under COMMANDS in man/smc.1"
        )


@needs_groff
def test_check_page_documents_the_json_schema() -> None:
    text = _render(MAN / "smc-check.1")
    schema = _section(text, "JSON OUTPUT (schema smc.check/1)", "EXIT STATUS")
    report = check_report(read_task(ROOT / "tasks" / "office" / "coffee.ltl"))
    # tags of the field list start at column 8 (nested ones at 15), body text further in
    fields = re.findall(r"^ {7}(\w+)(?: |$)", schema, flags=re.MULTILINE)
    assert [f for f in fields if f in report] == list(report), "fields missing or out of order"
    nested = re.findall(r"^ {14}(\w+)(?: |$)", schema, flags=re.MULTILINE)
    assert set(report["conjuncts"][0]) <= set(nested)
    # The example in the page is the real output, compacted.
    assert f'"unicode": "{report["unicode"]}"' in schema
    assert f'"formula": "{report["formula"]}"' in schema


def test_office_long_coffee_rule_is_the_one_the_env_implements() -> None:
    # OfficeLong hands out a cup only once the mail round is over
    # (test_office_variants.test_coffee_waits_for_the_mail_round); the page
    # used to say any coffee visit while someone waits takes one.
    text = (MAN / "smc-envs.7").read_text()
    section = text[text.index(".SS smc/OfficeLong"): text.index(".SS smc/OfficeSink")]
    rule = " ".join(section[section.index("entering a coffee cell"):].split())
    assert rule.startswith("entering a coffee cell with no cup in hand, while someone wants coffee and all the mail is delivered")
