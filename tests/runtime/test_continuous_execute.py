"""The executor over a Box of actions: per goal the composition is Q_MAX or Q_MIN, and that function's actor acts.

The actors and critics are linear and set by hand (no hidden layer), so each
goal's actor actions and critic values are known: the chosen action is
checked against the one the composition picks, not against a learner.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium
import numpy as np
import pytest

from smc.errors import InputError
from smc.logic.boolexpr import BoolExpr, from_formula

pytest.importorskip("torch", reason="TD3 needs pip install 'smc[deep]'")

from smc.logic import parse_formula  # noqa: E402
from smc.runtime.execute import ContinuousPolicy, check_compatible, execute  # noqa: E402
from smc.skills.goals import ConstraintSpace  # noqa: E402
from smc.skills.protocol import ContinuousSkillPrimitives, fingerprint_of  # noqa: E402
from smc.skills.td3 import ActorCriticPrimitives, ActorCriticSpec  # noqa: E402
from tests.skills.test_td3 import Reach  # noqa: E402

#: How much each critic's value moves per unit of action: the values are read at the actor's own action.
SLOPE = {"q_max": 0.2, "q_min": -0.5}


def hand_made(actions: dict[str, tuple[float, float]], values: dict[str, tuple[float, float]]) -> ActorCriticPrimitives:
    """Primitives over Reach's goals ``{}`` and ``{right}`` whose actors and critics give exactly these per goal.

    A row is ``[x, one-hot({}), one-hot({right})]``; an actor is
    ``tanh(w . row)``, a critic ``w . [row, a] + b``.
    """
    space = ConstraintSpace(())
    goals = space.goals_of([frozenset(), frozenset({"right"})])
    spec = ActorCriticSpec(observation_size=1, constraints=0, goals=2, hidden=(), low=(-1.0,), high=(1.0,))
    weights: dict[str, np.ndarray] = {}
    for name in ("q_max", "q_min"):
        weights[f"{name}.actor.body.0.weight"] = np.array([[0.0, *np.arctanh(actions[name])]], np.float32)
        weights[f"{name}.actor.body.0.bias"] = np.zeros(1, np.float32)
        bases = [v - SLOPE[name] * a for v, a in zip(values[name], actions[name])]
        for twin in ("q1", "q2"):
            weights[f"{name}.critic.{twin}.0.weight"] = np.array([[0.0, *bases, SLOPE[name]]], np.float32)
            weights[f"{name}.critic.{twin}.0.bias"] = np.zeros(1, np.float32)
    return ActorCriticPrimitives(spec, weights, goals=goals, constraints=(), gamma=0.9, env=fingerprint_of(Reach()))


@dataclass(frozen=True)
class OneState:
    """A skill machine of one non-terminal state with the given skill (all :class:`ContinuousPolicy` reads)."""

    expression: BoolExpr
    states: int = 1
    terminal_states: frozenset[int] = frozenset()

    def skill(self, state: int) -> BoolExpr:
        return self.expression


ACTIONS = {"q_max": (0.5, -0.5), "q_min": (0.2, -0.3)}


@pytest.mark.parametrize(("skill", "q_max_values", "goal", "uses_max"), [
    # right: Q_MIN at {}, Q_MAX at {right}; Q_MIN({}) = 0.6 beats Q_MAX({right}) = 0.5: Q_MIN's actor for {}
    ("right", (0.8, 0.5), 0, False),
    # ... and once Q_MAX({right}) = 0.9 is the best composed value, Q_MAX's actor for {right}
    ("right", (0.8, 0.9), 1, True),
    # !right: Q_MAX at {}, Q_MIN at {right}
    ("!right", (0.8, 0.5), 0, True),
    # right & !right: Q_MIN at every goal
    ("right & !right", (0.8, 0.9), 0, False),
])
def test_the_action_is_the_actor_of_the_function_the_composition_equals(skill, q_max_values, goal, uses_max) -> None:
    primitives = hand_made(ACTIONS, {"q_max": q_max_values, "q_min": (0.6, 0.1)})
    assert isinstance(primitives, ContinuousSkillPrimitives)
    policy = ContinuousPolicy(OneState(from_formula(parse_formula(skill))), primitives)
    chosen, chosen_max, action = policy.choose(0, np.array([0.1], np.float32), 0)
    assert (chosen, chosen_max) == (goal, uses_max)
    np.testing.assert_allclose(action, [ACTIONS["q_max" if uses_max else "q_min"][goal]], rtol=1e-5)


def test_all_goals_are_evaluated_in_one_pass_at_each_actors_own_action() -> None:
    primitives = hand_made(ACTIONS, {"q_max": (0.8, 0.5), "q_min": (0.6, 0.1)})
    actions, values = primitives.act(np.array([[0.1], [-0.4]], np.float32), [0, 0])
    assert actions.shape == (2, 2, 2, 1) and values.shape == (2, 2, 2)
    np.testing.assert_allclose(actions[0, :, :, 0], [ACTIONS["q_max"], ACTIONS["q_min"]], rtol=1e-5)
    np.testing.assert_allclose(values[1], [[0.8, 0.5], [0.6, 0.1]], rtol=1e-5)


def test_an_episode_runs_on_the_actor_actions_and_records_them_as_floats() -> None:
    from smc.automata.translate import translate
    from smc.documents import Source
    from smc.machines.reward import reward_machine
    from smc.machines.skill import skill_machine

    primitives = hand_made({"q_max": (-0.9, 0.9), "q_min": (0.0, 0.0)}, {"q_max": (0.2, 0.9), "q_min": (0.0, 0.0)})
    machine = skill_machine(reward_machine(translate(parse_formula("F right"))), source=Source("F right"),
                            alphabet=Reach().possible_labels())
    (episode,) = execute(machine, primitives, Reach(), seed=0, record=True, max_steps=20)
    assert episode.outcome == "success" and 1 <= episode.steps <= 4
    assert all(a == pytest.approx((0.9,)) for a in episode.actions)  # Q_MAX's actor for {right}, every step


def test_the_env_must_act_in_the_bundles_action_box() -> None:
    primitives = hand_made(ACTIONS, {"q_max": (0.8, 0.5), "q_min": (0.6, 0.1)})
    machine = OneState(from_formula(parse_formula("right")))
    machine_props = type("M", (), {"constraints": (), "propositions": ("right",), "states": 1, "terminal_states": frozenset(),
                                   "skill": lambda self, u: machine.expression})()
    wider = Reach()
    wider.action_space = gymnasium.spaces.Box(-2, 2, (1,), np.float32)
    with pytest.raises(InputError, match=r"does not match the bundle's actions, a Box from \[-1.0\] to \[1.0\]"):
        check_compatible(machine_props, primitives, wider)
    discrete = Reach()
    discrete.action_space = gymnasium.spaces.Discrete(3)
    with pytest.raises(InputError, match=r"action space Discrete\(3\) does not match the bundle's actions, a Box"):
        check_compatible(machine_props, primitives, discrete)
