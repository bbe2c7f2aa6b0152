"""``smc train --learner td3``: TD3 on the schedule of the deep learner (checkpoints, interruption, resume)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("torch", reason="TD3 needs pip install 'smc[deep]'")

from smc.cli.main import cli  # noqa: E402
from smc.errors import InputError  # noqa: E402
from smc.skills.bundle import load_bundle  # noqa: E402
from smc.skills.td3 import ActorCriticPrimitives, TD3Config  # noqa: E402
from smc.skills.train import TrainOptions, train_bundle  # noqa: E402
from tests.skills.test_td3 import Reach  # noqa: E402

SMALL = TD3Config(hidden=(16,), batch_size=16, learning_starts=40, episode_length=30, buffer_capacity=1_000, train_every=1)


def test_a_box_of_actions_trains_td3_by_default_and_checkpoints_on_the_way(tmp_path) -> None:
    target = tmp_path / "reach.wvf"
    written: list[tuple[int, float]] = []

    def checkpoint(_: object) -> None:
        if (target / "manifest.json").exists():
            manifest = json.loads((target / "manifest.json").read_text())
            written.append((manifest["steps"], manifest["training"]["wall_seconds"]))

    result = train_bundle(Reach(), target, TrainOptions(steps=150, checkpoint_every=60, td3_config=SMALL),
                          on_progress=checkpoint)
    assert not result.interrupted and result.steps == 150
    # A partial checkpoint came before the end, and says how long it had been learning.
    assert written and min(w for w, _ in written) >= 60 and all(w < 150 and seconds > 0 for w, seconds in written)
    loaded = load_bundle(target, Reach())
    assert isinstance(loaded, ActorCriticPrimitives)
    assert (loaded.method, loaded.steps, loaded.partial) == ("td3", 150, False)
    assert loaded.training["updates"] == 150 - 40 + 1 and loaded.hyperparameters["hidden"] == [16]


def test_an_interrupted_run_leaves_a_partial_bundle_that_resumes_to_its_budget(tmp_path) -> None:
    target = tmp_path / "reach.wvf"
    polls = iter(range(10_000))
    stopped = train_bundle(Reach(), target, TrainOptions(steps=200, td3_config=SMALL),
                           should_stop=lambda: next(polls) >= 90)
    assert stopped.interrupted and stopped.steps == 90
    partial = load_bundle(target, Reach())
    assert partial.partial and partial.steps == 90 and partial.steps_requested == 200
    resumed = train_bundle(Reach(), target, TrainOptions(resume=True))
    assert not resumed.interrupted and resumed.steps == 200 and resumed.total == 200
    final = load_bundle(target, Reach())
    assert not final.partial and final.steps == 200
    # the goals' reach counts carry over the interruption: the final report counts the whole run
    assert resumed.reach is not None and list(resumed.reach.reached) == final.training["reached"]
    assert all(after >= before for after, before in zip(final.training["reached"], partial.training["reached"],
                                                         strict=True))
    # The buffer is not saved: the resumed run refills it for learning_starts steps before updating again.
    assert final.training["updates"] == (90 - 40 + 1) + (110 - 40 + 1)
    with pytest.raises(InputError, match=r"--learner dqn needs a Discrete action space, and this env's is Box"):
        train_bundle(Reach(), target, TrainOptions(resume=True, steps=300, learner="dqn"))


def test_smc_train_writes_an_actor_critic_bundle_for_a_labelled_pendulum(tmp_path) -> None:
    target = tmp_path / "pendulum.wvf"
    result = CliRunner().invoke(cli, ["train", "--env", "Pendulum-v1", "--labeller", "smc.envs.pendulum:pendulum_labeller",
                                      "--steps", "250", "--gamma", "0.95", "--episode-length", "100", "--batch-size", "8",
                                      "--buffer", "300", "--learning-starts", "20", "--train-every", "2",
                                      "--goal-draw", "rare", "--action-smoothness", "0.25", "-o", str(target)])
    assert result.exit_code == 0, result.output
    assert "learned 2 goals (td3 mlp 64-64, a head per goal -> 2 goals x Box(1)) from 250 steps" in result.output
    manifest = json.loads((target / "manifest.json").read_text())
    assert manifest["schema"] == "smc.wvf-actor-critic/1"
    assert manifest["actions"] == {"shape": [1], "low": [-2.0], "high": [2.0]}
    assert manifest["hyperparameters"]["gamma"] == 0.95 and manifest["hyperparameters"]["episode_length"] == 100
    assert {k: manifest["hyperparameters"][k] for k in ("batch_size", "buffer_capacity", "learning_starts", "train_every")} \
        == {"batch_size": 8, "buffer_capacity": 300, "learning_starts": 20, "train_every": 2}
    assert manifest["hyperparameters"]["goal_draw"] == "rare"
    assert manifest["hyperparameters"]["action_smoothness"] == 0.25
    assert len(manifest["training"]["reached"]) == 2 and "goals reached" in result.output
    assert [g["labels"] for g in manifest["goals"]] == [[], ["up"]]


@pytest.mark.parametrize("final", [1.0, 0.1])
def test_a_run_cut_at_n_steps_holds_a_run_of_n_steps_only_where_the_step_size_is_constant(tmp_path, final) -> None:
    """At a constant step size the budget only ends the run; the default decay reads the budget, so a run cut
    at n steps is not the n-step recipe's (the shipped safety-gym bundle is a whole run of its budget)."""
    config = dataclasses.replace(SMALL, learning_rate_final=final)
    polls = iter(range(10_000))
    train_bundle(Reach(), tmp_path / "cut.wvf", TrainOptions(steps=200, td3_config=config), should_stop=lambda: next(polls) >= 90)
    train_bundle(Reach(), tmp_path / "whole.wvf", TrainOptions(steps=90, td3_config=config))
    cut, whole = load_bundle(tmp_path / "cut.wvf", Reach()), load_bundle(tmp_path / "whole.wvf", Reach())
    assert cut.partial and not whole.partial and cut.steps == whole.steps == 90
    assert cut.weights.keys() == whole.weights.keys()
    same = all(np.array_equal(cut.weights[name], whole.weights[name]) for name in cut.weights)
    assert same == (final == 1.0)
