"""One stage rule for every runner: the executor, the baselines' learner and their evaluation agree.

A stage of a skill machine ends when its state moves or when it pays (a
repeating task pays and stays); the next stage starts with nothing
violated, and within a stage a constraint is violated once a state a step
entered shows it (docs/THEORY.md sections 5 and 6). The references here
read that rule directly, on sets of names.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from smc.baselines import LearningConfig, evaluate, task_product, train
from smc.bench.methods import ExperimentContext, ZeroShot
from smc.envs import model_of
from smc.envs.grid import GridEnv
from smc.envs.layout import GridLayout
from smc.errors import UnachievableTaskError
from smc.pipeline import skill_machine_for_env, text_compile_input
from smc.runtime import execute
from smc.runtime.fewshot import skill_value_table
from smc.skills import value_iteration
from tests.runtime.worlds import tasks, worlds

MAX_STEPS = 40


def _setup(env, text: str, constraints):
    primitives = value_iteration(env, constraints)
    sm, _ = skill_machine_for_env(text_compile_input(text), env, bundle_constraints=primitives.constraints,
                                  repeat=True)
    model = model_of(env)
    product = task_product(model, [sm], sm.gamma, constraints=primitives.constraints)
    return primitives, sm, model, product


def _both(env, text: str, constraints):
    """Discounted return from each start: the executor's and the baselines' evaluation of the same skill machine."""
    primitives, sm, model, product = _setup(env, text, constraints)
    starts = list(model.start_states)
    episodes = execute(sm, primitives, env, episodes=len(starts), start_states=starts, max_steps=MAX_STEPS,
                       planner="greedy")
    context = ExperimentContext(product=product, skill_values=skill_value_table(sm, primitives), bundle="-",
                                env=env, primitives=primitives, machines=(sm,))
    config = LearningConfig(steps=1, eval_every=1, eval_max_steps=MAX_STEPS)
    returns, _ = evaluate(ZeroShot(context), product, 1, config)
    return np.array([e.discounted_return for e in episodes]), float(returns[0, 0])


def _board(start: str | tuple[int, int] = "uniform") -> GridEnv:
    """A 3 x 3 board: ``{a, c}`` in the middle, ``{b, c}`` in a corner, the forbidden ``{a, b}`` in another."""
    objects = {(1, 1): frozenset({"a", "c"}), (2, 2): frozenset({"b", "c"}), (0, 2): frozenset({"a", "b"})}
    layout = GridLayout(width=3, height=3, propositions=("a", "b", "c"), objects=objects,
                        symbols={"a": "a", "b": "b", "c": "c"})
    return GridEnv(layout, start=start)


REPEATED = "F (a | b) & G !(a & b)"


def test_a_repeating_task_that_pays_and_stays_starts_a_new_stage():
    # "a or b, never both" repeated. From (1, 0) the agent pays at the a in
    # the middle, walks on and sits on the b in the corner, paid every step.
    # The a and c it leaves the middle with are the new stage's start, no
    # step of it: counted, they would forbid every b (its goals need "not
    # both a and b violated") for the rest of the run.
    env = _board()
    executor, evaluation = _both(env, REPEATED, ("a", "b", "c"))
    assert evaluation == pytest.approx(executor.mean())
    primitives, sm, _, _ = _setup(env, REPEATED, ("a", "b", "c"))
    (episode,) = execute(sm, primitives, env, start_states=[env.unwrapped.state_of((1, 0))], max_steps=MAX_STEPS,
                         planner="greedy", record=True)
    assert episode.cells[1] == (1, 1) and episode.rewards[0] == 1.0
    assert episode.cells[-1] == (2, 2) and sum(episode.rewards) == MAX_STEPS - 1


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_the_baselines_evaluate_a_repeating_skill_machine_as_the_executor_runs_it(data):
    world = data.draw(worlds(max_side=4, max_propositions=3))
    text = data.draw(tasks(world.propositions))
    try:
        executor, evaluation = _both(world.env(), text, world.propositions)
    except UnachievableTaskError:
        return
    assert evaluation == pytest.approx(executor.mean(), abs=1e-12), text


class _Spy:
    """A learner that acts at random and records what :func:`train` hands it at every step."""

    tracks_constraints = True

    def __init__(self, rows: int) -> None:
        self.steps: list[tuple[np.ndarray, ...]] = []
        self._fresh = np.ones(rows, dtype=bool)

    def start_episodes(self, fresh: np.ndarray) -> None:
        self._fresh = fresh.copy()

    def act(self, s, u, c, draws):
        self._at = (self._fresh, s.copy(), u.copy(), c.copy())
        self._fresh = np.zeros_like(self._fresh)
        return np.minimum((draws[:, 0] * 4).astype(np.int64), 3)

    def update(self, s, u, a, s2, u2, r, ended):
        self.steps.append((*self._at, s2.copy(), u2.copy(), r.copy()))

    def greedy(self, rows, s, u, c, option):
        return np.zeros_like(s), option


@pytest.mark.parametrize("start", ["uniform", (1, 1)])  # the unlabelled cells; the {a, c} in the middle
def test_the_learner_tracks_the_violated_set_by_the_same_rule(start):
    _, _, model, product = _setup(_board(start), REPEATED, ("a", "b", "c"))
    rows = 3
    spy = _Spy(rows)
    train(spy, product, range(rows), LearningConfig(steps=400, eval_every=400, max_episode_steps=25, eval_max_steps=5))
    space = product.space
    constraints = frozenset(space.constraints)
    violated: list[frozenset[str]] = [frozenset()] * rows
    paid_and_stayed = 0
    for fresh, _, u, c, s2, u2, r in spy.steps:
        for row in range(rows):
            if fresh[row]:
                violated[row] = frozenset()
            assert space.subset(int(c[row])) == violated[row]
            if u2[row] == u[row] and r[row] == 0:
                violated[row] = violated[row] | (model.labels[s2[row]] & constraints)
            else:
                paid_and_stayed += int(u2[row] == u[row])
                violated[row] = frozenset()
    assert paid_and_stayed > 0
