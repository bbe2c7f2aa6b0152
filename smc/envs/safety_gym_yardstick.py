"""A scripted yardstick for safety-gym: a controller that sees the layout and drives through the best order of targets.

What zero-shot skill machines are measured against on the continuous
domain (``benchmarks/continuous.py``; the rule is stated in
``man 7 smc-envs``). It is not learned and reads what a policy cannot: the
objects' positions and the robot's velocity.

*Targets.* A target is a point and the labels the robot shows there: each
button approached from the robot's side (a quarter of a unit short of its
centre, where ``button`` holds and the robot rests against it: buttons are
solid), each button that lies close enough to a blue region approached
from inside that region (``button`` and ``blue`` together) and from the
side away from it (``button`` alone, where it can be had), and each blue
region's centre. Labels at a point are the env's
own rule (within :data:`~smc.envs.safety_gym.LABEL_DISTANCE` of an object),
with the cylinder on its button now.

*Order.* From the task's machine state, every sequence of up to
:data:`PLAN_DEPTH` targets is stepped through the machine on the targets'
labels; the shortest (in path length) that reaches an accepting state
wins, else the one that moves the machine on by the shortest path. Paths
are straight lines, except that each button other than the leg's own
that the line passes within :data:`BUTTON_CLEARANCE` of (outside its
label distance) is rounded by a waypoint beside it, as buttons are solid
and touching one may label ``button``; and where the state the leg starts
in rejects ``blue``, each blue region the line passes within
:data:`AVOID_RADIUS` of is rounded likewise, and a target showing ``blue``
is not used. The plan is made again whenever the machine
state changes or the cylinder moves (which it does after each visit), so
"a cylinder again" is a second journey to wherever it went.

*Driving.* Velocity pursuit: the velocity wanted points at the next point
at ``min(1.5, sqrt(2 * 3 * distance))`` units per second (top speed, or
the speed from which braking at 3 units per second squared stops there),
and the robot steers the axis of its heading towards the error between
that and its velocity (forwards or backwards, whichever end is nearer:
thrust works both ways) and thrusts by 4 times the error along its
heading. Steering the error rather than the direction to the point
cancels the sideways speed the robot keeps after a turn (its point mass
slides until damping or thrust stops it), which otherwise made it orbit a
target. Turning is bang-bang, as the env's velocity servo does not turn
under about a third of full command: a full command (0.3 radians a step)
while the error lies more than 0.3 radians off the axis, 0.6 of it
(about 0.1 radians a step) down to 0.1 radians, none closer.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smc.envs.safety_gym import LABEL_DISTANCE, SafetyGymEnv
from smc.envs.solve import RewardMachineLike

__all__ = ["AVOID_RADIUS", "BUTTON_CLEARANCE", "PLAN_DEPTH", "Target", "YardstickEpisode", "achievable",
           "layout_labels", "run_yardstick"]

#: The speed the controller drives at (units per second; full thrust reaches 1.5).
_SPEED = 1.5
#: The deceleration the speed profile counts on (full reverse thrust gives at least 2.9 units per second squared).
_BRAKE = 3.0
#: Thrust per unit of velocity error along the heading.
_GAIN = 4.0
#: Targets one plan chains (Table 9.3's longest task visits four).
PLAN_DEPTH = 4
#: How far from a blue region's centre a path keeps when blue is forbidden (its label distance and a margin).
AVOID_RADIUS = LABEL_DISTANCE + 0.2
#: How far from a button's centre a path keeps when passing it (outside its label distance).
BUTTON_CLEARANCE = LABEL_DISTANCE + 0.1
#: How short of a button's centre a button target lies (the robot touches it at 0.2, the label holds from 0.3).
_APPROACH = 0.25
#: A button and a blue region can be labelled at once when some point lies within the label distance of both
#: (and outside the button's solid sphere, which the point ``LABEL_DISTANCE`` from the button towards the
#: region is): centres at most this far apart. Exact, as achievability is counted with it.
_BUTTON_IN_BLUE = 2 * LABEL_DISTANCE


@dataclass(frozen=True)
class Target:
    """A point to drive to and the labels shown there."""

    point: tuple[float, float]
    labels: frozenset[str]


@dataclass(frozen=True)
class YardstickEpisode:
    """How a yardstick episode ended: ``success``, ``failure`` (a rejecting state) or ``timeout``."""

    outcome: str
    steps: int
    path: tuple[tuple[float, float], ...]


def _labels_at(env: SafetyGymEnv, point: np.ndarray) -> frozenset[str]:
    buttons, blue = env.buttons, env.blue_regions
    labels = set()
    distances = np.hypot(*(buttons - point).T)
    if distances.min() <= LABEL_DISTANCE:
        labels.add("button")
    if distances[env.cylinder] <= LABEL_DISTANCE:
        labels.add("cylinder")
    if np.hypot(*(blue - point).T).min() <= LABEL_DISTANCE:
        labels.add("blue")
    return frozenset(labels)


def _targets(env: SafetyGymEnv, robot: np.ndarray) -> list[Target]:
    targets = []

    def add(point: np.ndarray) -> None:
        targets.append(Target((float(point[0]), float(point[1])), _labels_at(env, point)))

    for button in env.buttons:
        away = robot - button
        add(button + _APPROACH * away / max(float(np.hypot(*away)), 1e-9))
        for centre in env.blue_regions:
            inward = centre - button
            gap = float(np.hypot(*inward))
            if gap <= _BUTTON_IN_BLUE:
                unit = inward / max(gap, 1e-9)
                # the approach distance where it also touches the region, else the middle of the lens both labels
                # hold in (centres more than 2 * _APPROACH apart)
                add(button + max(min(_APPROACH, max(gap, 0.21)), gap / 2) * unit)
                add(button - _APPROACH * unit)
    for centre in env.blue_regions:
        targets.append(Target((float(centre[0]), float(centre[1])), _labels_at(env, centre)))
    return targets


def _rejects(machine: RewardMachineLike, state: int, labels: frozenset[str]) -> bool:
    following, _ = machine.step(state, labels)
    return following in machine.terminal_states and following not in machine.accepting_states


def _obstacles(env: SafetyGymEnv, start: np.ndarray, end: np.ndarray, avoid: bool) -> list[tuple[np.ndarray, float]]:
    """What a leg from ``start`` to ``end`` rounds, with how far it keeps: other buttons, and blue regions if ``avoid``."""
    obstacles = [(button, BUTTON_CLEARANCE) for button in env.buttons
                 if min(np.hypot(*(start - button)), np.hypot(*(end - button))) > BUTTON_CLEARANCE]
    if avoid:
        obstacles += [(centre, AVOID_RADIUS) for centre in env.blue_regions]
    return obstacles


def _waypoints(start: np.ndarray, end: np.ndarray, obstacles: Sequence[tuple[np.ndarray, float]]) -> list[np.ndarray]:
    """The points from ``start`` to ``end``: straight, rounding each obstacle (centre, radius) the line comes within."""
    points = [end]
    for centre, radius in obstacles:
        a = start if len(points) == 1 else points[-2]
        b = points[-1]
        line = b - a
        length = float(np.hypot(*line))
        if length < 1e-9:
            continue
        t = float(np.clip(np.dot(centre - a, line) / length**2, 0.0, 1.0))
        closest = a + t * line
        gap = centre - closest
        if float(np.hypot(*gap)) >= radius or t in (0.0, 1.0):
            continue
        side = -gap if np.hypot(*gap) > 1e-9 else np.array([-line[1], line[0]])
        beside = centre + (radius + 0.05) * side / float(np.hypot(*side))
        points.insert(len(points) - 1, beside)
    return points


def _length(start: np.ndarray, points: Sequence[np.ndarray]) -> float:
    total, here = 0.0, start
    for point in points:
        total += float(np.hypot(*(point - here)))
        here = point
    return total


def _plan(env: SafetyGymEnv, machine: RewardMachineLike, state: int) -> list[np.ndarray]:
    """The waypoints of the first leg of the best plan from the robot's position and ``state`` (empty: nothing helps)."""
    robot = env.position
    targets = _targets(env, robot)
    best: list[Any] = [(True, np.inf), []]  # (not accepted, cost), first leg

    def search(u: int, here: np.ndarray, cost: float, first: list[np.ndarray] | None, depth: int) -> None:
        avoid = _rejects(machine, u, frozenset({"blue"}))
        for target in targets:
            if avoid and "blue" in target.labels:
                continue
            following, _ = machine.step(u, target.labels)
            if following == u or _rejects(machine, u, target.labels):
                continue  # a leg that does not move the machine on is never part of the best plan
            point = np.asarray(target.point)
            legs = _waypoints(here, point, _obstacles(env, here, point, avoid))
            total = cost + _length(here, legs)
            leg = first if first is not None else legs
            key = (following not in machine.accepting_states, total)
            if key < best[0]:
                best[0], best[1] = key, leg
            if following not in machine.terminal_states and depth < PLAN_DEPTH and total < best[0][1]:
                search(following, point, total, leg, depth + 1)

    search(state, robot, 0.0, None, 1)
    return best[1]


