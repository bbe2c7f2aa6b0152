"""A scripted yardstick for safety-gym: a controller that sees the layout and drives through the best order of targets.

What zero-shot skill machines are measured against on the continuous
domain (``benchmarks/continuous.py``; the rule is stated in
``man 7 smc-envs``). It is not learned and reads what a policy cannot: the
objects' positions and the robot's velocity.

*Targets.* A target is a point and the labels the robot shows there: each
button approached from the robot's side (a quarter of a unit short of its
centre, where ``button`` holds), each button that lies close enough to a
blue region approached from inside that region (``button`` and ``blue``
together), and each blue region's centre. Labels at a point are the env's
own rule (within :data:`~smc.envs.safety_gym.LABEL_DISTANCE` of an object),
with the cylinder on its button now.

*Order.* From the task's machine state, every sequence of up to
:data:`PLAN_DEPTH` targets is stepped through the machine on the targets'
labels; the shortest (in path length) that reaches an accepting state
wins, else the one that moves the machine on by the shortest path. Paths
are straight lines, except where the state the leg starts in rejects
``blue``: then each blue region the line passes within
:data:`AVOID_RADIUS` of is rounded by a waypoint beside it, and a target
showing ``blue`` is not used. The plan is made again whenever the machine
state changes or the cylinder moves (which it does after each visit), so
"a cylinder again" is a second journey to wherever it went.

*Driving.* Turn, then go: the robot turns its heading's axis towards the
next point (forwards or backwards, whichever end is nearer: thrust works
both ways) and thrusts only while the point lies within
:data:`_ALIGNED` radians of that axis, at ``min(1.5, 2 distance + 0.2)``
units per second; otherwise it brakes. Turning is the slow part (at most 1
radian per second: 90 degrees take about 80 steps), and steering while
moving fast let the robot orbit its target, as its sideways speed is only
lost by turning.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from smc.envs.safety_gym import LABEL_DISTANCE, SafetyGymEnv
from smc.envs.solve import RewardMachineLike

__all__ = ["AVOID_RADIUS", "PLAN_DEPTH", "Target", "YardstickEpisode", "achievable", "layout_labels", "run_yardstick"]

#: The speed the controller drives at (units per second; full thrust reaches 1.5).
_SPEED = 1.5
_GAIN = 2.0
_ALIGNED = 0.35
#: Targets one plan chains (Table 9.3's longest task visits four).
PLAN_DEPTH = 4
#: How far from a blue region's centre a path keeps when blue is forbidden (its label distance and a margin).
AVOID_RADIUS = LABEL_DISTANCE + 0.2
#: How short of a button's centre a button target lies (the robot touches it at 0.2, the label holds from 0.3).
_APPROACH = 0.25
#: A button counts as reachable from inside a blue region when some point within the label distance of both
#: lies outside the button's solid sphere: centres closer than this.
_BUTTON_IN_BLUE = 2 * LABEL_DISTANCE - 0.05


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
    for button in env.buttons:
        away = robot - button
        point = button + _APPROACH * away / max(float(np.hypot(*away)), 1e-9)
        targets.append(Target((float(point[0]), float(point[1])), _labels_at(env, point)))
        for centre in env.blue_regions:
            inward = centre - button
            gap = float(np.hypot(*inward))
            if gap < _BUTTON_IN_BLUE:
                point = button + min(_APPROACH, max(gap, 0.21)) * inward / max(gap, 1e-9)
                targets.append(Target((float(point[0]), float(point[1])), _labels_at(env, point)))
    for centre in env.blue_regions:
        targets.append(Target((float(centre[0]), float(centre[1])), _labels_at(env, centre)))
    return targets


def _rejects(machine: RewardMachineLike, state: int, labels: frozenset[str]) -> bool:
    following, _ = machine.step(state, labels)
    return following in machine.terminal_states and following not in machine.accepting_states


def _waypoints(start: np.ndarray, end: np.ndarray, blue: np.ndarray, avoid: bool) -> list[np.ndarray]:
    """The points from ``start`` to ``end``: straight, or rounding each blue region the line comes too close to."""
    if not avoid:
        return [end]
    points = [end]
    for centre in blue:
        a = start if len(points) == 1 else points[-2]
        b = points[-1]
        line = b - a
        length = float(np.hypot(*line))
        if length < 1e-9:
            continue
        t = float(np.clip(np.dot(centre - a, line) / length**2, 0.0, 1.0))
        closest = a + t * line
        gap = centre - closest
        if float(np.hypot(*gap)) >= AVOID_RADIUS or t in (0.0, 1.0):
            continue
        side = -gap if np.hypot(*gap) > 1e-9 else np.array([-line[1], line[0]])
        beside = centre + (AVOID_RADIUS + 0.05) * side / float(np.hypot(*side))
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
    blue = env.blue_regions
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
            legs = _waypoints(here, point, blue, avoid)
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
    heading = env.heading
    along = float(np.dot(env.data.qvel[:2], (np.cos(heading), np.sin(heading))))
    angle = (np.arctan2(offset[1], offset[0]) - heading + np.pi) % (2 * np.pi) - np.pi
    forward = abs(angle) <= np.pi / 2
    if not forward:  # thrust works both ways: turn the robot's back to the target instead
        angle = (angle + 2 * np.pi) % (2 * np.pi) - np.pi
    turn = np.clip(3.0 * angle - 0.3 * env.data.qvel[2], -1.0, 1.0)
    wanted = (1.0 if forward else -1.0) * min(_SPEED, _GAIN * distance + 0.2) if abs(angle) < _ALIGNED else 0.0
    thrust = np.clip(4.0 * (wanted - along), -1.0, 1.0)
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
    """The label sets this layout can show, the cylinder on any button (it moves there after visits).

    Nothing, ``blue``, and per button ``button`` and ``button, cylinder``,
    each also with ``blue`` where the button lies close enough to a blue
    region to touch both.
    """
    sets = {frozenset(), frozenset({"blue"})}
    for button in env.buttons:
        near_blue = bool(np.hypot(*(env.blue_regions - button).T).min() < _BUTTON_IN_BLUE)
        for extra in ((), ("cylinder",)):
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

