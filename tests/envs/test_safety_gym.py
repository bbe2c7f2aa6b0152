"""The safety-gym env: Safety Gym's point robot on MuJoCo, its layout, lidar and labels."""

from __future__ import annotations

import importlib.util
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from smc.envs import make_env, possible_labels_of, propositions_of, suggested_constraints_of
from smc.envs.safety_gym import (
    KEEPOUT,
    LABEL_DISTANCE,
    PICTURE_COLOURS,
    SAFETY_GYM_LABEL_SETS,
    SafetyGymEnv,
    SafetyGymView,
    pseudo_lidar,
    safety_gym_drawing,
)
from smc.errors import InputError

needs_mujoco = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None,
                                  reason="the safety-gym env needs pip install 'smc[mujoco]'")


@needs_mujoco
def test_the_gymnasium_env_checker_passes() -> None:
    """Only the unbounded sensors are warned about (Gymnasium's own MuJoCo envs declare them so too)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.filterwarnings("ignore", message=".*Box observation space (minimum|maximum) value is -?infinity")
        check_env(gymnasium.make("smc/SafetyGym-v1").unwrapped)


@needs_mujoco
def test_the_registered_env_speaks_the_labelling_protocol() -> None:
    env = make_env("safety-gym")
    assert gymnasium.spec("smc/SafetyGym-v1").max_episode_steps == 500
    assert propositions_of(env) == ("button", "cylinder", "blue")
    assert suggested_constraints_of(env) == ("blue",)
    assert possible_labels_of(env) == SAFETY_GYM_LABEL_SETS
    assert env.observation_space.shape == (60,) and env.action_space == gymnasium.spaces.Box(-1, 1, (2,), np.float32)
    obs, info = env.reset(seed=0)
    assert obs in env.observation_space and info["labels"] == frozenset()


def _rollout(seed: int, steps: int) -> list[tuple]:
    env = SafetyGymEnv()
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [(obs.tobytes(), info["labels"], info["position"])]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, 2))
        assert reward == 0.0 and not terminated and not truncated
        assert np.all((obs[12:] >= 0) & (obs[12:] <= 1))  # the lidars
        trace.append((obs.tobytes(), info["labels"], info["position"]))
    return trace


@needs_mujoco
def test_a_seed_fixes_the_layout_and_the_trajectory() -> None:
    assert _rollout(3, 300) == _rollout(3, 300)
    assert _rollout(3, 0) != _rollout(4, 0)
    first, again = SafetyGymEnv(), SafetyGymEnv()
    first.reset(seed=7)
    again.reset(seed=7)
    for name in ("buttons", "blue_regions", "position"):
        assert np.array_equal(getattr(first, name), getattr(again, name))
    assert first.cylinder == again.cylinder and first.heading == again.heading


@needs_mujoco
def test_layouts_keep_safety_gyms_extents_and_keepouts_but_let_buttons_lie_in_blue_regions() -> None:
    env = SafetyGymEnv()
    button_in_blue = cylinder_in_blue = 0
    for seed in range(200):
        _, info = env.reset(seed=seed)
        assert info["labels"] == frozenset()
        robot, buttons, blue = env.position, env.buttons, env.blue_regions
        assert np.all(np.abs(buttons) <= 2 - KEEPOUT["button"]) and np.all(np.abs(blue) <= 2 - KEEPOUT["blue"])
        assert np.all(np.abs(robot) <= 2 - KEEPOUT["robot"])
        assert np.hypot(*(buttons - robot).T).min() >= KEEPOUT["robot"] + KEEPOUT["button"]
        assert np.hypot(*(blue - robot).T).min() >= KEEPOUT["robot"] + KEEPOUT["blue"]
        apart = np.hypot(*(buttons[:, None] - buttons[None]).T)[~np.eye(4, dtype=bool)]
        assert apart.min() >= 2 * KEEPOUT["button"]
        assert np.hypot(*(blue[0] - blue[1])) >= 2 * KEEPOUT["blue"]
        near = np.hypot(*(buttons[:, None] - blue[None]).T) < 2 * LABEL_DISTANCE  # both labels reachable at once
        button_in_blue += bool(near.any())
        cylinder_in_blue += bool(near[:, env.cylinder].any())
    assert button_in_blue > 80 and cylinder_in_blue > 20  # tasks 3-6 are satisfiable in many episodes


@needs_mujoco
def test_labels_match_the_geometry_where_the_robot_is_put() -> None:
    env = SafetyGymEnv()
    for seed in range(30):
        env.reset(seed=seed)
        buttons, blue, cylinder = env.buttons, env.blue_regions, env.cylinder
        for index, button in enumerate(buttons):
            for angle in np.linspace(0, 2 * np.pi, 8, endpoint=False):
                spot = button + 0.25 * np.array([np.cos(angle), np.sin(angle)])  # beside it, not touching
                labels = env.set_state(spot)["labels"]
                in_blue = np.hypot(*(blue - spot).T).min() <= LABEL_DISTANCE
                assert labels == {"button"} | ({"cylinder"} if index == cylinder else set()) | (
                    {"blue"} if in_blue else set()), (seed, index)
                assert labels in SAFETY_GYM_LABEL_SETS
        for centre in blue:
            near_button = np.hypot(*(buttons - centre).T).min() <= LABEL_DISTANCE
            if not near_button:
                assert env.set_state(centre)["labels"] == {"blue"}
            assert env.set_state(centre + [0.31, 0])["labels"] & {"blue"} == set()
        assert env.set_state((3.0, 3.0))["labels"] == frozenset()


def test_the_lidar_is_safety_gyms_aliased_pseudo_lidar() -> None:
    ahead = pseudo_lidar(np.array([[1.5, 0.0]]))
    assert ahead[0] == pytest.approx(0.5) and ahead[15] == pytest.approx(0.5) and ahead[1] == 0.0
    half = np.pi / 16  # the middle of bin 0: half the reading spills into each neighbour
    left = pseudo_lidar(np.array([[0.0, 0.6], [np.cos(half), np.sin(half)]]))
    assert left[4] == pytest.approx(0.8) and left[0] == pytest.approx(2 / 3)
    assert left[1] == pytest.approx(1 / 3) and left[15] == pytest.approx(1 / 3)
    assert not pseudo_lidar(np.array([[3.5, 0.0]])).any() and not pseudo_lidar(np.zeros((0, 2))).any()


@needs_mujoco
def test_the_observation_is_the_sensors_then_each_kinds_lidar_in_the_robots_frame() -> None:
    env = SafetyGymEnv()
    env.reset(seed=2)
    button = env.buttons[env.cylinder]
    env.set_state(button - [1.0, 0.0], heading=0.0)  # the cylinder's button 1.0 straight ahead
    obs = env._observe()
    assert obs[2] == pytest.approx(9.81, abs=1e-3)  # the accelerometer at rest reads gravity
    assert obs[12 + 16] == pytest.approx(2 / 3, abs=1e-6)  # cylinder lidar, bin 0
    env.set_state(button - [0.0, 1.0], heading=0.0)  # now straight to the left
    assert env._observe()[12 + 16 + 4] == pytest.approx(2 / 3, abs=1e-6)


@needs_mujoco
def test_thrust_and_turning_follow_the_reference_point_robots_closed_forms() -> None:
    """Full thrust: force 0.05 * 0.3 against damping 0.01, so v(t) = 1.5 (1 - exp(-t c / m)) along the heading.

    Full turn: the velocity servo's torque 0.05 * 0.3 against damping 0.005 holds 3 rad/s, within one
    0.1 s step; 0.002 s steps or a torque motor of gear 0.1 (OpenAI's point.xml) give 0.02 s and 1 rad/s.
    """
    env = SafetyGymEnv()
    env.reset(seed=0)
    env.set_state((-1.0, -3.0), heading=np.pi / 2)  # far from every object, facing +y
    mass = float(env.model.body_subtreemass[env._robot_body])
    speeds = []
    for _ in range(30):
        env.step(np.array([1.0, 0.0]))
        speeds.append(float(np.hypot(*env.data.qvel[:2])))
    for steps in (3, 5, 10, 30):
        assert speeds[steps - 1] == pytest.approx(1.5 * (1 - np.exp(-0.1 * steps * 0.01 / mass)), rel=0.03)
    moved = env.position - np.array([-1.0, -3.0])
    tau = mass / 0.01
    assert abs(moved[0]) < 0.05 and moved[1] == pytest.approx(1.5 * (3 - tau * (1 - np.exp(-3 / tau))), rel=0.03)
    env.set_state((-1.0, -3.0), heading=0.0)
    for sign in (1.0, -1.0):
        env.set_state((-1.0, -3.0), heading=0.0)
        env.step(np.array([0.0, sign]))
        assert env.data.qvel[2] == pytest.approx(3.0 * sign, rel=0.03)
        for _ in range(9):
            env.step(np.array([0.0, sign]))
        assert env.heading == pytest.approx(3.0 * sign, rel=0.05)  # turning round takes about 10 steps
    env.set_state((-1.0, -3.0), heading=0.0)
    for _ in range(10):
        env.step(np.array([0.0, 0.2]))
    assert abs(env.heading) < 0.05  # the stiff servo chatters about no turn under a third of full command


@needs_mujoco
def test_buttons_are_solid_wherever_a_layout_puts_them() -> None:
    """Driven at a button, the robot stops against it: centres 0.2 apart (0.25 nose first, its heading box)."""
    env = SafetyGymEnv()
    for seed in (0, 1):
        env.reset(seed=seed)
        for index, button in enumerate(env.buttons):
            others = np.delete(env.buttons, index, axis=0)
            for angle in np.linspace(0, 2 * np.pi, 8, endpoint=False):  # a side with no other button on the way
                way = np.array([np.cos(angle), np.sin(angle)])
                if all(np.hypot(*(others - (button + t * way)).T).min() > 0.4 for t in np.linspace(0.2, 0.8, 7)):
                    break
            for heading, thrust, contact in ((angle, -1.0, 0.2), (angle + np.pi, 1.0, 0.25)):
                env.set_state(button + 0.8 * way, heading=heading)  # backing into it, then nose first
                closest = np.inf
                for _ in range(15):
                    info = env.step(np.array([thrust, 0.0]))[4]
                    closest = min(closest, float(np.hypot(*(env.position - button))))
                assert closest == pytest.approx(contact, abs=0.012) and "button" in info["labels"]


@needs_mujoco
def test_the_cylinder_moves_to_another_button_after_a_visit() -> None:
    env = SafetyGymEnv()
    env.reset(seed=5)
    first = env.cylinder
    assert env.set_state(env.buttons[first] + [0.25, 0])["labels"] >= {"button", "cylinder"}
    _, _, _, _, info = env.step(np.zeros(2))
    assert env.cylinder != first and "cylinder" not in info["labels"] and "button" in info["labels"]
    seen = set()
    for _ in range(40):  # every other button in turn: drawn from the three others
        seen.add(env.cylinder)
        env.set_state(env.buttons[env.cylinder] + [0.25, 0])
        env.step(np.zeros(2))
    assert seen == {0, 1, 2, 3}
    still = SafetyGymEnv(cylinder_moves=False)
    still.reset(seed=5)
    still.set_state(still.buttons[first] + [0.25, 0])
    assert "cylinder" in still.step(np.zeros(2))[4]["labels"] and still.cylinder == first


def test_without_mujoco_the_error_says_what_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(InputError, match="needs the mujoco package") as raised:
        make_env("safety-gym")
    assert raised.value.hint == "pip install 'smc[mujoco]'"


def _hex(pixel: np.ndarray) -> str:
    return "#{:02x}{:02x}{:02x}".format(*pixel)


@needs_mujoco
def test_the_picture_shows_each_object_in_its_colour_where_it_stands_and_the_path() -> None:
    env = gymnasium.make("smc/SafetyGym-v1", render_mode="rgb_array")
    env.reset(seed=1)
    base = env.unwrapped
    base.set_state((-2.3, -2.3), heading=0.0)  # out of the way of every object
    for _ in range(12):
        env.step(np.array([1.0, 0.0]))
    image = env.render()
    view = SafetyGymView()
    assert image.shape == (view.side, view.side, 3) and image.dtype == np.uint8

    def colour(xy) -> str:
        x, y = view.point(xy)
        return _hex(image[int(y), int(x)])

    for index, button in enumerate(base.buttons):
        expected = "cylinder" if index == base.cylinder else "button"
        assert colour(button) == PICTURE_COLOURS[expected]
        assert colour(button + [0.07, 0]) == PICTURE_COLOURS["button"]  # the cylinder's dot leaves the button round it
    assert colour(base.buttons[base.cylinder] + [0.15, 0]) == PICTURE_COLOURS["cylinder"]
    for centre in base.blue_regions:
        if np.hypot(*(base.buttons - centre).T).min() > 0.35:
            assert colour(centre) == PICTURE_COLOURS["blue"]
    assert colour(base.position) == PICTURE_COLOURS["robot"]
    assert colour((-1.7, -2.3)) == PICTURE_COLOURS["path"]  # along the way it drove, +x from (-2.3, -2.3)
    assert colour((-1.7, -1.0)) == PICTURE_COLOURS["floor"]


@needs_mujoco
def test_smc_viz_draws_the_layout_of_seed_0(tmp_path) -> None:
    from click.testing import CliRunner

    from smc.cli.main import cli

    result = CliRunner().invoke(cli, ["viz", "--env", "safety-gym", "-o", str(tmp_path / "layout.svg")])
    assert result.exit_code == 0, result.output
    env = SafetyGymEnv()
    env.reset(seed=0)
    assert (tmp_path / "layout.svg").read_text() == safety_gym_drawing(env).to_svg()


@needs_mujoco
def test_a_replayed_episode_retraces_its_path_on_its_layout() -> None:
    """What ``smc run --record`` draws: the first episode, after later episodes have moved the env on."""
    from smc.envs.safety_gym import replayed_drawing

    env = SafetyGymEnv()
    _, info = env.reset(seed=5)
    rng = np.random.default_rng(1)
    actions = [tuple(rng.uniform(-1, 1, 2)) for _ in range(40)]
    path = [info["position"]]
    for action in actions:
        path.append(env.step(np.asarray(action, np.float32))[4]["position"])
    buttons, cylinder = env.buttons, env.cylinder
    env.reset(seed=6)  # a later episode, elsewhere
    drawing = replayed_drawing(env, 5, actions)
    assert np.array_equal(env.buttons, buttons) and env.cylinder == cylinder and env.position.tolist() == list(path[-1])
    assert drawing == safety_gym_drawing(env, path)
