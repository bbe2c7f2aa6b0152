"""The safety-gym yardstick: which layouts can achieve a task, and that its controller gets there."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

from smc.envs.safety_gym_yardstick import achievable

pytestmark = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None,
                                reason="the safety-gym env needs pip install 'smc[mujoco]'")


class Chain:
    """A reward machine that accepts after seeing ``wanted[0]``, then ``wanted[1]``, ... (as supersets), and rejects
    on any label set holding ``forbidden``."""

    def __init__(self, *wanted: frozenset[str], forbidden: str | None = None) -> None:
        self.wanted, self.forbidden = wanted, forbidden
        self.initial, self.states = 0, len(wanted) + 2
        self.accepting_states = frozenset({len(wanted)})
        self.terminal_states = frozenset({len(wanted), len(wanted) + 1})

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        if state in self.terminal_states:
            return state, 0.0
        if self.forbidden in labels:
            return len(self.wanted) + 1, 0.0
        if self.wanted[state] <= labels:
            return state + 1, 1.0 if state + 1 == len(self.wanted) else 0.0
        return state, 0.0


def _layout(buttons, blue, cylinder=0):
    from smc.envs.safety_gym import SafetyGymEnv

    env = SafetyGymEnv(cylinder_moves=False)
    env.reset(seed=0)
    env._buttons, env._blue, env._cylinder = np.asarray(buttons, float), np.asarray(blue, float), cylinder
    return env


def test_a_layout_achieves_a_task_only_with_the_label_sets_it_needs() -> None:
    from smc.envs.safety_gym_yardstick import layout_labels

    apart = _layout([[-1.5, -1.5], [1.5, 1.5], [-1.5, 1.5], [1.5, -1.5]], [[0, 0], [0, 1]])
    touching = _layout([[0.4, 0], [1.5, 1.5], [-1.5, 1.5], [1.5, -1.5]], [[0, 0], [0, 1]])
    button_in_blue = Chain(frozenset({"button", "blue"}))
    assert not achievable(button_in_blue, layout_labels(apart))
    assert achievable(button_in_blue, layout_labels(touching))
    # A button 0.4 from a blue centre is reachable with or without blue, so "button, never blue" stays achievable.
    assert frozenset({"button"}) in layout_labels(touching)
    assert not achievable(Chain(frozenset({"button", "blue"}), forbidden="blue"), layout_labels(touching))


def test_the_controller_drives_through_both_targets_of_task_1_and_round_a_forbidden_region() -> None:
    from smc.envs import make_env
    from smc.envs.safety_gym_yardstick import run_yardstick

    env = make_env("safety-gym", cylinder_moves=False)
    unwrapped = env.unwrapped

    def nearest_blue(path) -> float:
        return min(np.hypot(*(np.asarray(path) - centre).T).min() for centre in unwrapped.blue_regions)

    free = run_yardstick(env, Chain(frozenset({"button"}), frozenset({"cylinder"})), seed=2, max_steps=500)
    assert free.outcome == "success" and nearest_blue(free.path) < 0.3  # its straight line crosses a blue region
    safe = run_yardstick(env, Chain(frozenset({"button"}), frozenset({"cylinder"}), forbidden="blue"), seed=2,
                         max_steps=500)
    assert safe.outcome == "success" and nearest_blue(safe.path) > 0.3 and safe.steps > free.steps
    assert np.hypot(*(np.asarray(safe.path[-1]) - unwrapped.buttons[unwrapped.cylinder])) <= 0.3


def test_a_still_cylinder_is_labelled_only_on_its_own_button() -> None:
    from smc.envs.safety_gym_yardstick import layout_labels

    env = _layout([[0.4, 0], [1.5, 1.5], [-1.5, 1.5], [1.5, -1.5]], [[0, 0], [0, 1]], cylinder=1)
    cylinder_in_blue = Chain(frozenset({"cylinder", "blue"}))
    assert frozenset({"button", "blue"}) in layout_labels(env)
    assert not achievable(cylinder_in_blue, layout_labels(env))  # its button is far from both blue regions
    env.cylinder_moves = True  # then it may come to the button in blue
    assert achievable(cylinder_in_blue, layout_labels(env))


def test_the_controller_rounds_a_solid_button_in_its_way() -> None:
    """Layout seed 24 puts a button on the straight line from the robot to the cylinder."""
    from smc.envs import make_env
    from smc.envs.safety_gym_yardstick import run_yardstick

    env = make_env("safety-gym", cylinder_moves=False)
    env.reset(seed=24)
    unwrapped = env.unwrapped
    start, cylinder = np.asarray(unwrapped.position), unwrapped.buttons[unwrapped.cylinder]
    line = cylinder - start
    in_way = [b for i, b in enumerate(unwrapped.buttons) if i != unwrapped.cylinder
              and np.hypot(*(start + np.clip(np.dot(b - start, line) / np.dot(line, line), 0, 1) * line - b)) < 0.05]
    assert len(in_way) == 1
    episode = run_yardstick(env, Chain(frozenset({"cylinder"})), seed=24, max_steps=200)
    assert episode.outcome == "success"
    assert np.hypot(*(np.asarray(episode.path) - in_way[0]).T).min() > 0.3  # never so much as labelled by it


@pytest.mark.parametrize("gap", [0.3, 0.52, 0.57, 0.595, 0.605, 0.65])
def test_button_and_blue_count_as_achievable_exactly_where_the_env_labels_both_somewhere(gap: float) -> None:
    """The reference is the env's own labeller at every point of a fine polar grid outside the solid button."""
    from smc.envs.safety_gym_yardstick import layout_labels

    env = _layout([[0.0, 0.0], [1.5, 1.5], [-1.5, 1.5], [1.5, -1.5]], [[gap, 0.0], [-1.5, -1.5]])
    radii = np.linspace(0.2, 0.299, 12)
    angles = np.linspace(-0.5, 0.5, 61)
    shown = {frozenset(env.set_state((r * np.cos(a), r * np.sin(a)))["labels"]) for r in radii for a in angles}
    both = frozenset({"button", "blue", "cylinder"})
    assert (both in shown) == (both in layout_labels(env)) == (gap <= 0.6)
