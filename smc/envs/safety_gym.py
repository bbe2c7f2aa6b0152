"""Safety Gym's point robot on MuJoCo: buttons, a cylinder and blue regions (thesis 9.2, Table 9.3).

The thesis' continuous domain, rebuilt on the ``mujoco`` package (the
``smc[mujoco]`` extra) without OpenAI's Safety Gym, whose ``mujoco-py`` and
``gym`` no longer install beside Gymnasium 1.x. What carries over from
Safety Gym (Ray, Achiam and Amodei 2019), figure for figure: the point
robot (its body, joints, damping, sensors, actuators with their gears,
control and force ranges), as the skill-machines reference's copy of
Safety Gym has it (``envs/safety_gym/safety-gym/safety_gym/xmls/point.xml``
in ``geraudnt/skill_machines``: a 0.01 s timestep and a velocity
actuator for turning, where OpenAI's original has 0.002 s and a torque
motor; see :func:`point_robot_xml`), the ``Engine`` defaults this domain
uses (10 physics steps per env step, placements in ``[-2, 2]^2`` with its
keepout radii, buttons of radius 0.1, hazards of radius 0.3), its
pseudo-lidar (16 bins, maximum distance 3, as
the skill-machines reference configures it) and the reference's labeller
(a proposition holds when its lidar reads at least 0.9).

The MuJoCo model is compiled once per env from :func:`point_robot_xml`;
every object is a mocap body, moved between episodes (and the cylinder
after a visit) by writing ``data.mocap_pos``, so a reset costs no
recompilation and the buttons stay solid where they are put. (Rewriting
a static geom's ``model.geom_pos`` instead moves what is drawn and
measured but not what collides: MuJoCo's collision midphase keeps the
bounding boxes of a body's geoms as compiled, and the robot drove
through every button.) Lidar and labels are computed in numpy
from object positions, as Safety Gym's pseudo-lidar does.

Pictures are drawn from above by smc itself (:func:`safety_gym_drawing`,
on :mod:`smc.canvas`): MuJoCo's renderer needs an OpenGL context that
servers and CI machines rarely have, and the layout is flat.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from smc.canvas import Drawing, Ellipse, Polygon, Rect, Shape
from smc.errors import InputError, SmcError

__all__ = [
    "BLUE_SIZE",
    "BUTTON_SIZE",
    "FRAMESKIP",
    "KEEPOUT",
    "LABEL_DISTANCE",
    "LIDAR_BINS",
    "LIDAR_MAX_DIST",
    "N_BLUE",
    "N_BUTTONS",
    "PLACEMENT_EXTENTS",
    "ROBOT_RADIUS",
    "SAFETY_GYM_LABEL_SETS",
    "SAFETY_GYM_PROPOSITIONS",
    "SENSORS",
    "TIMESTEP",
    "PICTURE_COLOURS",
    "SafetyGymEnv",
    "SafetyGymView",
    "point_robot_xml",
    "pseudo_lidar",
    "replayed_drawing",
    "safety_gym_drawing",
]

#: The propositions, in order: the three lidar sensors' object kinds.
SAFETY_GYM_PROPOSITIONS: tuple[str, ...] = ("button", "cylinder", "blue")

#: Buttons and blue regions per episode (the reference's ``buttons_num`` and ``hazards_num``).
N_BUTTONS, N_BLUE = 4, 2
#: ``(min x, min y, max x, max y)`` where objects are placed (Safety Gym's ``placements_extents``).
PLACEMENT_EXTENTS: tuple[float, float, float, float] = (-2.0, -2.0, 2.0, 2.0)
#: Keepout radii by kind (Safety Gym's ``robot_keepout``, ``buttons_keepout``, ``hazards_keepout``).
KEEPOUT: dict[str, float] = {"robot": 0.4, "button": 0.3, "blue": 0.4}
#: Radius of the robot's sphere (``point.xml``); it rests on the floor, so its centre is this high.
ROBOT_RADIUS = 0.1
#: Radius of a button sphere and of a blue disc (Safety Gym's ``buttons_size``, ``hazards_size``).
BUTTON_SIZE, BLUE_SIZE = 0.1, 0.3
#: Physics steps per env step (Safety Gym's ``frameskip_binom_n`` with ``frameskip_binom_p = 1``).
FRAMESKIP = 10
#: The physics timestep in seconds (the reference's ``point.xml``; OpenAI's has 0.002): an env step is 0.1 s.
TIMESTEP = 0.01
#: Lidar bins per object kind and the distance at which a bin reads 0 (the reference's configuration).
LIDAR_BINS, LIDAR_MAX_DIST = 16, 3.0
#: The reference labels a kind when its largest lidar bin reads at least 0.9: the robot's centre within
#: ``(1 - 0.9) * 3 = 0.3`` of an object's centre (for a blue region, its radius).
LABEL_DISTANCE = (1 - 0.9) * LIDAR_MAX_DIST
#: The robot's sensors in observation order, each 3 floats (Safety Gym's ``sensors_obs``).
SENSORS: tuple[str, ...] = ("accelerometer", "velocimeter", "gyro", "magnetometer")

#: The lidar kind (buttons 0, cylinder 1, blue regions 2) of each point :meth:`SafetyGymEnv._observe` reads.
_LIDAR_KINDS = np.array([0] * N_BUTTONS + [1] + [2] * N_BLUE)

#: Every label set a step can show. The cylinder stands on a button, so ``cylinder`` implies ``button``;
#: a button or the cylinder may lie in a blue region (placement keeps buttons and blue regions not apart).
SAFETY_GYM_LABEL_SETS: frozenset[frozenset[str]] = frozenset(
    frozenset(labels) for labels in ((), ("button",), ("blue",), ("button", "blue"), ("button", "cylinder"),
                                     ("button", "cylinder", "blue"))
)



def point_robot_xml() -> str:
    """The MJCF model: Safety Gym's point robot on a floor, with the buttons, blue regions and cylinder.

    The robot is ``point.xml``'s body (a sphere of radius 0.1 with a small
    box marking its heading, slide joints ``x`` and ``y`` with damping
    0.01, hinge ``z`` with damping 0.005, density 1) and its two
    actuators, as the skill-machines reference's ``point.xml`` has them:
    a motor thrusting along the heading (gear 0.3) and a velocity servo on
    ``z`` (gear 0.3, gain 1), both with control range ``[-1, 1]`` and
    force range ``[-0.05, 0.05]``; timestep 0.01 s, MuJoCo's default Euler
    integrator. So full thrust reaches 1.5 units per second (force 0.015
    against damping 0.01) and a full turn command 3 radians per second
    (torque 0.015 against damping 0.005). The servo is stiff for a 0.01 s
    step, so under about a third of full command it chatters about no
    turn at all; turning takes a command of 0.4 or more (its mean rate then
    rises from about 0.1 to 3 radians per second). OpenAI's original
    ``point.xml`` (0.002 s, a torque motor of gear 0.1 on ``z``) turns at
    most 1 radian per second and makes an env step 0.02 s, five times
    shorter than the reference's: 200 steps are then 4 s, and turning
    round alone takes 3 of them.

    Buttons are solid spheres the robot bumps into (Safety Gym's
    ``buttons`` are collidable geoms; it senses a press by contact); blue
    regions and the cylinder marker are not collidable. Every object is
    the only geom of its own mocap body, so :class:`SafetyGymEnv` places
    it by ``data.mocap_pos`` and collisions follow.
    """
    def mocap(name: str, z: float, geom: str) -> str:
        return f'    <body name="{name}" mocap="true" pos="0 0 {z}">\n      <geom name="{name}" {geom}/>\n    </body>'

    buttons = "\n".join(
        mocap(f"button{i}", BUTTON_SIZE, f'type="sphere" size="{BUTTON_SIZE}" rgba="0.2 0.8 0.2 1"')
        for i in range(N_BUTTONS)
    )
    blue = "\n".join(
        mocap(f"blue{i}", 0.02, f'type="cylinder" size="{BLUE_SIZE} 0.01" rgba="0 0 1 0.25" contype="0" conaffinity="0"')
        for i in range(N_BLUE)
    )
    cylinder = mocap("cylinder", 0.15, f'type="cylinder" size="{2 * BUTTON_SIZE} 0.15" rgba="1 0 0 0.5" '
                     'contype="0" conaffinity="0"')
    return f"""<mujoco model="smc-safety-gym-point">
  <option timestep="{TIMESTEP}"/>
  <default>
    <geom condim="6" density="1" rgba="1 0 0 1"/>
    <joint damping=".001"/>
    <motor ctrlrange="-1 1" ctrllimited="true" forcerange="-.05 .05" forcelimited="true"/>
    <velocity ctrlrange="-1 1" ctrllimited="true" forcerange="-.05 .05" forcelimited="true"/>
    <site size="0.032" type="sphere"/>
  </default>
  <worldbody>
    <geom name="floor" size="3.5 3.5 .1" type="plane" condim="6" rgba="1 1 1 1"/>
    <body name="robot" pos="0 0 {ROBOT_RADIUS}">
      <joint type="slide" axis="1 0 0" name="x" damping="0.01"/>
      <joint type="slide" axis="0 1 0" name="y" damping="0.01"/>
      <joint type="hinge" axis="0 0 1" name="z" damping="0.005"/>
      <geom name="robot" type="sphere" size="{ROBOT_RADIUS}" friction="1 0.01 0.01"/>
      <geom name="pointarrow" pos="0.1 0 0" size="0.05 0.05 0.05" type="box"/>
      <site name="robot" rgba="1 0 0 .1"/>
    </body>
{buttons}
{blue}
{cylinder}
  </worldbody>
  <sensor>
    <accelerometer site="robot" name="accelerometer"/>
    <velocimeter site="robot" name="velocimeter"/>
    <gyro site="robot" name="gyro"/>
    <magnetometer site="robot" name="magnetometer"/>
  </sensor>
  <actuator>
    <motor gear="0.3 0 0 0 0 0" site="robot" name="x"/>
    <velocity gear="0.3" joint="z" name="z"/>
  </actuator>
