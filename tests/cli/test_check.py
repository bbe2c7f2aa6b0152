"""`smc check`, `smc --version`, `smc --help`: outputs are part of the interface."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import click
import pytest
from click.testing import CliRunner

import smc
from smc.cli.main import COMMAND_MODULES, COMMAND_SUMMARIES, cli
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
    "syntax": str,
    "warnings": list,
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
        "syntax": "smc",
        "warnings": [],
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
    assert listed == set(COMMAND_MODULES) and "check" in listed


@pytest.mark.parametrize("name", sorted(COMMAND_MODULES))
def test_help_summaries_are_what_each_command_says(name: str) -> None:
    """`smc --help` lists summaries kept beside the command table: each must shorten as its command's help does."""
    command = cli.get_command(click.Context(cli), name)
    assert command is not None and not command.hidden and not command.deprecated
    listed = click.Command(name, help=COMMAND_SUMMARIES[name])
    for limit in (10, 30, 45, 65, 200):
        assert listed.get_short_help_str(limit) == command.get_short_help_str(limit)
    assert set(COMMAND_SUMMARIES) == set(COMMAND_MODULES)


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


# -- other tools' syntaxes, and their differences -------------------------------------------------------------------


@pytest.mark.parametrize(
    ("option", "header", "formula", "reading"),
    [
        ("spot", None, "X a & GFb", "WX a & G F b"),  # Spot's LTLf X is weak
        ("spot", None, "X[!] a", "X a"),
        (None, "spot", "X a", "WX a"),
        ("ltlf2dfa", None, "a -> b -> c", "(a -> b) -> c"),
        (None, "ltlf2dfa", "a R b U c", "(a R b) U c"),
        ("ltlf2dfa", "ltlf2dfa", "F(a & last)", "F (a & WX false)"),
        (None, None, "X a", "X a"),
        ("smc", None, "GFa", "G F a"),
    ],
)
def test_syntax_option_and_header(tmp_path: Path, option: str | None, header: str | None, formula: str,
                                  reading: str) -> None:
    path = tmp_path / "t.ltl"
    path.write_text((f"# syntax: {header}\n" if header else "") + formula + "\n")
    result = run("check", "--json", str(path), *(["--syntax", option] if option else []))
    assert result.exit_code == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["formula"] == reading and report["syntax"] == (option or header or "smc")


def test_header_and_option_must_agree(tmp_path: Path) -> None:
    path = tmp_path / "t.ltl"
    path.write_text("# name: t\n# syntax: spot\nX a\n")
    result = run("check", str(path), "--syntax", "ltlf2dfa")
    assert result.exit_code == 2
    assert result.stderr.splitlines()[0] == (
        f"smc: error: {path}:2: the file says '# syntax: spot' but syntax 'ltlf2dfa' was asked for"
    )
    path.write_text("# syntax: lydia\nX a\n")
    assert run("check", str(path)).stderr.startswith(
        f"smc: error: {path}:1: unknown syntax 'lydia'; expected one of smc, spot, ltlf2dfa"
    )


def test_warnings_go_to_stderr_and_into_the_json(tmp_path: Path) -> None:
    result = run("check", "-e", "a -> b -> c | X (G faLse)")
    assert result.exit_code == 0
    lines = result.stderr.splitlines()
    assert lines[0].startswith("smc: warning: <formula>:1:8: 'f1 -> f2 -> f3' groups differently in other tools")
    assert lines[1].startswith("smc: warning: <formula>:1:20: 'faLse' is a proposition here")
    report = json.loads(run("check", "--json", "-e", "a -> b -> c").stdout)
    assert report["warnings"] == [
        "<formula>:1:8: 'f1 -> f2 -> f3' groups differently in other tools: Spot (and smc's default syntax) "
        "reads f1 -> (f2 -> f3), ltlf2dfa and flloat read (f1 -> f2) -> f3; add parentheses"
    ]
    assert json.loads(run("check", "--json", str(COFFEE)).stdout)["warnings"] == []


def test_compile_and_run_take_the_syntax_too(tmp_path: Path) -> None:
    strong = json.loads(run("compile", "-e", "F (a & X b)", "--emit", "dfa").stdout)
    weak = json.loads(run("compile", "-e", "F (a & X b)", "--emit", "dfa", "--syntax", "spot").stdout)
    assert strong["formula"] == "F (a & X b)" and weak["formula"] == "F (a & WX b)"
    result = run("compile", "-e", "a -> b -> c", "--emit", "dfa")
    assert "groups differently in other tools" in result.stderr
    machine = tmp_path / "m.txt"
    machine.write_text("0\n[1]\n(0,1,'a',ConstantRewardFunction(1))\n(0,0,'!a',ConstantRewardFunction(0))\n")
    refused = run("compile", str(machine), "--syntax", "spot")
    assert refused.exit_code == 2 and "--syntax applies to task files" in refused.stderr


def test_a_command_loads_only_its_own_module() -> None:
    """``smc check`` must not pay for the learners, the runtime or the other commands' modules."""
    probe = (
        "import sys\n"
        "from smc.cli.main import cli\n"
        "try:\n"
        "    cli.main(['check', sys.argv[1]], prog_name='smc')\n"
        "except SystemExit as done:\n"
        "    assert done.code == 0, done.code\n"
        "heavy = [m for m in ('smc.cli.run', 'smc.cli.train', 'smc.cli.bench', 'smc.runtime', 'smc.skills',"
        " 'smc.baselines', 'gymnasium') if m in sys.modules]\n"
        "print(heavy, file=sys.stderr)\n"
        "sys.exit(1 if heavy else 0)\n"
    )
    task = Path(__file__).resolve().parents[2] / "tasks" / "office" / "coffee.ltl"
    result = subprocess.run([sys.executable, "-c", probe, str(task)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr


def test_help_loads_no_command() -> None:
    """``smc --help`` lists every command without importing one (nor numpy, rich, graphviz or the parser)."""
    probe = (
        "import io, sys\n"
        "from contextlib import redirect_stdout\n"
        "from smc.cli.main import COMMAND_MODULES, cli\n"
        "with redirect_stdout(io.StringIO()) as shown:\n"
        "    try:\n"
        "        cli.main(['--help'], prog_name='smc')\n"
        "    except SystemExit as done:\n"
        "        assert done.code == 0, done.code\n"
        "assert 'compile  Compile TASK' in shown.getvalue(), shown.getvalue()\n"
        "heavy = [m for m in (*COMMAND_MODULES.values(), 'numpy', 'rich', 'graphviz', 'networkx', 'yaml', 'dd', 'lark')"
        " if m in sys.modules]\n"
        "print(heavy, file=sys.stderr)\n"
        "sys.exit(1 if heavy else 0)\n"
    )
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
