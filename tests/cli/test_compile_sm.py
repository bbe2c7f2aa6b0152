"""``smc compile`` emitting skill machines, and ``smc viz`` for skill machines, bundles and envs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from smc.cli.main import cli
from smc.machines.skill import load_skill_machine, parse_skill_machine
from smc.pipeline import compile_task

ROOT = Path(__file__).resolve().parents[2]
TASKS = ROOT / "tasks"
COFFEE = TASKS / "office" / "coffee.ltl"
ROBUST = TASKS / "office-sink" / "office-until-coffee.ltl"


def run(*args: str):
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_default_emit_is_the_skill_machine():
    result = run("compile", str(COFFEE))
    assert result.exit_code == 0, result.stderr
    sm = parse_skill_machine(json.loads(result.stdout))
    assert sm == compile_task(COFFEE)
    assert str(sm.skill(sm.initial)) == "coffee & !decoration & !@decoration"


def test_output_file_round_trips_and_is_deterministic(tmp_path):
    first, second = tmp_path / "a.sm.json", tmp_path / "b.sm.yaml"
    assert run("compile", str(COFFEE), "-o", str(first)).exit_code == 0
    assert run("compile", str(COFFEE), "-o", str(second)).exit_code == 0
    assert load_skill_machine(first) == load_skill_machine(second) == compile_task(COFFEE)
    again = run("compile", str(COFFEE)).stdout
    assert first.read_text() == again


def test_env_alphabet_fixes_the_robustness_task():
    blind = parse_skill_machine(json.loads(run("compile", str(ROBUST)).stdout))
    assert str(blind.state_plan(blind.initial).sigma_p) == "office & coffee"
    result = run("compile", str(ROBUST), "--env", "office-sink")
    assert result.exit_code == 0, result.stderr
    aware = parse_skill_machine(json.loads(result.stdout))
    assert str(aware.state_plan(aware.initial).sigma_p) == "!office & coffee"
    assert aware.plan.alphabet is not None
    assert all(letter <= {"office", "coffee"} for letter in aware.plan.alphabet)


def test_alphabet_file(tmp_path):
    alphabet = tmp_path / "alphabet.json"
    alphabet.write_text(json.dumps([[], ["coffee"], ["office"], ["decoration"]]))
    result = run("compile", str(ROBUST), "--alphabet", str(alphabet))
    assert result.exit_code == 0, result.stderr
    sm = parse_skill_machine(json.loads(result.stdout))
    assert str(sm.state_plan(sm.initial).sigma_p) == "!office & coffee"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("[[\"coffee\"], ", "alphabet.json:1:"),
        ("[[\"coffee\"], 3]", "alphabet.json: [1]: expected a list of proposition names"),
        ("{}", "alphabet.json: an alphabet is a non-empty JSON list"),
    ],
)
def test_malformed_alphabet_files(tmp_path, content, message):
    alphabet = tmp_path / "alphabet.json"
    alphabet.write_text(content)
    result = run("compile", str(COFFEE), "--alphabet", str(alphabet))
    assert result.exit_code == 2
    assert message in result.stderr and "Traceback" not in result.stderr


def test_alphabet_that_makes_the_task_impossible(tmp_path):
    alphabet = tmp_path / "alphabet.json"
    alphabet.write_text(json.dumps([[], ["coffee"], ["decoration"]]))
    out = tmp_path / "never.sm.json"
    result = run("compile", str(COFFEE), "--alphabet", str(alphabet), "-o", str(out))
    assert result.exit_code == 2
    assert "task cannot be achieved with the given alphabet: state 0" in result.stderr
    assert not out.exists()


def test_unknown_proposition_for_the_env():
    result = run("compile", "-e", "F tea & F coffee", "--env", "office")
    assert result.exit_code == 2
    assert "proposition 'tea' does not exist in env office" in result.stderr
    assert "coffee, mail, office, decoration" in result.stderr


def test_unknown_constraint():
    result = run("compile", str(COFFEE), "--constraints", "blue")
    assert result.exit_code == 2
    assert "unknown constraint 'blue'" in result.stderr


def test_constraints_option_overrides_the_header():
    sm = parse_skill_machine(json.loads(run("compile", str(COFFEE), "--constraints", "").stdout))
    assert sm.constraints == ()
    assert str(sm.skill(sm.initial)) == "coffee & !decoration"


def test_gamma_option_changes_values():
    sm = parse_skill_machine(json.loads(run("compile", str(COFFEE), "--gamma", "0.5").stdout))
    assert sm.gamma == 0.5 and sm.state_plan(sm.initial).value == pytest.approx(0.5)
    assert run("compile", str(COFFEE), "--gamma", "1").exit_code == 2


def test_explain_goes_to_stderr_and_stdout_stays_json():
    result = run("compile", str(COFFEE), "--explain")
    assert result.exit_code == 0
    json.loads(result.stdout)
    assert "coffee and not decoration" in result.stderr
    assert "decoration changed" in result.stderr
    assert run("compile", str(COFFEE), "--explain", "--emit", "rm").exit_code == 2


def test_explain_with_an_env_adds_the_global_plan_from_a_start():
    result = run("compile", str(ROBUST), "--env", "office-sink", "--explain", "--start", "4,3")
    assert result.exit_code == 0, result.stderr
    json.loads(result.stdout)
    # From (4, 3) the office is one step away; the plan fetches the far coffee first, around the office.
    assert "global plan from (4, 3) in machine state 0: 9 steps" in result.stderr
    assert result.stderr.index("(3, 6)") < result.stderr.index("(4, 4)")
    classic = run("compile", str(COFFEE), "--env", "office", "--explain")
    assert "global plan from (2, 1) in machine state 0: 15 steps" in classic.stderr
    long = run("compile", str(TASKS / "office-long" / "long.ltl"), "--env", "office-long", "--explain")
    assert long.exit_code == 0 and "no global plan: the global planner needs a bundle with state goals" in long.stderr
    for flag in ("--start", "--bundle"):
        refused = run("compile", str(COFFEE), flag, "x")
        assert refused.exit_code == 2 and "goes with --explain and --env" in refused.stderr


def test_sm_formats():
    assert run("compile", str(COFFEE), "--format", "yaml").stdout.startswith("schema: smc.skill-machine/1")
    dot = run("compile", str(COFFEE), "--format", "dot").stdout
    assert "coffee & !decoration & !@decoration" in dot and dot.startswith("digraph skill_machine")
    assert run("compile", str(COFFEE), "--format", "hoa").exit_code == 2


def test_viz_skill_machine_file(tmp_path):
    machine = tmp_path / "coffee.sm.json"
    run("compile", str(COFFEE), "-o", str(machine))
    result = run("viz", str(machine))
    assert result.exit_code == 0
    assert "office & !decoration & !@decoration" in result.stdout
    assert "doublecircle" in result.stdout and "dashed" in result.stdout


def test_viz_env_picture(tmp_path):
    svg = run("viz", "--env", "office").stdout
    assert svg.startswith("<svg") and "coffee" in svg
    png = tmp_path / "office.png"
    assert run("viz", "--env", "office", "-o", str(png)).exit_code == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_viz_needs_something_to_draw():
    result = run("viz")
    assert result.exit_code == 2 and "--env NAME" in result.stderr


def test_a_skill_machine_file_can_be_replanned_or_exported(tmp_path):
    machine = tmp_path / "coffee.sm.json"
    run("compile", str(COFFEE), "-o", str(machine))
    replanned = parse_skill_machine(json.loads(run("compile", str(machine), "--gamma", "0.5").stdout))
    assert replanned.gamma == 0.5 and replanned.constraints == ("decoration",)
    assert str(replanned.skill(replanned.initial)) == "coffee & !decoration & !@decoration"
    exported = run("compile", str(machine), "--emit", "rm", "--format", "rm-txt")
    assert exported.exit_code == 0 and "ConstantRewardFunction(1)" in exported.stdout


def test_outputs_get_ordinary_file_permissions(tmp_path):
    import os

    target = tmp_path / "coffee.sm.json"
    old = os.umask(0o022)
    try:
        run("compile", str(COFFEE), "-o", str(target))
    finally:
        os.umask(old)
    assert target.stat().st_mode & 0o777 == 0o644


def test_viz_render_must_agree_with_the_output_name(tmp_path):
    machine = tmp_path / "coffee.sm.json"
    run("compile", str(COFFEE), "-o", str(machine))
    result = run("viz", str(machine), "--render", "png", "-o", str(tmp_path / "v.svg"))
    assert result.exit_code == 2 and "disagrees" in result.stderr
