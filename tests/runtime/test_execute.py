"""The executor: zero-shot skill machines over exact office primitives."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium
import numpy as np
import pytest

from smc.envs import make_env
from smc.errors import InputError
from smc.logic.boolexpr import BoolExpr
from smc.logic.parser import parse_label
from smc.runtime import START_OPTION, Episode, ZeroShotPolicy, execute
from smc.runtime.execute import episodes_of
from smc.skills import default_bundle, load_bundle


@dataclass(frozen=True)
class Sequence:
    """Reach the stages in order while never entering ``avoid`` (a hand-made skill machine)."""

    stages: tuple[str, ...]
    avoid: str | None = "decoration"
    propositions: tuple[str, ...] = ("a", "b", "c", "d", "coffee", "mail", "office", "decoration")
    gamma: float = 0.9
    initial: int = 0
    skill_text: str = "{stage} & !{avoid} & !@{avoid}"

    @property
    def constraints(self) -> tuple[str, ...]:
        return () if self.avoid is None else (self.avoid,)

    @property
    def states(self) -> int:
        return len(self.stages) + 2

    @property
    def terminal_states(self) -> frozenset[int]:
        return frozenset({len(self.stages), len(self.stages) + 1})

    @property
    def accepting_states(self) -> frozenset[int]:
        return frozenset({len(self.stages)})

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        n = len(self.stages)
        if state >= n:
            return state, 0.0
        if self.avoid is not None and self.avoid in labels:
            return n + 1, 0.0
        if self.stages[state] in labels:
            return state + 1, 1.0 if state + 1 == n else 0.0
        return state, 0.0

    def skill(self, state: int) -> BoolExpr:
        if self.avoid is None:
            return parse_label(self.stages[state])
        return parse_label(self.skill_text.format(stage=self.stages[state], avoid=self.avoid))


COFFEE = Sequence(("coffee", "office"))


@pytest.fixture(scope="module")
def office():
    env = make_env("office")
    return load_bundle(default_bundle("office"), env)


def _start_cells():
    env = make_env("office")
    return [env.unwrapped.cell_of(s) for s in env.unwrapped.model().start_states]


def test_coffee_task_succeeds_from_every_start(office):
    cells = _start_cells()
    assert len(cells) == 94
    for cell in cells:
        (episode,) = execute(COFFEE, office, make_env("office", start=cell), seed=0)
        assert episode.outcome == "success", cell
        assert episode.discounted_return == pytest.approx(0.9 ** (episode.steps - 1))


def test_classic_start_takes_the_greedy_stage_by_stage_route(office):
    (episode,) = execute(COFFEE, office, make_env("office", start="classic"), seed=0, record=True)
    # Nearest coffee first (9 steps), then the office (22 more): recursively,
    # not globally, optimal (the optimum is 15 via the other coffee).
    assert episode.steps == 31 and episode.success
    assert episode.cells[0] == (2, 1) and episode.cells[9] == (8, 2) and episode.cells[-1] == (4, 4)
    assert len(episode.observations) == len(episode.machine_states) == 32
    assert len(episode.actions) == len(episode.labels) == len(episode.rewards) == 31
    assert episode.machine_states[9] == 1 and episode.machine_states[-1] == 2
    assert "decoration" not in set().union(*episode.labels)
    assert episode.to_json()["cells"][0] == [2, 1]


def test_table_and_general_composition_choose_the_same_actions(office):
    for machine in (COFFEE, Sequence(("a", "b", "c", "d")), Sequence(("mail", "office"), skill_text="{stage} | !@{avoid} & !{stage}")):
        table = ZeroShotPolicy(machine, office)
        for negation in ("boolean", "de-morgan"):
            general = ZeroShotPolicy(machine, office, composition="general", negation=negation)
            for u in table.skills:
                for s in range(office.n_states):
                    for c in range(office.n_violated):
                        assert table.action(u, s, c) == general.action(u, s, c), (u, s, c, negation)
                        np.testing.assert_allclose(table.values(u, s, c), general.values(u, s, c), atol=1e-6)


def test_general_composition_runs_episodes_too(office):
    env = make_env("office", start="classic")
    table = execute(COFFEE, office, env, seed=0, record=True)[0]
    general = execute(COFFEE, office, make_env("office", start="classic"), seed=0, record=True, composition="general")[0]
    assert table.actions == general.actions


def test_failure_on_the_sink_and_timeout_at_the_cap(office):
    # Ask for the decoration itself: reaching it is the failure sink.
    reckless = Sequence(("decoration", "office"), avoid=None)
    machine = _SinkOnDecoration(reckless)
    (episode,) = execute(machine, office, make_env("office", start="classic"), seed=0)
    assert episode.outcome == "failure" and episode.final_machine_state == 3
    (episode,) = execute(COFFEE, office, make_env("office", start="classic"), max_steps=5)
    assert episode.outcome == "timeout" and episode.steps == 5


@dataclass(frozen=True)
class _SinkOnDecoration:
    inner: Sequence
    propositions: tuple[str, ...] = Sequence(("a",)).propositions
    constraints: tuple[str, ...] = ()
    gamma: float = 0.9
    initial: int = 0
    states: int = 4
    terminal_states: frozenset[int] = frozenset({2, 3})
    accepting_states: frozenset[int] = frozenset({2})

    def step(self, state, labels):
        if "decoration" in labels:
            return 3, 0.0
        return self.inner.step(state, labels)

    def skill(self, state):
        return self.inner.skill(state)


def test_env_termination_without_acceptance_fails():
    from smc.skills import value_iteration

    env = make_env("frozen-lake", is_slippery=False)
    primitives = value_iteration(env)
    into_hole = Sequence(("hole", "goal"), avoid=None, propositions=("goal", "hole"))
    (episode,) = execute(into_hole, primitives, env, seed=0)
    assert episode.outcome == "failure"
    reach = Sequence(("goal",), avoid=None, propositions=("goal", "hole"))
    (episode,) = execute(reach, primitives, env, seed=0)
    assert episode.outcome == "success" and episode.steps == 6


def test_violations_reset_when_the_stage_changes(office):
    # From (3, 1) the agent must not cross the decoration at (4, 1); after the
    # stage change at the coffee the violated set starts empty again.
    (episode,) = execute(COFFEE, office, make_env("office", start=(3, 1)), seed=0, record=True)
    assert episode.success and (4, 1) not in episode.cells


def test_an_episode_may_leave_the_constraint_it_starts_on(office):
    # The start's labels are no step of the trace: leaving a decoration the
    # episode starts on violates nothing (it used to count, every skill value
    # was 0 and the agent went nowhere), and no later step enters one.
    model = make_env("office").unwrapped.model()
    decorations = [s for s in range(model.n_states) if "decoration" in model.labels[s]]
    assert len(decorations) == 6
    for start in decorations:
        cell = make_env("office").unwrapped.cell_of(start)
        (episode,) = execute(COFFEE, office, make_env("office", start=cell), seed=0, record=True)
        assert episode.success, cell
        assert "decoration" not in set().union(*episode.labels), cell


class _IgnoresStartOption(gymnasium.Wrapper):
    """An env that drops reset options, as most third-party envs do."""

    def reset(self, *, seed=None, options=None):
        return self.env.reset(seed=seed)


def test_start_states(office):
    starts = [14, 50, 100]
    episodes = execute(COFFEE, office, make_env("office"), episodes=6, seed=0, start_states=starts)
    assert [e.start for e in episodes] == starts * 2
    assert all(e.success for e in episodes)
    with pytest.raises(InputError, match="did not start in state"):
        execute(COFFEE, office, _IgnoresStartOption(make_env("office")), episodes=5, seed=0, start_states=[14])
    with pytest.raises(InputError, match=START_OPTION):
        make_env("office").reset(options={START_OPTION: 108})


def test_seeded_runs_repeat(office):
    first = execute(COFFEE, office, make_env("office"), episodes=5, seed=3)
    again = execute(COFFEE, office, make_env("office"), episodes=5, seed=3)
    assert first == again and all(isinstance(e, Episode) for e in first)


def test_incompatible_inputs(office):
    env = make_env("office")
    with pytest.raises(InputError, match="@mail"):
        execute(Sequence(("coffee",), skill_text="{stage} & !@mail"), office, env)
    with pytest.raises(InputError, match="constraint 'mail'"):
        execute(Sequence(("coffee",), avoid="mail"), office, env)
    with pytest.raises(InputError, match="'tea'"):
        execute(Sequence(("tea",), avoid=None), office, env)
    with pytest.raises(InputError, match="env lacks"):
        execute(Sequence(("coffee",), propositions=("coffee", "tea"), avoid=None), office, env)
    with pytest.raises(InputError, match="episodes"):
        execute(COFFEE, office, env, episodes=0)
    with pytest.raises(InputError, match="max_steps"):
        execute(COFFEE, office, env, max_steps=0)
    with pytest.raises(InputError, match="observation space"):
        execute(Sequence(("coffee",), avoid=None, propositions=()), office, make_env("four-rooms"))
    with pytest.raises(InputError, match="composition"):
        execute(COFFEE, office, env, composition="fast")


def test_bundle_path_is_loaded_and_checked(office):
    (episode,) = execute(COFFEE, default_bundle("office"), make_env("office", start="classic"))
    assert episode.success
    from smc.errors import FormatError

    with pytest.raises(FormatError, match="another env"):
        execute(COFFEE, default_bundle("office"), make_env("office-sink"))


def test_unlabelled_env_refused(office):
    env: Any = gymnasium.make("FrozenLake-v1")
    primitives = load_bundle(default_bundle("frozen-lake"))
    with pytest.raises(InputError, match="labels"):
        execute(Sequence(("goal",), avoid=None, propositions=("goal",)), primitives, env)


class _OnlyTheProtocol:
    """Primitives that offer values per observation and nothing else (as a network-backed kind would)."""

    def __init__(self, tables: Any) -> None:
        self._tables = tables
        self.calls = 0

    propositions = property(lambda self: self._tables.propositions)
    constraints = property(lambda self: self._tables.constraints)
    goals = property(lambda self: self._tables.goals)
    gamma = property(lambda self: self._tables.gamma)
    env = property(lambda self: self._tables.env)
    n_actions = property(lambda self: self._tables.n_actions)
    method = property(lambda self: "a network")
    space = property(lambda self: self._tables.space)

    def values(self, observation: Any, violated: int) -> tuple[np.ndarray, np.ndarray]:
        self.calls += 1
        return self._tables.values(observation, violated)


def test_a_new_kind_of_primitives_runs_through_the_protocol_alone(office):
    from smc.skills import SkillPrimitives, tabular

    network = _OnlyTheProtocol(office)
    assert isinstance(network, SkillPrimitives) and not tabular(network)
    starts = list(make_env("office").unwrapped.model().start_states)[:10]
    plugged = execute(COFFEE, network, make_env("office"), start_states=starts, episodes=10, record=True)
    tables = execute(COFFEE, office, make_env("office"), start_states=starts, episodes=10, record=True)
    assert [e.actions for e in plugged] == [e.actions for e in tables]
    assert network.calls == sum(e.steps for e in plugged), "one evaluation per step"
    with pytest.raises(InputError, match="action tables need tabular primitives"):
        ZeroShotPolicy(COFFEE, network, composition="table")


def test_what_needs_tables_says_so_for_other_kinds(office):
    from smc.envs import model_of
    from smc.runtime.fewshot import learn_few_shot

    with pytest.raises(InputError, match="few-shot learning with the skill machine needs tabular primitives"):
        learn_few_shot(COFFEE, _OnlyTheProtocol(office), model_of(make_env("office")))


class _CountingSteps(gymnasium.Wrapper):
    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        self.steps = 0

    def step(self, action: Any) -> Any:
        self.steps += 1
        return self.env.step(action)


def test_ctrl_c_is_answered_within_one_step(office):
    """The executor polls ``should_stop`` (Ctrl-C's flag, smc.cli.common.interruptible) before every step.

    So the first Ctrl-C is answered after at most one step, however long
    the episode may run; and a step is bounded, since every architecture
    field a network bundle carries is (smc.limits).
    """
    env = _CountingSteps(make_env("office", start="classic"))
    polls: list[int] = []
    stopped = episodes_of(COFFEE, office, env, max_steps=10**6, should_stop=lambda: polls.append(env.steps) or len(polls) > 7)
    assert list(stopped) == []  # the episode under way is dropped
    assert env.steps == 7 and polls == list(range(8))  # one poll before each step, and one that stopped it
