"""``smc viz``: DOT for DFAs and reward machines, pictures through Graphviz, and its absence."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from smc.automata import translate
from smc.cli.main import cli
from smc.logic.parser import parse_formula
from smc.machines import reward_machine
from smc.viz.dot import dfa_graph, reward_machine_graph

ROOT = Path(__file__).resolve().parents[2]
COFFEE = str(ROOT / "tasks" / "office" / "coffee.ltl")
TASK = "F (coffee & X F office) & G !decoration"
needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")


def run(*args: str, env: dict[str, str] | None = None):
    return CliRunner().invoke(cli, ["viz", *args], env=env, catch_exceptions=False)


def test_reward_machine_dot():
    result = run(COFFEE)
    assert result.exit_code == 0
    text = result.stdout
    assert text == reward_machine_graph(reward_machine(translate(parse_formula(TASK)))).source
    assert "start -> 0" in text
    assert '2 [label=2 color="#2e7d32" fillcolor="#d9f2d9" shape=doublecircle]' in text
    assert 'style="filled,dashed"' in text  # the failure sink
    assert '1 -> 2 [label="office & !decoration / 1"]' in text
    assert "2 -> 2" not in text and "3 -> 3" not in text  # terminal loops are not drawn
    assert f'label="{TASK}"' in text


def test_dfa_dot_keeps_every_edge():
    text = run(COFFEE, "--emit", "dfa").stdout
    assert text == dfa_graph(translate(parse_formula(TASK))).source
    assert " / " not in text and '3 -> 3 [label=true]' in text


def test_quoted_names_survive():
    dfa = translate(parse_formula('F "say \\"hi\\"" & G !"back\\\\slash"'))
    assert 'label="\\"say \\\\\\"hi\\\\\\"\\" & !\\"back\\\\\\\\slash\\""' in dfa_graph(dfa).source


@needs_dot
def test_svg_and_png(tmp_path):
    svg = tmp_path / "coffee.svg"
    assert run(COFFEE, "-o", str(svg)).exit_code == 0
    assert "<svg" in svg.read_text()
    png = tmp_path / "coffee.png"
    assert run(COFFEE, "--render", "png", "-o", str(png)).exit_code == 0
    assert png.read_bytes().startswith(b"\x89PNG")
    result = run(COFFEE, "--render", "svg")
    assert result.exit_code == 0 and "<svg" in result.stdout


def test_missing_graphviz_says_what_to_install(tmp_path):
    out = tmp_path / "coffee.svg"
    result = run(COFFEE, "-o", str(out), env={"PATH": str(tmp_path)})
    assert result.exit_code == 1
    assert "Graphviz's 'dot' program, which is not installed" in result.stderr
    assert "apt-get install graphviz" in result.stderr
    assert not out.exists()


def test_bad_input_is_exit_status_2(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("0\n[1]\n(0,1,'a',Nope())\n")
    result = run(str(bad))
    assert result.exit_code == 2 and result.stderr.startswith(f"smc: error: {bad}:3:1: expected an edge")




def _cli(*args: str):
    result = CliRunner().invoke(cli, list(args), catch_exceptions=False)
    return result


def _skill_machine_file(tmp_path: Path, name: str, fmt: str = "json") -> Path:
    target = tmp_path / name
    result = _cli("compile", COFFEE, "--format", fmt, "-o", str(target))
    assert result.exit_code == 0, result.output
    return target


def test_a_skill_machine_is_drawn_as_itself_whatever_its_name(tmp_path: Path) -> None:
    # The schema says what a file is, the name only how to parse it: a skill
    # machine saved as coffee.json used to fail with "expected smc.dfa/1".
    expected = _cli("viz", str(_skill_machine_file(tmp_path, "coffee.sm.json")))
    assert expected.exit_code == 0, expected.output
    assert "skill" in expected.stdout or "@decoration" in expected.stdout
    for name, fmt in (("coffee.json", "json"), ("coffee.SM.YAML", "yaml"), ("coffee.Yml", "yaml")):
        result = _cli("viz", str(_skill_machine_file(tmp_path, name, fmt)))
        assert result.exit_code == 0, (name, result.output)
        assert result.stdout == expected.stdout, name


def test_an_upper_case_yaml_suffix_is_read_as_yaml(tmp_path: Path) -> None:
    # coffee.SM.YAML used to be parsed as JSON ("invalid JSON").
    path = _skill_machine_file(tmp_path, "coffee.SM.YAML", "yaml")
    assert not path.read_text().lstrip().startswith("{")
    for args in (["compile", str(path), "--emit", "rm"], ["run", str(path), "--env", "office", "--episodes", "2"]):
        result = _cli(*args)
        assert result.exit_code == 0, (args, result.output)


def test_emit_picks_a_stage_of_a_skill_machine(tmp_path: Path) -> None:
    path = _skill_machine_file(tmp_path, "coffee.json")
    rm = _cli("viz", str(path), "--emit", "rm")
    assert rm.exit_code == 0 and rm.stdout == _cli("viz", COFFEE).stdout
    dfa = _cli("viz", str(path), "--emit", "dfa")
    assert dfa.exit_code == 2 and "this input is a skill machine" in dfa.stderr


def test_a_document_that_is_no_machine_says_what_it_is(tmp_path: Path) -> None:
    report = tmp_path / "run.json"
    report.write_text(json.dumps({"schema": "smc.run/1", "task": "x"}))
    for command in ("viz", "compile"):
        result = _cli(command, str(report))
        assert result.exit_code == 2
        assert "this is a run report (smc.run/1)" in result.stderr, result.stderr
