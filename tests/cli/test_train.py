"""``smc train`` end to end: both methods, resume, Ctrl-C, FrozenLake with a labeller, errors, man page."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from smc.cli.main import cli
from smc.envs import make_env
from smc.skills import load_bundle

ROOT = Path(__file__).resolve().parents[2]


def _run(*args: str):
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def test_value_iteration(tmp_path):
    out = tmp_path / "office.wvf"
    result = _run("train", "--env", "office", "--method", "value-iteration", "-o", str(out))
    assert result.exit_code == 0, result.output
    assert result.stdout == ""
    assert "solved 18 goals exactly" in result.stderr
    primitives = load_bundle(out, make_env("office"))
    assert primitives.method == "value-iteration" and primitives.constraints == ("decoration",)


def test_state_goals_by_either_method(tmp_path):
    exact, learned = tmp_path / "exact.wvf", tmp_path / "learned.wvf"
    result = _run("train", "--env", "four-rooms", "--method", "value-iteration", "--goals", "states", "-o", str(exact))
    assert result.exit_code == 0 and "solved 104 goals exactly" in result.stderr
    assert load_bundle(exact, make_env("four-rooms")).goal_kind == "states"
    result = _run("train", "--env", "four-rooms", "--goals", "states", "--steps", "2000", "-o", str(learned))
    assert result.exit_code == 0, result.output
    assert load_bundle(learned).goal_kind == "states"
    assert json.loads((learned / "manifest.json").read_text())["goal_kind"] == "states"


def test_q_learning_then_resume(tmp_path):
    out = tmp_path / "office.wvf"
    result = _run("train", "--env", "office", "--steps", "3000", "--seed", "4", "-o", str(out))
    assert result.exit_code == 0, result.output
    assert "learned 18 goals from 3,000 steps" in result.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["steps"] == 3000 and manifest["partial"] is False and manifest["seed"] == 4
    assert manifest["hyperparameters"]["epsilon"] == 0.5
    result = _run("train", "--env", "office", "--steps", "5000", "-o", str(out), "--resume", "--epsilon", "0.2")
    assert result.exit_code == 0, result.output
    assert "ignoring --epsilon" in result.stderr
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["steps"] == 5000 and manifest["hyperparameters"]["epsilon"] == 0.5
    result = _run("train", "--env", "office", "--steps", "6000", "-o", str(out), "--resume", "--seed", "9")
    assert result.exit_code == 0, result.output
    assert "ignoring --seed" in result.stderr
    assert json.loads((out / "manifest.json").read_text())["seed"] == 4


def test_checkpoints_resume_to_the_same_bytes(tmp_path):
    # Byte-identity does not depend on the budget, only on the checkpoint falling inside the run (asserted
    # below): 2000 steps with a checkpoint after 1000 test what 4000 and 2000 did, at half the training.
    straight, split = tmp_path / "straight.wvf", tmp_path / "split.wvf"
    assert _run("train", "--env", "four-rooms", "--steps", "2000", "-o", str(straight)).exit_code == 0
    # A checkpoint is written at the first episode boundary after 1000 steps;
    # take it as if the run had been killed there, and resume.
    assert _run("train", "--env", "four-rooms", "--steps", "2000", "--checkpoint-every", "1000", "-o", str(split)).exit_code == 0
    checkpoint = tmp_path / "checkpoint.wvf"
    from smc.skills import GoalQLearner, save_bundle

    learner = GoalQLearner(make_env("four-rooms"), (), seed=0)
    learner.run(2000, on_episode=lambda current: current.steps >= 1000)
    assert 1000 <= learner.steps < 2000  # stopped inside the run: the resume below has steps left to take
    save_bundle(learner.primitives(steps_requested=2000, partial=True), checkpoint, learner_state=learner.state())
    # Without --steps, resuming finishes the interrupted run's own budget.
    assert _run("train", "--env", "four-rooms", "-o", str(checkpoint), "--resume").exit_code == 0
    for name in ("arrays.npz", "learner.npz", "manifest.json"):
        assert (checkpoint / name).read_bytes() == (straight / name).read_bytes() == (split / name).read_bytes()


def test_frozen_lake_with_a_labeller(tmp_path):
    out = tmp_path / "lake.wvf"
    result = _run(
        "train", "--env", "FrozenLake-v1", "--labeller", "smc.envs.frozenlake:frozenlake_labeller",
        "--propositions", "goal,hole", "--learning-rate", "0.05", "--steps", "20000", "-o", str(out),
    )
    assert result.exit_code == 0, result.output
    env = make_env("FrozenLake-v1", labeller="smc.envs.frozenlake:frozenlake_labeller", propositions=("goal", "hole"))
    primitives = load_bundle(out, env)
    assert [sorted(g.labels) for g in primitives.goals] == [[], ["goal"], ["hole"]]
    from smc.envs import model_of
    from smc.skills.evaluate import primitive_success

    success = primitive_success(primitives, model_of(env))
    assert success["hole"] == pytest.approx(1.0) and success["goal"] > 0.6


@pytest.mark.parametrize(("env", "rate"), [("frozen-lake", 0.1), ("office", 1.0)])
def test_the_tables_default_step_size_averages_a_stochastic_env(tmp_path, env, rate):
    # A rate of 1 keeps only each value's last outcome, so where the model is random the default is 0.1; a
    # deterministic env keeps 1 (exact in one update). Given, a rate is used as it is (the test above: 0.05).
    out = tmp_path / "b.wvf"
    assert _run("train", "--env", env, "--steps", "200", "-o", str(out)).exit_code == 0
    assert json.loads((out / "manifest.json").read_text())["hyperparameters"]["learning_rate"] == rate


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--env", "offfice"], "unknown environment"),
        (["--env", "office", "--constraints", "coffe"], "not a proposition"),
        (["--env", "office", "--method", "value-iteration", "--steps", "10"], "q-learning only"),
        (["--env", "office", "--resume", "-o", "nowhere.wvf"], "not a bundle to resume"),
        (["--env", "CartPole-v1", "--learner", "table", "--labeller", "smc.envs.frozenlake:frozenlake_labeller"], "Discrete"),
    ],
)
def test_bad_input_exits_2(tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(cli, ["train", *args])
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("where", ["missing/out.wvf", "file.txt", "plain-dir"])
def test_bad_output_is_refused_before_training(tmp_path, monkeypatch, where):
    # An unwritable -o used to surface only at the first write, after the
    # whole (possibly hours-long) run.
    (tmp_path / "file.txt").write_text("keep me")
    (tmp_path / "plain-dir").mkdir()
    from smc.skills import GoalQLearner

    def no_training(*args, **kwargs):
        raise AssertionError("trained although the output cannot be written")

    monkeypatch.setattr(GoalQLearner, "run", no_training)
    result = CliRunner().invoke(cli, ["train", "--env", "office", "--steps", "1000", "-o", str(tmp_path / where)])
    assert result.exit_code == 2, result.output
    assert "cannot write" in result.stderr
    assert (tmp_path / "file.txt").read_text() == "keep me" and not list((tmp_path / "plain-dir").iterdir())


def test_resume_needs_more_steps(tmp_path):
    out = tmp_path / "fr.wvf"
    assert _run("train", "--env", "four-rooms", "--steps", "1000", "-o", str(out)).exit_code == 0
    result = CliRunner().invoke(cli, ["train", "--env", "four-rooms", "--steps", "1000", "-o", str(out), "--resume"])
    assert result.exit_code == 2 and "already has 1000 steps" in result.stderr


def test_ctrl_c_leaves_a_valid_partial_bundle(tmp_path):
    out = tmp_path / "office.wvf"
    process = subprocess.Popen(
        [sys.executable, "-m", "smc", "train", "--env", "office", "--steps", "100000000", "--checkpoint-every", "1000",
         "-o", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
        env={**os.environ, "COLUMNS": "200"},
    )
    try:
        deadline = time.monotonic() + 60
        while not (out / "manifest.json").exists() and time.monotonic() < deadline:
            time.sleep(0.2)  # the first checkpoint proves it is learning
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 130, stderr
    assert "interrupted after" in stderr and "--resume" in stderr
    primitives = load_bundle(out, make_env("office"))
    assert primitives.partial and 1_000 <= primitives.steps < 100_000_000
    assert primitives.steps_requested == 100_000_000
    assert np.all(np.isfinite(primitives.q_max))
    assert [p.name for p in tmp_path.iterdir()] == ["office.wvf"]



def test_help_lists_the_options():
    result = _run("train", "--help")
    for option in ("--env", "--method", "--steps", "--constraints", "--seed", "--resume", "--labeller", "--propositions"):
        assert option in result.output


def test_constraints_are_read_as_every_command_reads_them(tmp_path):
    # One parser for --constraints in compile, run and train: quoted names, "" for none, repeats refused.
    out = tmp_path / "q.wvf"
    result = _run("train", "--env", "office", "--method", "value-iteration", "--constraints", '"decoration"', "-o", str(out))
    assert result.exit_code == 0, result.output
    assert load_bundle(out).constraints == ("decoration",)
    result = CliRunner().invoke(cli, ["train", "--env", "office", "--constraints", "decoration, decoration", "-o", str(out)])
    assert result.exit_code == 2 and "repeats a name" in result.stderr


def test_replay_reaches_the_learner_through_a_real_process(tmp_path):
    """``--replay`` is recorded in the bundle and changes what is learned, the same seed otherwise."""
    bundles = {}
    # 500 steps are plenty: replaying draws from the learner's generator from the first step on (so the two
    # runs explore differently at once), and five 100-step episodes of the office meet its labels many times.
    for replay in ("0", "3"):  # neither is the default (16), so a dropped flag shows in both
        out = tmp_path / f"replay-{replay}.wvf"
        done = subprocess.run(
            [sys.executable, "-m", "smc", "train", "--env", "office", "--steps", "500", "--seed", "0",
             "--replay", replay, "-o", str(out)],
            capture_output=True, text=True, cwd=tmp_path, timeout=120,
        )
        assert done.returncode == 0, done.stderr
        manifest = json.loads((out / "manifest.json").read_text())
        assert manifest["hyperparameters"]["replay"] == int(replay)
        bundles[replay] = load_bundle(out, make_env("office")).q_max
    assert not np.array_equal(bundles["0"], bundles["3"])