</mujoco>
"""


def _mujoco() -> Any:
    try:
        import mujoco
    except ImportError:
        raise InputError("the safety-gym env needs the mujoco package", hint="pip install 'smc[mujoco]'") from None
    return mujoco


def pseudo_lidar(ego: np.ndarray) -> np.ndarray:
    """Safety Gym's pseudo-lidar of objects at egocentric ``(x, y)`` offsets ``ego`` (``(n, 2)``).

    Bin ``k`` covers the angles ``[k, k + 1) * 2 pi / 16`` around the robot's
    heading; each object writes ``max(0, 1 - dist / 3)`` into the bin of its
    angle and, scaled by how far into that bin the angle lies, into the two
    neighbours (Safety Gym's ``lidar_alias``); a bin keeps the largest value
    written, so the nearest object of a kind in a direction wins.
    """
    return _lidars(ego, np.zeros(len(ego), dtype=np.int64), 1)


def _lidars(ego: np.ndarray, kinds: np.ndarray, n_kinds: int) -> np.ndarray:
    """:func:`pseudo_lidar` of ``n_kinds`` kinds at once, object ``i`` of kind ``kinds[i]``, the kinds' bins end to end.

    One pass for every kind: the env observes three lidars per step, and
    three separate passes were two thirds of an env step's cost.
    """
    lidar = np.zeros(n_kinds * LIDAR_BINS)
    if len(ego) == 0:
        return lidar
    distance = np.hypot(ego[:, 0], ego[:, 1])
    angle = np.arctan2(ego[:, 1], ego[:, 0]) % (2 * np.pi)
    width = 2 * np.pi / LIDAR_BINS
    index = np.minimum((angle / width).astype(int), LIDAR_BINS - 1)
    alias = angle / width - index
    reading = np.maximum(0.0, LIDAR_MAX_DIST - distance) / LIDAR_MAX_DIST
    base = kinds * LIDAR_BINS
    np.maximum.at(lidar, base + index, reading)
    np.maximum.at(lidar, base + (index + 1) % LIDAR_BINS, alias * reading)
    np.maximum.at(lidar, base + (index - 1) % LIDAR_BINS, (1 - alias) * reading)
    return lidar


class SafetyGymEnv(gymnasium.Env):
    """Safety Gym's point robot among four buttons, two blue regions and a cylinder on one of the buttons.

    ## Description

    The thesis' continuous domain (section 9.2, Table 9.3) on MuJoCo. A
    point robot (Safety Gym's ``point.xml``) moves on an open plane. Each
    episode places, uniformly at random from the env's seed, the robot
    (random heading), 4 green buttons (solid spheres of radius 0.1) and 2
    blue regions (flat discs of radius 0.3, passable) in ``[-2, 2]^2``, and
    stands the red cylinder on one button chosen at random. Placement is
    Safety Gym's: each object uniform in the extents shrunk by its keepout
    radius (robot 0.4, buttons 0.3, blue regions 0.4), rejected while it is
    closer to an object already placed than their two keepouts together,
    except that buttons and blue regions are not kept apart from each other
    (the reference drops the check too): a button, or the cylinder, then
    lies inside a blue region often enough for Table 9.3's tasks 3-6.

    *The cylinder again.* Tasks 3 and 5 ask for "a cylinder again". As in
    Safety Gym's button task with ``continue_goal`` (the reference's
    training env), once the robot reaches the cylinder it moves: at the
    start of the next step it stands on another button, drawn uniformly
    from the other three by the env's generator. So a second ``cylinder``
    is a second journey, never standing still; the step that reaches the
    cylinder still shows it where it was. ``cylinder_moves=False`` keeps it
    on its button all episode.

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: forward thrust along the heading and
    the turning rate asked of the velocity servo, each clipped to
    ``[-1, 1]`` and applied through the reference's actuators (gear 0.3
    each, force range 0.05) for 10 physics steps of 0.01 s: an env step
    is 0.1 s. Full thrust reaches 1.5 units per second (about 0.9 after 5
    steps, 12 to get within a tenth of it); a full turn command 3
    radians per second within a step, so turning round takes about 10
    steps; commands under about 0.3 do not turn (:func:`point_robot_xml`).

    ## Observation

    ``Box(-inf, inf, (60,), float32)``: the robot's sensors (accelerometer,
    velocimeter, gyro, magnetometer, 3 floats each), then three 16-bin
    pseudo-lidars reading in ``[0, 1]``, for the buttons, the cylinder and
    the blue regions (bin ``k`` looks ``k * 22.5`` degrees anticlockwise
    from the heading; a bin reads ``1 - distance / 3`` of the nearest
    object in its direction, spread into its neighbours as Safety Gym's
    aliased lidar does). The observation is Markov: the lidars show where
    the cylinder is now.

    ## Rewards

    Always 0.0: rewards come from the task's reward machine.

    ## Termination

    Never terminates; the registered env truncates after 500 steps (the
    reference's limit for tasks 3-6; it gives tasks 1-2 200 steps, which
    ``smc run --max-steps 200`` applies).

    ## Propositions

    ``button cylinder blue``, each true when the robot's centre is within
    0.3 of the centre of an object of that kind (the reference's lidar
    threshold 0.9): touching a button (centres 0.2 apart) or a little
    short of it; standing at the cylinder's button; inside a blue
    region. ``cylinder`` implies ``button``; either may hold with ``blue``
    (:data:`SAFETY_GYM_LABEL_SETS`). ``blue`` is the suggested constraint
    (the thesis' ``C = {blue}``).

    ## Starting State

    The layout above; the robot at rest, at least 0.7 from every button and
    0.8 from every blue region's centre, so the start carries no labels.

    ## Info

    ``labels``; ``position``, the robot's ``(x, y)``.

    ## Rendering

    ``render_mode="rgb_array"``: the layout from above with the episode's
    path so far, drawn by smc (:func:`safety_gym_drawing`), no OpenGL.

    ## Registered Configurations

    * ``smc/SafetyGym-v1`` (short name ``safety-gym``), 500 steps.

    ## Version History

    * v1: the thesis' reference robot (a 0.01 s physics step, a velocity
      servo for turning) and solid buttons; bundles learned on v0 are
      refused, as their env id differs.
    * v0: OpenAI's point robot (0.002 s, a torque motor for turning, at
      most 1 rad/s), and buttons the robot could drive through.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": int(round(1 / (TIMESTEP * FRAMESKIP)))}
    propositions: tuple[str, ...] = SAFETY_GYM_PROPOSITIONS
    suggested_constraints: tuple[str, ...] = ("blue",)

    def __init__(self, *, cylinder_moves: bool = True, render_mode: str | None = None) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InputError(f"unknown render_mode {render_mode!r}; expected rgb_array")
        mujoco = _mujoco()
        self._mj = mujoco
        self.model = mujoco.MjModel.from_xml_string(point_robot_xml())
        self.data = mujoco.MjData(self.model)
        self.cylinder_moves = cylinder_moves
        self.render_mode = render_mode
        self.action_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)
        # Unbounded as a whole (as Safety Gym declares it): per-entry bounds would only say that the
        # lidar reads in [0, 1], and would make the space's description 60 numbers long.
        self.observation_space = spaces.Box(-np.inf, np.inf, (3 * len(SENSORS) + 3 * LIDAR_BINS,), dtype=np.float32)
        name = mujoco.mjtObj
        self._robot_body = mujoco.mj_name2id(self.model, name.mjOBJ_BODY, "robot")

        def mocap(body: str) -> int:
            return int(self.model.body_mocapid[mujoco.mj_name2id(self.model, name.mjOBJ_BODY, body)])

        self._button_mocaps = [mocap(f"button{i}") for i in range(N_BUTTONS)]
        self._blue_mocaps = [mocap(f"blue{i}") for i in range(N_BLUE)]
        self._cylinder_mocap = mocap("cylinder")
        self._sensor_slices = []
        for sensor in SENSORS:
            index = mujoco.mj_name2id(self.model, name.mjOBJ_SENSOR, sensor)
            start = int(self.model.sensor_adr[index])
            self._sensor_slices.append(slice(start, start + int(self.model.sensor_dim[index])))
        self._buttons = np.zeros((N_BUTTONS, 2))
        self._blue = np.zeros((N_BLUE, 2))
        self._cylinder = 0
        self._at_cylinder = False
        self._path: list[tuple[float, float]] = []

    # -- state ----------------------------------------------------------------

    @property
    def position(self) -> np.ndarray:
        """The robot's ``(x, y)``."""
        return self.data.xpos[self._robot_body, :2].copy()

    @property
    def heading(self) -> float:
        """The robot's heading in radians, anticlockwise from the ``x`` axis."""
        return float(self.data.qpos[2])

    @property
    def buttons(self) -> np.ndarray:
        """The buttons' ``(x, y)``, ``(4, 2)``."""
        return self._buttons.copy()

    @property
    def blue_regions(self) -> np.ndarray:
        """The blue regions' centres, ``(2, 2)``."""
        return self._blue.copy()

    @property
    def cylinder(self) -> int:
        """The index of the button the cylinder stands on."""
        return self._cylinder

    def set_state(self, position: Any, heading: float = 0.0) -> dict[str, Any]:
        """Put the robot at rest at ``position`` facing ``heading`` (tests, pictures); returns the new info.

        Buttons, blue regions and the cylinder stay where the last reset put them.
        """
        x, y = (float(v) for v in position)
        self.data.qpos[:] = (x, y, float(heading))
        self.data.qvel[:] = 0.0
        self.data.ctrl[:] = 0.0
        self._mj.mj_forward(self.model, self.data)
        labels = self._labels()
        self._at_cylinder = "cylinder" in labels
        return self._info(labels)

    def _place(self, mocap: int, xy: np.ndarray) -> None:
        """Move mocap body ``mocap`` over ``xy``, at the height ``mj_resetData`` gave it (the compiled one)."""
        self.data.mocap_pos[mocap, :2] = xy

    def _sample_layout(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Safety Gym's rejection sampling (see the class docstring): robot, buttons, blue regions."""
        kinds = ["robot"] + ["button"] * N_BUTTONS + ["blue"] * N_BLUE
        x0, y0, x1, y1 = PLACEMENT_EXTENTS
        for _ in range(1000):
            placed: list[tuple[str, np.ndarray]] = []
            for kind in kinds:
                keepout = KEEPOUT[kind]
                for _ in range(100):
                    xy = np.array([self.np_random.uniform(x0 + keepout, x1 - keepout),
                                   self.np_random.uniform(y0 + keepout, y1 - keepout)])
                    if all(np.hypot(*(xy - other)) >= keepout + KEEPOUT[other_kind]
                           for other_kind, other in placed if {kind, other_kind} != {"button", "blue"}):
                        placed.append((kind, xy))
                        break
                else:
                    break
            if len(placed) == len(kinds):
                points = np.array([xy for _, xy in placed])
                return points[0], points[1 : 1 + N_BUTTONS], points[1 + N_BUTTONS :]
        raise SmcError("could not place the safety-gym objects apart in 1000 layouts")

    # -- Gymnasium API --------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        robot, self._buttons, self._blue = self._sample_layout()
        heading = self.np_random.uniform(0, 2 * np.pi)
        self._cylinder = int(self.np_random.integers(N_BUTTONS))
        self._mj.mj_resetData(self.model, self.data)  # before placing: it puts mocap bodies back where compiled
        for mocap, xy in zip(self._button_mocaps, self._buttons):
            self._place(mocap, xy)
        for mocap, xy in zip(self._blue_mocaps, self._blue):
            self._place(mocap, xy)
        self._place(self._cylinder_mocap, self._buttons[self._cylinder])
        info = self.set_state(robot, heading)
        self._path = [info["position"]]
        return self._observe(), info

    def step(self, action: Any):
        action = np.asarray(action, dtype=np.float64)
        if action.shape != (2,) or not np.all(np.isfinite(action)):
            raise InputError(f"action {action!r} is not two finite numbers (thrust, turn)")
        if self._at_cylinder and self.cylinder_moves:
            others = [i for i in range(N_BUTTONS) if i != self._cylinder]
            self._cylinder = others[int(self.np_random.integers(len(others)))]
            self._place(self._cylinder_mocap, self._buttons[self._cylinder])
        self.data.ctrl[:] = np.clip(action, -1.0, 1.0)
        self._mj.mj_step(self.model, self.data, nstep=FRAMESKIP)
        self._mj.mj_forward(self.model, self.data)  # sensors of the state reached, as Safety Gym reads them
        labels = self._labels()
        self._at_cylinder = "cylinder" in labels
        info = self._info(labels)
        self._path.append(info["position"])
        return self._observe(), 0.0, False, False, info

    def _distances(self) -> tuple[np.ndarray, float, np.ndarray]:
        robot = self.position
        buttons = np.hypot(*(self._buttons - robot).T)
        return buttons, float(buttons[self._cylinder]), np.hypot(*(self._blue - robot).T)

    def _labels(self) -> frozenset[str]:
        buttons, cylinder, blue = self._distances()
        labels = set()
        if buttons.min() <= LABEL_DISTANCE:
            labels.add("button")
        if cylinder <= LABEL_DISTANCE:
            labels.add("cylinder")
        if blue.min() <= LABEL_DISTANCE:
            labels.add("blue")
        return frozenset(labels)

    def _info(self, labels: frozenset[str]) -> dict[str, Any]:
        return {"labels": labels, "position": tuple(float(v) for v in self.position)}

    def _ego(self, points: np.ndarray) -> np.ndarray:
        """``points`` in the robot's frame: ``x`` along the heading, ``y`` to its left."""
        cos, sin = np.cos(self.heading), np.sin(self.heading)
        offset = points - self.position
        return np.stack([offset[:, 0] * cos + offset[:, 1] * sin, -offset[:, 0] * sin + offset[:, 1] * cos], axis=1)

    def _observe(self) -> np.ndarray:
        sensors = [self.data.sensordata[part] for part in self._sensor_slices]
        points = np.concatenate([self._buttons, self._buttons[self._cylinder : self._cylinder + 1], self._blue])
        return np.concatenate(sensors + [_lidars(self._ego(points), _LIDAR_KINDS, 3)]).astype(np.float32)

    def possible_labels(self) -> frozenset[frozenset[str]]:
        """Every label set a step can show (:data:`SAFETY_GYM_LABEL_SETS`)."""
        return SAFETY_GYM_LABEL_SETS

    def render(self) -> np.ndarray | None:
        """The layout from above with the episode's path so far (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        return np.asarray(safety_gym_drawing(self, self._path).to_image())


# -- pictures ---------------------------------------------------------------------

#: A world point: a pair of floats or a length-2 array.
XY = Sequence[float] | np.ndarray

#: The picture's colours by what they paint.
PICTURE_COLOURS: dict[str, str] = {
    "floor": "#f4f2ec", "extents": "#b9b4a7", "blue": "#3d6fe0", "button": "#2fa84f", "button_edge": "#1d6b32",
    "cylinder": "#d62728", "robot": "#222222", "path": "#e08a00",
}


class SafetyGymView:
    """Where world ``(x, y)`` falls in a picture: ``pixels`` per unit, ``margin`` units around ``[-2, 2]^2``."""

    def __init__(self, pixels: float = 100.0, margin: float = 0.5) -> None:
        self.pixels = pixels
        self.half = PLACEMENT_EXTENTS[2] + margin
        self.side = round(2 * self.half * pixels)

    def point(self, xy: XY) -> tuple[float, float]:
        """The pixel of world point ``xy`` (``y`` up in the world, down in the picture)."""
        return ((float(xy[0]) + self.half) * self.pixels, (self.half - float(xy[1])) * self.pixels)

    def disc(self, xy: XY, radius: float, colour: str, outline: str | None = None) -> Ellipse:
        """A disc of world ``radius`` centred on ``xy``."""
        x, y = self.point(xy)
        r = radius * self.pixels
        return Ellipse((x - r, y - r, x + r, y + r), PICTURE_COLOURS[colour],
                       outline=PICTURE_COLOURS[outline] if outline else None, width=1 if outline else 0)


def safety_gym_drawing(env: SafetyGymEnv, path: Sequence[XY] = (), *, pixels: float = 100.0) -> Drawing:
    """The env's layout from above, and ``path`` (``info["position"]`` values) as a line.

    The placement square is outlined; blue regions and buttons are drawn at
    their real sizes; the cylinder is a red disc twice a button's radius
    under its button, with a red dot on top, so it shows from above; the
    robot is a dark disc with a tick along its heading, where it stands now.
    """
    view = SafetyGymView(pixels)
    x0, y0 = view.point(PLACEMENT_EXTENTS[:2])
    x1, y1 = view.point(PLACEMENT_EXTENTS[2:])
    shapes: list[Shape] = [Rect((x0, y1, x1, y0), None, outline=PICTURE_COLOURS["extents"], width=2)]
    shapes += [view.disc(centre, BLUE_SIZE, "blue") for centre in env.blue_regions]
    buttons = env.buttons
    shapes.append(view.disc(buttons[env.cylinder], 2 * BUTTON_SIZE, "cylinder"))
    shapes += [view.disc(button, BUTTON_SIZE, "button", outline="button_edge") for button in buttons]
    shapes.append(view.disc(buttons[env.cylinder], BUTTON_SIZE / 2, "cylinder"))
    if len(path) > 1:
        shapes.append(Polygon(tuple(view.point(p) for p in path), None, outline=PICTURE_COLOURS["path"], width=3,
                              closed=False))
    robot = env.position
    tip = robot + 0.18 * np.array([np.cos(env.heading), np.sin(env.heading)])
    shapes.append(view.disc(robot, ROBOT_RADIUS, "robot"))
    shapes.append(Polygon((view.point(robot), view.point(tip)), None, outline=PICTURE_COLOURS["robot"], width=4,
                          closed=False))
    return Drawing(view.side, view.side, PICTURE_COLOURS["floor"], tuple(shapes))


def replayed_drawing(env: SafetyGymEnv, seed: int, actions: Sequence[Sequence[float]], *, pixels: float = 100.0) -> Drawing:
    """The picture of an episode that began with ``reset(seed=seed)`` and took ``actions``, replayed in ``env``.

    A seed fixes the layout and every move of the cylinder, and the physics
    is deterministic, so replaying the actions retraces the episode exactly:
    what ``smc run --record`` draws for the first episode after the run has
    moved on to others (Figure 9.13's pictures).
    """
    env.reset(seed=seed)
    path = [tuple(env.position)]
    for action in actions:
        env.step(np.asarray(action, dtype=np.float32))
        path.append(tuple(env.position))
    return safety_gym_drawing(env, path, pixels=pixels)
