"""``smc compile``: formats, inputs, errors and exit statuses, as a user meets them."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from smc.automata import translate
from smc.automata.hoa import to_hoa
from smc.cli.main import cli
from smc.documents import Source
from smc.logic.parser import parse_formula
from smc.machines import reward_machine
from smc.machines.formats import dump_dfa, dump_reward_machine

ROOT = Path(__file__).resolve().parents[2]
COFFEE = ROOT / "tasks" / "office" / "coffee.ltl"
TASK = "F (coffee & X F office) & G !decoration"


def run(*args: str, input: str | None = None):
    return CliRunner().invoke(cli, ["compile", *args], input=input, catch_exceptions=False)


@pytest.fixture
def coffee(tmp_path):
    path = tmp_path / "coffee.ltl"
    path.write_text(f"# name: coffee\n{TASK}\n")
    return path


def test_rm_json(coffee):
    result = run(str(coffee), "--emit", "rm")
    assert result.exit_code == 0 and result.stderr == ""
    machine = reward_machine(translate(parse_formula(TASK)))
    assert result.stdout == dump_reward_machine(machine, source=Source(coffee.read_text(), str(coffee)))


def test_dfa_json_carries_provenance(coffee):
    result = run(str(coffee), "--emit", "dfa")
    document = json.loads(result.stdout)
    assert document["schema"] == "smc.dfa/1"
    assert document["source"]["file"] == str(coffee)
    assert document["edges"][:3] == [
        {"from": 0, "to": 0, "label": "!coffee & !decoration"},
        {"from": 0, "to": 1, "label": "coffee & !decoration"},
        {"from": 0, "to": 3, "label": "decoration"},
    ]


@pytest.mark.parametrize(
    "emit, suffix, check",
    [
        ("dfa", ".hoa", lambda text: text == to_hoa(translate(parse_formula(TASK)))),
        ("dfa", ".yaml", lambda text: text.startswith("schema: smc.dfa/1\n")),
        ("dfa", ".dot", lambda text: text.startswith("digraph dfa {")),
        ("rm", ".txt", lambda text: text.startswith("0 # initial state\n[2] # terminal states\n")),
        ("rm", ".yml", lambda text: text.startswith("schema: smc.reward-machine/1\n")),
        ("rm", ".gv", lambda text: "office & !decoration / 1" in text),
        ("rm", "", lambda text: json.loads(text)["schema"] == "smc.reward-machine/1"),  # no suffix: JSON
    ],
)
def test_format_follows_the_output_suffix(coffee, tmp_path, emit, suffix, check):
    out = tmp_path / f"result{suffix}"
    result = run(str(coffee), "--emit", emit, "-o", str(out))
    assert result.exit_code == 0 and result.stdout == ""
    assert check(out.read_text())


def test_formula_option_and_stdin_agree():
    by_option = run("-e", TASK, "--emit", "dfa", "--format", "hoa").stdout
    by_stdin = run("-", "--emit", "dfa", "--format", "hoa", input=TASK + "\n").stdout
    assert by_option == by_stdin == to_hoa(translate(parse_formula(TASK)))


def _one_line_error(result, status: int = 2) -> str:
    assert result.exit_code == status, result.output
    assert "Traceback" not in result.output
    first = result.stderr.splitlines()[0]
    assert first.startswith("smc: error: ")
    return first


def test_unachievable_task_fails_and_writes_nothing(tmp_path):
    out = tmp_path / "never.json"
    line = _one_line_error(run("-e", "F a & G !a", "-o", str(out)))
    assert "can never be achieved" in line
    assert not out.exists() and list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("emit", ["dfa", "rm"])
def test_unachievable_task_exports_the_empty_automaton_with_a_warning(emit, tmp_path):
    # As MONA and Spot do: one rejecting state looping on every letter.
    out = tmp_path / f"never.{emit}.json"
    result = run("-e", "F a & G !a", "--emit", emit, "-o", str(out))
    assert result.exit_code == 0
    assert result.stderr == (
        "smc: warning: <formula>: the task can never be achieved: no finite trace satisfies it; "
        "the automaton accepts nothing\n"
    )
    document = json.loads(out.read_text())
    assert document["states"] == 1 and document["accepting"] == []
    assert [(e["from"], e["to"], e["label"]) for e in document["edges"]] == [(0, 0, "true")]


def test_unachievable_task_as_rm_txt_loops_without_reward():
    result = run("-e", "F a & G !a", "--emit", "rm", "--format", "rm-txt")
    assert result.exit_code == 0
    assert result.stdout == "0 # initial state\n[] # terminal states\n(0,0,'True',ConstantRewardFunction(0))\n"


def test_trivial_task_warns():
    result = run("-e", "a | !a")
    assert result.exit_code == 0
    assert "smc: warning: <formula>: the task is achieved by any first step" in result.stderr


def test_parse_error_has_a_caret(tmp_path):
    bad = tmp_path / "bad.ltl"
    bad.write_text("F (coffee &\n")
    result = run(str(bad))
    line = _one_line_error(result)
    assert line.startswith(f"smc: error: {bad}:")
    assert "^" in result.stderr


def test_state_limit_is_an_input_error():
    line = _one_line_error(run("-e", " & ".join(f"F p{i}" for i in range(10)), "--max-states", "50"))
    assert "more than 50 states" in line


@pytest.mark.parametrize(
    "args, message",
    [
        (["--emit", "dfa", "--format", "rm-txt"], "--emit dfa cannot be written as rm-txt"),
        (["--emit", "rm", "--format", "hoa"], "--emit rm cannot be written as hoa"),
        (["--emit", "rm", "-o", "x.hoa"], "--emit rm cannot be written as hoa"),
    ],
)
def test_impossible_format_combinations(args, message):
    assert message in _one_line_error(run("-e", TASK, *args))


def test_missing_file_and_no_input(tmp_path):
    assert "no such file" in _one_line_error(run(str(tmp_path / "nope.ltl")))
    assert "exactly one of TASK or --formula" in _one_line_error(run())


RM_TXT = """0 # initial state
[2] # terminal state
(0,0,'!f&!n',ConstantRewardFunction(0))
(0,1,'f&!n',ConstantRewardFunction(0))
(1,1,'!g&!n',ConstantRewardFunction(0))
(1,2,'g&!n',ConstantRewardFunction(1))
"""


def test_rm_txt_input_is_completed_with_warnings(tmp_path):
    path = tmp_path / "t1.txt"
    path.write_text(RM_TXT)
    result = run(str(path), "--emit", "rm", "--format", "rm-txt")
    assert result.exit_code == 0
    assert result.stderr.count("smc: warning:") == 2 and "no edge for 'n'" in result.stderr
    assert "(1,3,'n',ConstantRewardFunction(0))" in result.stdout
    assert "smc.dfa/1" not in result.stdout
    line = _one_line_error(run(str(path), "--emit", "dfa"))
    assert "this input is a reward machine" in line


def test_overlapping_rm_txt_lines_are_read_first_match_with_a_warning(tmp_path):
    path = tmp_path / "overlap.txt"
    path.write_text(RM_TXT + "(0,2,'f',ConstantRewardFunction(1))\n")
    result = run(str(path), "--emit", "rm", "--format", "rm-txt")
    assert result.exit_code == 0
    assert (f"smc: warning: {path}:7: lines 4 and 7 both leave state 0 on 'f & !n'; line 4 takes those letters "
            "(the first matching line wins, as in the reward-machines code)") in result.stderr.splitlines()


def test_bad_rm_txt_names_file_and_line(tmp_path):
    path = tmp_path / "bad.txt"
    path.write_text(RM_TXT + "(0,2,'f|',ConstantRewardFunction(1))\n")
    line = _one_line_error(run(str(path)))
    assert line == f"smc: error: {path}:7:9: expected a proposition, True or False in the label, found the end of the label"


def test_machine_files_convert(tmp_path):
    dfa = translate(parse_formula(TASK))
    path = tmp_path / "coffee.dfa.json"
    path.write_text(dump_dfa(dfa))
    result = run(str(path), "--emit", "rm", "--format", "rm-txt")
    assert result.exit_code == 0 and result.stdout.startswith("0 # initial state\n[2] #")
    assert run(str(path), "--emit", "dfa").stdout == dump_dfa(dfa)
    rm_path = tmp_path / "coffee.rm.json"
    rm_path.write_text(dump_reward_machine(reward_machine(dfa)))
    assert "--repeat applies to tasks" in _one_line_error(run(str(rm_path), "--repeat"))
    path.write_text(dump_dfa(dfa).replace('"initial": 0', '"initial": 7'))
    assert "initial: state 7 is out of range" in _one_line_error(run(str(path)))


def test_repeat_flag():
    document = json.loads(run("-e", TASK, "--repeat", "--emit", "rm").stdout)
    assert document["repeat"] is True and document["terminal"] == [2] and document["accepting"] == []


def test_bytes_are_reproducible_across_processes(tmp_path):
    outputs = set()
    for seed in ("0", "1", "77"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        done = subprocess.run(
            [sys.executable, "-m", "smc", "compile", str(COFFEE), "--emit", "dfa"],
            capture_output=True, text=True, env=env, check=True, cwd=tmp_path,
        )
        outputs.add(done.stdout)
    assert len(outputs) == 1


def test_paper_tasks_compile():
    for path in sorted((ROOT / "tasks").rglob("*.ltl")):
        result = run(str(path), "--emit", "rm", "--format", "rm-txt" if path.parent.name != "office-long" else "json")
        assert result.exit_code == 0, (path, result.stderr)