def _drive(env: SafetyGymEnv, point: np.ndarray) -> np.ndarray:
    """The controller of the module docstring, towards ``point``."""
    offset = point - env.position
    distance = float(np.hypot(*offset))
    wanted = min(_SPEED, float(np.sqrt(2 * _BRAKE * distance))) * offset / max(distance, 1e-9)
    error = wanted - env.data.qvel[:2]
    heading = env.heading
    axis = np.array([np.cos(heading), np.sin(heading)])
    angle = (np.arctan2(error[1], error[0]) - heading + np.pi) % (2 * np.pi) - np.pi
    if abs(angle) > np.pi / 2:  # thrust works both ways: steer the robot's back along the error instead
        angle = (angle + 2 * np.pi) % (2 * np.pi) - np.pi
    size = abs(angle) if np.hypot(*error) > 0.05 else 0.0
    turn = np.sign(angle) * (1.0 if size > 0.3 else 0.6 if size > 0.1 else 0.0)
    thrust = np.clip(_GAIN * float(np.dot(error, axis)), -1.0, 1.0)
    return np.array([thrust, turn], dtype=np.float32)


def run_yardstick(env: Any, machine: RewardMachineLike, *, seed: int, max_steps: int) -> YardstickEpisode:
    """One yardstick episode of ``machine`` in a safety-gym ``env`` reset with ``seed`` (the module docstring's rule)."""
    unwrapped: SafetyGymEnv = env.unwrapped
    _, info = env.reset(seed=seed)
    u = machine.initial
    u, _ = machine.step(u, info["labels"]) if info["labels"] else (u, 0.0)
    path = [tuple(info["position"])]
    legs: list[np.ndarray] = []
    planned_for: tuple[int, int] | None = None
    for step in range(1, max_steps + 1):
        if u in machine.terminal_states:
            break
        if planned_for != (u, unwrapped.cylinder) or not legs:
            legs, planned_for = _plan(unwrapped, machine, u), (u, unwrapped.cylinder)
        while len(legs) > 1 and np.hypot(*(legs[0] - unwrapped.position)) < 0.15:
            legs.pop(0)
        action = _drive(unwrapped, legs[0]) if legs else np.zeros(2, dtype=np.float32)
        _, _, _, truncated, info = env.step(action)
        path.append(tuple(info["position"]))
        u, _ = machine.step(u, info["labels"])
        if u in machine.terminal_states or truncated:
            return YardstickEpisode(_outcome(machine, u), step, tuple(path))
    return YardstickEpisode(_outcome(machine, u), len(path) - 1, tuple(path))


