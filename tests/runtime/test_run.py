"""run_task: what smc run does, as one library call, and the warnings it collects."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from smc.cli.main import cli
from smc.envs import make_env
from smc.errors import InputError
from smc.runtime.run import RunOptions, run_task
from smc.skills import default_bundle, load_bundle, save_bundle, value_iteration

ROOT = Path(__file__).resolve().parents[2]
COFFEE = ROOT / "tasks" / "office" / "coffee.ltl"


@pytest.fixture(scope="module")
def office():
    env = make_env("office")
    return env, load_bundle(default_bundle("office"), env)


def test_the_command_prints_the_library_report(office) -> None:
    env, primitives = office
    options = RunOptions(episodes=5, seed=3, learn_steps=2000, eval_every=1000)
    report = run_task(COFFEE, env, primitives, options, env_name="office", bundle=str(default_bundle("office")))
    result = CliRunner().invoke(
        cli, ["run", str(COFFEE), "--env", "office", "--episodes", "5", "--seed", "3", "--learn", "2000", "--json"],
        catch_exceptions=False,
    )
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout) == json.loads(json.dumps(report.to_json()))
    assert report.summary.episodes == 5 and report.first_episode.steps > 0
    assert set(report.learning or {}) == {"ql-sm"}


def test_a_compiled_machine_refuses_compile_options(office, tmp_path: Path) -> None:
    env, primitives = office
    machine = tmp_path / "coffee.json"  # any name: the schema says it is a skill machine
    assert CliRunner().invoke(cli, ["compile", str(COFFEE), "-o", str(machine)]).exit_code == 0
    assert run_task(machine, env, primitives, RunOptions(episodes=1)).summary.episodes == 1
    for options in (RunOptions(gamma=0.8), RunOptions(constraints=()), RunOptions(use_alphabet=False), RunOptions(repeat=True)):
        with pytest.raises(InputError, match="is a compiled skill machine"):
            run_task(machine, env, primitives, options)


def test_tasks_are_planned_with_the_bundles_discount_and_a_mismatch_warns(tmp_path: Path) -> None:
    env = make_env("office")
    bundle = save_bundle(value_iteration(env, ("decoration",), gamma=0.95), tmp_path / "far.wvf")
    primitives = load_bundle(bundle, env)
    agreed = run_task(COFFEE, env, primitives, RunOptions(episodes=2))
    assert agreed.skill_machine.gamma == 0.95 and agreed.warnings == ()
    mismatched = run_task(COFFEE, env, primitives, RunOptions(episodes=2, gamma=0.9))
    assert mismatched.skill_machine.gamma == 0.9
    assert any("planned with gamma 0.9 but the bundle was learned with gamma 0.95" in w for w in mismatched.warnings)
    result = CliRunner().invoke(cli, ["run", str(COFFEE), "--bundle", str(bundle), "--gamma", "0.9", "--episodes", "2"])
    assert result.exit_code == 0 and "smc: warning: the skill machine was planned with gamma 0.9" in result.stderr
