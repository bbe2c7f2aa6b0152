"""The suites' tasks are the shipped task files, and their zero-shot runs agree with the executor."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from smc.baselines import LearningConfig, evaluate
from smc.bench.methods import ZeroShot, experiment_context
from smc.bench.suites import SUITES
from smc.envs import make_env
from smc.logic.taskfile import read_task
from smc.pipeline import text_compile_input
from smc.runtime.run import RunOptions, run_task
from smc.skills import default_bundle, load_bundle

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENTS = [(s.name, e) for s in SUITES.values() for e in s.experiments]


@pytest.mark.parametrize("experiment", [e for _, e in EXPERIMENTS], ids=lambda e: f"{e.env}-{e.name}")
def test_each_task_is_the_shipped_file(experiment) -> None:
    for task in experiment.tasks:
        shipped = read_task(ROOT / task.file)
        held = text_compile_input(task.text, task.file).value
        assert held.formula == shipped.formula
        assert held.constraints == shipped.constraints


@pytest.mark.parametrize(("suite", "experiment"), [("office", "1"), ("office", "3"), ("office-sink", "1")])
def test_the_zero_shot_evaluation_is_what_the_executor_measures(suite, experiment) -> None:
    context = experiment_context(suite, experiment)
    chosen = SUITES[suite].experiment(experiment)
    env = make_env(chosen.env)
    primitives = load_bundle(default_bundle(chosen.env), env)
    task = chosen.tasks[0]
    report = run_task(text_compile_input(task.text, task.file), env, primitives, RunOptions(all_starts=True, planner="greedy"))
    returns, success = evaluate(ZeroShot(context), context.product, 1, LearningConfig())
    assert returns[0, 0] == pytest.approx(report.summary.mean_return)
    assert success[0, 0] == pytest.approx(report.summary.success_rate)
    assert context.product.optimum[0] == pytest.approx(report.summary.optimal_return)
    assert np.all(context.skill_values.shape[1:] == (context.product.n_states, primitives.n_violated, context.product.n_actions))


def test_the_three_task_variant_learns_tasks_1_to_3_in_the_plain_office() -> None:
    three = experiment_context("office", "all3").product
    assert three.names == ("task1", "task2", "task3") and three.n_states == experiment_context("office", "1").product.n_states
    alone = [experiment_context("office", name).product.optimum[0] for name in ("1", "2", "3")]
    assert three.optimum == pytest.approx(alone)


def test_the_four_task_table_says_task_4_caps_the_baselines(tmp_path: Path) -> None:
    from smc.bench import BenchConfig, run_bench

    config = BenchConfig("office", ("all", "1"), ("sm",), (0,), LearningConfig(steps=0))
    report = run_bench(config, tmp_path, plot=False)
    assert report.notes and "capped at 0.75" in report.notes[0]
    assert (tmp_path / "table.md").read_text().endswith(f"Note: {report.notes[0]}.\n")
    assert report.to_json()["notes"] == list(report.notes)