def _outcome(machine: RewardMachineLike, state: int) -> str:
    if state in machine.accepting_states:
        return "success"
    return "failure" if state in machine.terminal_states else "timeout"


def layout_labels(env: SafetyGymEnv) -> frozenset[frozenset[str]]:
    """The label sets this layout can show: the cylinder on any button if it moves after visits, else on its own.

    Nothing, ``blue``, and per button ``button`` (and ``button, cylinder``
    where the cylinder is or may come), each also with ``blue`` where the
    button lies close enough to a blue region to touch both.
    """
    sets = {frozenset(), frozenset({"blue"})}
    for index, button in enumerate(env.buttons):
        near_blue = bool(np.hypot(*(env.blue_regions - button).T).min() <= _BUTTON_IN_BLUE)
        cylinder = env.cylinder_moves or index == env.cylinder
        for extra in ((), ("cylinder",)) if cylinder else ((),):
            sets.add(frozenset({"button", *extra}))
            if near_blue:
                sets.add(frozenset({"button", "blue", *extra}))
    return frozenset(sets)


def achievable(machine: RewardMachineLike, label_sets: frozenset[frozenset[str]]) -> bool:
    """Whether some sequence of ``label_sets`` takes ``machine`` from its initial state to an accepting one."""
    seen, frontier = {machine.initial}, [machine.initial]
    while frontier:
        u = frontier.pop()
        if u in machine.accepting_states:
            return True
        if u in machine.terminal_states:
            continue
        for labels in label_sets:
            following, _ = machine.step(u, labels)
            if following not in seen:
                seen.add(following)
                frontier.append(following)
    return False

