"""Run summaries against the optimum, and few-shot QL-SM against plain Q-learning."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from smc.envs import make_env, model_of
from smc.envs.solve import solve
from smc.errors import InputError
from smc.pipeline import skill_machine_for_env
from smc.runtime import Episode, execute
from smc.runtime.fewshot import FewShotConfig, learn_few_shot, skill_value_table
from smc.runtime.report import summarize
from smc.skills import default_bundle, load_bundle

TASKS = Path(__file__).resolve().parents[2] / "tasks"


@pytest.fixture(scope="module")
def office():
    env = make_env("office")
    primitives = load_bundle(default_bundle("office"), env)
    return env, model_of(env), primitives


def machine(office, name: str, **options):
    env, _, primitives = office
    sm, _ = skill_machine_for_env(TASKS / "office" / f"{name}.ltl", env, bundle_constraints=primitives.constraints, **options)
    return sm


def test_summary_counts_outcomes():
    episodes = [
        Episode(start=1, outcome="success", steps=4, discounted_return=0.5, final_machine_state=2),
        Episode(start=2, outcome="failure", steps=2, discounted_return=0.0, final_machine_state=3),
        Episode(start=3, outcome="timeout", steps=9, discounted_return=0.0, final_machine_state=0),
        Episode(start=4, outcome="success", steps=6, discounted_return=0.25, final_machine_state=2),
    ]
    summary = summarize(episodes)
    assert (summary.success_rate, summary.failure_rate, summary.timeout_rate) == (0.5, 0.25, 0.25)
    assert summary.mean_steps == 5.25 and summary.mean_success_steps == 5.0
    assert summary.mean_return == pytest.approx(0.1875)
    assert summary.optimal_return is None and summary.return_ratio is None


@pytest.mark.parametrize("name", ["patrol", "mail"])
def test_stage_by_stage_optimal_tasks_reach_the_optimum(office, name):
    env, model, primitives = office
    sm = machine(office, name)
    episodes = execute(sm, primitives, env, episodes=len(model.start_states), seed=0, start_states=model.start_states)
    summary = summarize(episodes, model=model, machine=sm)
    assert summary.success_rate == 1.0
    # Stage-by-stage optimal in a deterministic env: the optimum itself, to rounding (README: greedy 1.000).
    assert summary.return_ratio == pytest.approx(1.0)
    assert summary.mean_steps == pytest.approx(summary.optimal_steps)


def test_coffee_is_recursively_not_globally_optimal(office):
    env, model, primitives = office
    sm = machine(office, "coffee")
    classic = make_env("office", start="classic")
    (episode,) = execute(sm, primitives, classic, seed=0)
    summary = summarize([episode], model=model, machine=sm)
    assert episode.success and episode.steps == 31 and summary.optimal_steps == 15
    assert summary.optimal_return == pytest.approx(0.9 ** 14)
    assert summary.return_ratio == pytest.approx(0.9 ** 30 / 0.9 ** 14)


def test_optimal_returns_match_the_solver(office):
    env, model, primitives = office
    sm = machine(office, "coffee-mail")
    starts = list(model.start_states)
    episodes = execute(sm, primitives, env, episodes=len(starts), seed=0, start_states=starts)
    summary = summarize(episodes, model=model, machine=sm)
    assert summary.optimal_return == pytest.approx(float(solve(model, sm, sm.gamma).values.mean()))
    assert summary.mean_return <= summary.optimal_return + 1e-12


def test_skill_values_agree_with_the_executor(office):
    env, model, primitives = office
    sm = machine(office, "coffee")
    table = skill_value_table(sm, primitives)
    assert table.shape == (sm.states, model.n_states, 2, model.n_actions)
    assert np.all(table[list(sm.terminal_states)] == 0)
    # The greedy executor acts on these very values: from every start, each recorded action is the table's
    # argmax in the machine state and cell it was taken in. Its episodes never touch a decoration, so the
    # violated set stays empty (index 0) throughout.
    starts = list(model.start_states)
    episodes = execute(sm, primitives, env, episodes=len(starts), start_states=starts, planner="greedy", record=True)
    taken = 0
    for episode in episodes:
        assert episode.success and not any("decoration" in labels for labels in episode.labels)
        for u, s, a in zip(episode.machine_states, episode.observations, episode.actions):
            assert a == int(table[u, s, 0].argmax())
            taken += 1
    assert taken == sum(e.steps for e in episodes) > len(starts)


def test_ql_sm_starts_at_the_zero_shot_return_and_above_plain_ql(office):
    env, model, primitives = office
    sm = machine(office, "coffee")
    zero = summarize(execute(sm, primitives, env, episodes=len(model.start_states), seed=0,
                             start_states=model.start_states), model=model, machine=sm)
    config = FewShotConfig(steps=3000, eval_every=1000, seed=0)
    with_sm = learn_few_shot(sm, primitives, model, config)
    plain = learn_few_shot(sm, primitives, model, FewShotConfig(steps=3000, eval_every=1000, seed=0, use_skill_machine=False))
    assert with_sm.curve.mean_return[0] == pytest.approx(zero.mean_return)
    assert with_sm.curve.success_rate[0] == 1.0
    assert plain.curve.mean_return[0] == 0.0
    assert min(with_sm.curve.mean_return) > max(plain.curve.mean_return)
    assert with_sm.curve.steps == (0, 1000, 2000, 3000)


def test_ql_sm_learns_past_the_zero_shot_plan(office):
    _, model, primitives = office
    sm = machine(office, "coffee")
    optimal = float(solve(model, sm, sm.gamma).values.mean())
    result = learn_few_shot(sm, primitives, model, FewShotConfig(steps=60_000, eval_every=5000, seed=1))
    # It starts at the greedy machine's 0.873 of the optimum (the README's figure; the hand-over itself is
    # checked exactly above) and must reach the 95% that `smc run --learn` reports steps to.
    assert result.curve.mean_return[0] < 0.9 * optimal
    assert result.curve.mean_return[-1] >= 0.95 * optimal
    assert result.q.shape == (model.n_states, sm.states, model.n_actions)


def test_learning_is_seeded(office):
    _, model, primitives = office
    sm = machine(office, "coffee")
    config = FewShotConfig(steps=2000, eval_every=500, seed=4)
    first, again = (learn_few_shot(sm, primitives, model, config) for _ in range(2))
    assert first.curve == again.curve and np.array_equal(first.q, again.q)


def test_curve_csv():
    from smc.runtime.fewshot import LearningCurve

    curve = LearningCurve((0, 10), (0.0, 0.5), (0.0, 1.0))
    assert curve.to_csv() == "steps,mean_return,success_rate\n0,0.0,0.0\n10,0.5,1.0\n"
    assert curve.steps_to_reach(0.4) == 10 and curve.steps_to_reach(0.6) is None


@pytest.mark.parametrize("field, value", [("steps", -1), ("epsilon", 2.0), ("learning_rate", 0.0), ("eval_every", 0)])
def test_bad_config(field, value):
    with pytest.raises(InputError):
        FewShotConfig(**{field: value})


def test_plain_q_learning_learns_too(office):
    # Regression: the evaluation's success rate once overwrote the step size,
    # so a baseline that started at 0% success never learned at all.
    _, model, primitives = office
    sm = machine(office, "coffee")
    result = learn_few_shot(sm, primitives, model,
                            FewShotConfig(steps=30_000, eval_every=10_000, seed=0, use_skill_machine=False))
    # Measured at 30,000 steps over seeds 0-2: 0.999-1.000 of the optimum (README: QL reaches 95% of it after
    # 25,000 steps on task 1); the bug kept it at 0.
    optimal = float(solve(model, sm, sm.gamma).values.mean())
    assert result.curve.mean_return[0] == 0.0 and result.curve.mean_return[-1] >= 0.95 * optimal


def test_exploration_samples_transitions_independently_of_the_random_action():
    # Regression: the draw that picked a random action also picked its
    # successor, so exploring action 0 here always "slipped" back to the start
    # and Q-learning never saw the goal (Q stayed 0).
    from types import SimpleNamespace

    from smc.envs.model import TabularModel
    from smc.pipeline import build_skill_machine, text_compile_input

    transitions = np.zeros((2, 2, 2))
    transitions[0, 0] = [0.5, 0.5]  # action 0: half the time to the goal
    transitions[0, 1] = [1.0, 0.0]  # action 1: stay
    transitions[1, :, 1] = 1.0
    model = TabularModel(transitions, [frozenset(), frozenset({"goal"})], [0], np.array([False, True]), ("goal",))
    sm, _ = build_skill_machine(text_compile_input("F goal"))
    bundle = SimpleNamespace(n_states=2, n_actions=2, constraints=())
    config = FewShotConfig(steps=20_000, epsilon=1.0, learning_rate=0.02, eval_every=5000, use_skill_machine=False)
    q = learn_few_shot(sm, bundle, model, config).q[0, sm.initial]
    optimal = 0.5 / (1 - 0.5 * sm.gamma)  # Q*(start, 0) = 0.5 + 0.5 gamma Q*(start, 0)
    # At a constant learning rate alpha an estimate keeps fluctuating about Q* with standard deviation
    # sigma * sqrt(alpha / (2 - alpha)), sigma the target's: 1 or gamma * Q*(start, 0), each half the time,
    # so sigma = (1 - gamma * optimal) / 2. Three of those (0.027; measured errors, seeds 0-4: at most 0.011);
    # staying's target is gamma times the first estimate, so the same bound holds for it.
    alpha = config.learning_rate
    tolerance = 3 * (1 - sm.gamma * optimal) / 2 * np.sqrt(alpha / (2 - alpha))
    assert q[0] == pytest.approx(optimal, abs=tolerance)
    assert q[1] == pytest.approx(sm.gamma * optimal, abs=tolerance)


def test_evaluation_does_not_change_what_is_learned(office):
    # Regression: evaluation drew from the learner's random stream, so
    # --eval-every changed the learned Q_T and the curve itself.
    _, model, primitives = office
    sm = machine(office, "coffee")
    often = learn_few_shot(sm, primitives, model, FewShotConfig(steps=10_000, eval_every=2500, seed=2))
    rarely = learn_few_shot(sm, primitives, model, FewShotConfig(steps=10_000, eval_every=5000, seed=2))
    assert np.array_equal(often.q, rarely.q)
    assert often.curve.mean_return[::2] == rarely.curve.mean_return


def test_curve_ends_at_the_last_step(office):
    # Regression: with steps not a multiple of eval_every the curve stopped at
    # the last multiple, so "final return" was not that of the learned Q_T.
    _, model, primitives = office
    sm = machine(office, "coffee")
    result = learn_few_shot(sm, primitives, model, FewShotConfig(steps=1500, eval_every=1000))
    assert result.curve.steps == (0, 1000, 1500)
    assert len(result.curve.mean_return) == len(result.curve.success_rate) == 3


def test_seeds_learned_together_learn_what_each_learns_alone(office):
    from smc.runtime.fewshot import learn_few_shot_seeds

    _, model, primitives = office
    sm = machine(office, "coffee")
    config = FewShotConfig(steps=1500, eval_every=500)
    together = learn_few_shot_seeds(sm, primitives, model, config, [5, 9])
    alone = learn_few_shot(sm, primitives, model, FewShotConfig(steps=1500, eval_every=500, seed=9))
    assert together[1].curve == alone.curve and np.array_equal(together[1].q, alone.q)
    assert together[1].config == alone.config
