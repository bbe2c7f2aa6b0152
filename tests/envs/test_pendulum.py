"""Bring your own continuous env: a labelled Pendulum-v1 trains and runs end to end (the pipeline, not the learning)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from smc.envs import make_env
from smc.envs.pendulum import pendulum_labeller

LABELLER = "smc.envs.pendulum:pendulum_labeller"


def test_up_holds_near_upright_only() -> None:
    assert pendulum_labeller(np.array([1.0, 0.0, 0.0]), {}) == {"up"}
    assert pendulum_labeller(np.array([np.cos(0.4), np.sin(0.4), 3.0]), {}) == {"up"}  # 23 degrees
    assert pendulum_labeller(np.array([np.cos(0.5), np.sin(0.5), 0.0]), {}) == frozenset()  # 29 degrees
    assert pendulum_labeller(np.array([-1.0, 0.0, 0.0]), {}) == frozenset()  # hanging
    env = make_env("Pendulum-v1", labeller=LABELLER)
    assert env.possible_labels() == {frozenset(), frozenset({"up"})}


def test_the_command_line_trains_a_bundle_and_runs_a_task_on_it(tmp_path) -> None:
    pytest.importorskip("torch", reason="TD3 needs pip install 'smc[deep]'")
    from smc.cli.main import cli

    bundle = tmp_path / "pendulum.wvf"
    env = ["--env", "Pendulum-v1", "--labeller", LABELLER]
    trained = CliRunner().invoke(cli, ["train", *env, "--steps", "300", "-o", str(bundle)])
    assert trained.exit_code == 0, trained.output
    (tmp_path / "up.ltl").write_text("F up\n")
    ran = CliRunner().invoke(cli, ["run", str(tmp_path / "up.ltl"), *env, "--bundle", str(bundle), "--episodes", "2",
                                   "--max-steps", "50", "--json"])
    assert ran.exit_code == 0, ran.output
    report = json.loads(ran.stdout)
    assert report["summary"]["episodes"] == 2 and report["planner"] == "greedy"


def test_the_python_api_trains_loads_and_executes(tmp_path) -> None:
    pytest.importorskip("torch", reason="TD3 needs pip install 'smc[deep]'")
    import smc
    from smc.skills.td3 import ActorCriticPrimitives, TD3Config
    from smc.skills.train import TrainOptions, train_bundle

    env = smc.make_env("Pendulum-v1", labeller=pendulum_labeller)
    config = TD3Config(hidden=(16,), batch_size=16, learning_starts=100, episode_length=100, train_every=1)
    result = train_bundle(env, tmp_path / "p.wvf", TrainOptions(steps=300, td3_config=config))
    assert result.primitives.training["updates"] == 300 - 100 + 1
    primitives = smc.load_bundle(tmp_path / "p.wvf", env)
    assert isinstance(primitives, ActorCriticPrimitives) and primitives.action_high.tolist() == [2.0]
    (tmp_path / "up.ltl").write_text("F up\n")
    report = smc.run_task(str(tmp_path / "up.ltl"), env, primitives, smc.runtime.run.RunOptions(
        episodes=1, max_steps=30, record=True))
    actions = report.first_episode.actions
    assert report.first_episode.steps == len(actions) and all(len(a) == 1 and -2 <= a[0] <= 2 for a in actions)
