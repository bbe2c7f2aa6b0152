"""Global zero-shot plans from state-goal world value functions (docs/THEORY.md section 10).

A skill machine is *recursively* optimal: in each reward-machine state it
heads for the nearest place where its best edge's label holds. With state
goals the same world value functions say how well, and how soon, the agent
can reach one particular state ``x'`` with a given violated set ``c'``:
from ``s``, ``D(s, (x', c')) = max_a Q_MAX(s, {}, (x', c'), a)`` is
``gamma ** d`` for a ``d``-step route in a deterministic env. This module
plans over the small graph whose nodes are (goal state, machine state)
pairs, using only those values and the reward machine, never the env's
transition model:

* a *leg* from ``(s, u)`` toward goal ``h = (x', c')`` ends in some state
  ``e``, where the machine reads ``L(e)`` and moves to ``u' = delta(u, L(e))``
  with reward ``r``; after ``d`` steps it is worth ``gamma ** (d - 1) * r +
  gamma ** d * V(e, u')``;
* ``V(e, u)``, the best sum over sequences of legs, is the fixed point of
  value iteration over those nodes (:func:`plan_globally`).

Where the leg ends, and what the machine reads on the way, the values tell
in one of two ways.

*Followed routes.* In a deterministic env an exact table also says where
each action leads: terminating right after action ``a`` in ``s`` is worth
``gamma`` (or 1, entering a state that ends the episode) exactly at the goal
of the state it enters (thesis section 5.1.4). The planner follows the
goal-conditioned greedy action toward ``h`` from every state toward every
goal through those successors, as the executor will: ``Q_MAX(s, {}, h, a)``
at the leg's start, then ``Q_MAX(s, c, h, a)`` with ``c`` the leg's violated
set so far (:class:`PlannedEpisode` keeps it), until the labels first change
or the target is reached: that state is
``e``, and every state before it shows ``L(s)``, so the machine's moves on
the way are known exactly (a leg whose first steps would already move the
machine is cut to its first step). Nothing is assumed: in a deterministic
env the executed return is the product-MDP optimum (the tests check it
against :func:`smc.envs.solve`).

*Assumed routes.* Where a successor is not known that way (a stochastic env;
a table learned only part way) a leg ends at ``x'``, and what lies between
is read from the violated set, the constraints that held in some state the
leg entered: a constraint not in ``c'`` held nowhere after the start; one in
``c'`` but false at the end was crossed. Such a leg of two or more steps is
allowed only if every middle label set consistent with that (and shown by
some goal state) has a completion that keeps the machine in ``u``; the
start's labels do not matter. Propositions the bundle has no constraint for,
label sets with the same constraint bits, and a constraint crossed on the way
to a state that shows it too are *blind*: :attr:`GlobalPlan.blind_spots`
names those whose crossing would set the task back, so callers can warn.

Executing a plan (:class:`PlannedEpisode`, used by
:func:`smc.runtime.execute.execute` with ``planner="global"``) follows the
chosen leg's target with the goal-conditioned greedy action and re-plans from
the true machine state after every label change, machine move and arrival,
so a surprise (a label crossed on the way, a stochastic slip into another
state) is recovered from, and counted.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from smc.envs.solve import RewardMachineLike
from smc.errors import InputError
from smc.skills.goals import ConstraintSpace
from smc.skills.protocol import SkillPrimitives, TabularSkillPrimitives

__all__ = [
    "PLANNERS",
    "BlindSpot",
    "GlobalPlan",
    "Leg",
    "PlannedEpisode",
    "Route",
    "blind_spot_warnings",
    "plan_globally",
    "planner_for",
    "state_goal_problem",
]

#: The planners ``smc run --planner`` offers: the paper's skill machine and this module's.
PLANNERS = ("global", "greedy")

#: Relative slack when telling a one-step value (``gamma``) or a zero-step one (1) apart.
_ONE_STEP_SLACK = 1e-6
#: Value iteration over the plan's nodes stops when no value moves by more than this fraction of
#: itself: a reward hundreds of legs away is worth less than any absolute threshold.
_TOLERANCE = 1e-12


@dataclass(frozen=True)
class Leg:
    """One planned stretch: head for a goal state until the labels change there or on the way.

    Attributes:
        machine_state: the machine state ``u`` during the leg.
        goal: index of the goal ``(x', c')`` headed for, in the primitives' goal list.
        target: ``x'``, the state headed for (an observation index).
        state: where the leg ends: the target, or the first state on the
            way whose labels differ (then the plan re-plans there).
        labels: the labels there, what the machine reads on arrival.
        violated: the constraints that hold in some state the route enters.
        next_machine_state: the machine state after reading ``labels``.
        reward: the machine's reward on arrival.
        steps: the leg's length (for an assumed route, ``log D / log gamma``
            rounded).
        value: the discounted return the plan expects from the leg's start.
        followed: True when the route was followed through the values (its
            middle is known), False when it is assumed from the violated set.
    """

    machine_state: int
    goal: int
    target: int
    state: int
    labels: frozenset[str]
    violated: frozenset[str]
    next_machine_state: int
    reward: float
    steps: int
    value: float
    followed: bool

    def to_json(self) -> dict[str, Any]:
        return {
            "machine_state": self.machine_state,
            "target": self.target,
            "state": self.state,
            "labels": sorted(self.labels),
            "violated": sorted(self.violated),
            "next_machine_state": self.next_machine_state,
            "reward": self.reward,
            "steps": self.steps,
            "value": self.value,
            "followed": self.followed,
        }


@dataclass(frozen=True)
class Route:
    """The sequence of legs a plan takes from one start, if nothing surprises it.

    Attributes:
        start: the start observation.
        machine_state: the machine state at the start.
        legs: the planned legs, in order.
        value: the discounted return the plan expects.
        outcome: ``"accept"`` or ``"reject"`` (the machine state the last leg
            enters), or ``"none"`` when no leg is worth taking.
    """

    start: int
    machine_state: int
    legs: tuple[Leg, ...]
    value: float
    outcome: str

    @property
    def steps(self) -> int:
        """The planned number of env steps (the sum over legs)."""
        return sum(leg.steps for leg in self.legs)

    def stages(self) -> tuple[tuple[Leg, ...], ...]:
        """The legs grouped by where the machine moves: each group ends with the leg it moves (or pays) on.

        The legs before it end where the labels change on the way (leaving or
        crossing a labelled state), where the executor re-plans, and the
        machine stays; a last group that never moves the machine is kept too.
        """
        groups: list[tuple[Leg, ...]] = []
        current: list[Leg] = []
        for leg in self.legs:
            current.append(leg)
            if leg.next_machine_state != leg.machine_state or leg.reward:
                groups.append(tuple(current))
                current = []
        if current:
            groups.append(tuple(current))
        return tuple(groups)

    def to_json(self) -> dict[str, Any]:
        return {
            "start": self.start,
            "machine_state": self.machine_state,
            "value": self.value,
            "steps": self.steps,
            "outcome": self.outcome,
            "legs": [leg.to_json() for leg in self.legs],
        }


@dataclass(frozen=True)
class BlindSpot:
    """Something an assumed route may cross that the plan cannot see, and that would set the task back.

    Attributes:
        proposition: the proposition.
        shown: True when the setback is crossing a state that shows it,
            False when it is crossing one that lacks it (the plan assumed
            a state showing it, such as a ``p U q`` task's ``p``).
        machine_state: the machine state where it matters.
        moves_to: the machine state a crossing would move to.
        fails: whether that state is a rejecting terminal (the task fails).
        constraint: whether the proposition is one of the bundle's
            constraints (then only crossing it on a leg that ends on it is
            invisible, which matters where several states show it).
    """

    proposition: str
    shown: bool
    machine_state: int
    moves_to: int
    fails: bool
    constraint: bool

    def describe(self) -> str:
        """One sentence for a warning."""
        effect = "fails the task" if self.fails else f"sets the task back to machine state {self.moves_to}"
        what = f"a state {'showing' if self.shown else 'without'} {self.proposition}"
        why = (
            "the violated set cannot see it crossed on a leg that ends on it"
            if self.constraint
            else f"{self.proposition} is not one of the bundle's constraints"
        )
        return f"crossing {what} in machine state {self.machine_state} {effect}, and {why}"


@dataclass(frozen=True, eq=False)
class _Routes:
    """Where a leg from each state toward each goal goes: ``(S, H)`` arrays (private, read-only)."""

    followed: np.ndarray  # bool: the route was followed through the values
    reachable: np.ndarray  # bool: the leg ends somewhere (followed), or its target is reachable (assumed)
    end: np.ndarray  # int: where a followed leg ends (the target for an assumed one)
    first: np.ndarray  # int: the state a followed leg enters first
    discount: np.ndarray  # float: the task's discount over the leg's length (assumed: from D)
    steps: np.ndarray  # int: the leg's length
    one_step: np.ndarray  # bool: an assumed leg of one step (no middle)


@dataclass(frozen=True, eq=False)
class _Machine:
    """The reward machine on the label sets the bundle knows (private, read-only)."""

    next_state: np.ndarray  # (U, letters) int
    reward: np.ndarray  # (U, letters) float
    terminal: np.ndarray  # (U,) bool
    letter_of: np.ndarray  # (S,) int: each state's label set (-1: unknown to the bundle)
    keeps: np.ndarray  # (U, S) bool: reading the state's labels again keeps the machine in u, unpaid
    middle_ok: np.ndarray  # (U, K, K) bool: an assumed middle [u, c', end bits] keeps u


@dataclass(frozen=True, eq=False)
class _Goals:
    """The bundle's goals and the labels of its states (private, read-only)."""

    state: np.ndarray  # (H,) int: each goal's state
    violated: np.ndarray  # (H,) int: each goal's violated index
    bits: np.ndarray  # (H,) int: the constraint bits of each goal's labels
    state_bits: np.ndarray  # (S,) int: the constraint bits of each state's labels (-1: unknown)
    state_labels: tuple[frozenset[str] | None, ...]  # (S,) each state's labels (None: unknown)
    position: np.ndarray  # (S,) int: each state's index among the goal states (-1: not one)


@dataclass(frozen=True, eq=False)
class _Options:
    """Every leg from some rows in one machine state, ``(rows, H)`` arrays (private).

    A leg's value is ``gain + weight * values.ravel()[later]``: the reward on
    arrival, discounted (``-inf`` where the leg is not allowed), plus the
    discounted value of where it leads (weight 0 where the machine ends).
    """

    end: np.ndarray
    steps: np.ndarray
    next_state: np.ndarray
    reward: np.ndarray
    followed: np.ndarray
    gain: np.ndarray
    weight: np.ndarray
    later: np.ndarray


@dataclass(frozen=True, eq=False)
class GlobalPlan:
    """The solved plan of one task over one bundle.

    Attributes:
        gamma: the task's discount.
        initial: the machine's initial state.
        accepting_states: the machine's accepting states.
        constraints: the bundle's constraints, in violated-set bit order.
        goal_states: the bundle's goal states (observation indices).
        values: float64 ``(len(goal_states), U)``, read-only: the return the
            plan expects after arriving at each goal state in each machine
            state (0 in terminal machine states).
        sweeps: value-iteration sweeps until convergence.
        followed: the fraction of legs (from every state toward every
            reachable goal) whose routes were followed through the values;
            1.0 for an exact bundle of a deterministic env.
        blind_spots: what assumed routes may cross unseen that would set the
            task back (see the module docstring); empty when every route is
            followed.
    """

    gamma: float
    initial: int
    accepting_states: frozenset[int]
    constraints: tuple[str, ...]
    goal_states: tuple[int, ...]
    values: np.ndarray
    sweeps: int
    followed: float
    blind_spots: tuple[BlindSpot, ...]
    _routes: _Routes = field(repr=False)
    _machine: _Machine = field(repr=False)
    _goals: _Goals = field(repr=False)

    def _options(self, rows: np.ndarray, machine_state: int) -> _Options:
        """Every leg from the states ``rows`` in ``machine_state``, as ``(len(rows), H)`` arrays."""
        routes, machine, goals = self._routes, self._machine, self._goals
        followed = routes.followed[rows]
        keeps = machine.keeps[machine_state, rows][:, None]
        cut = followed & ~keeps  # the first step already moves the machine: the leg is that step
        end = np.where(cut, routes.first[rows], routes.end[rows])
        discount = np.where(cut, self.gamma, routes.discount[rows])
        steps = np.where(cut, 1, routes.steps[rows])
        assumed_ok = routes.one_step[rows] | machine.middle_ok[machine_state][goals.violated, goals.bits][None, :]
        allowed = routes.reachable[rows] & (followed | assumed_ok) & (discount > 0.0)
        allowed &= (machine.letter_of[rows] >= 0)[:, None]
        letter = machine.letter_of[end]
        next_state = machine.next_state[machine_state, letter]
        reward = machine.reward[machine_state, letter]
        goes_on = allowed & ~machine.terminal[next_state]
        return _Options(
            end=end, steps=steps, next_state=next_state, reward=reward, followed=followed,
            gain=np.where(allowed, discount * reward / self.gamma, -np.inf),
            weight=np.where(goes_on, discount, 0.0),
            later=np.maximum(goals.position[end], 0) * machine.terminal.shape[0] + next_state,
        )

    def _scores(self, options: _Options, machine_state: int) -> np.ndarray:
        """Each option's value with the plan's current values: ``-inf`` where the leg is not allowed."""
        return options.gain + options.weight * self.values.ravel()[options.later]

    def _choose(self, rows: np.ndarray, machine_state: int) -> tuple[np.ndarray, np.ndarray, _Options]:
        """The best goal to head for from each of ``rows``, its score, and the options it was chosen from.

        Among equally good legs the choice prefers one the machine moves on
        (a waypoint on a shortest route is worth as much but explains
        nothing), then the longest (fewer re-plans), then the lowest goal
        index; a score of 0 or less means no leg is worth taking.
        """
        options = self._options(rows, machine_state)
        scores = self._scores(options, machine_state)
        best = scores.max(axis=1, keepdims=True)
        ties = scores >= best * (1.0 - 1e-9)
        moving = (options.next_state != machine_state) | (options.reward != 0.0)
        preferred = np.where((ties & moving).any(axis=1, keepdims=True), ties & moving, ties)
        chosen = np.where(preferred, options.steps, -1).argmax(axis=1)
        return chosen, scores[np.arange(len(rows)), chosen], options

    def leg(self, observation: int, machine_state: int) -> Leg | None:
        """The best leg from ``observation`` in ``machine_state``, or None when none is worth taking.

        Args:
            observation: where the agent is (any state the bundle knows the labels of).
            machine_state: the true machine state.
        """
        if self._machine.terminal[machine_state] or not 0 <= observation < len(self._goals.position):
            return None
        here = int(observation)
        chosen, scores, options = self._choose(np.array([here]), machine_state)
        best, score = int(chosen[0]), float(scores[0])
        if not score > 0.0:
            return None
        goals = self._goals
        end = int(options.end[0, best])
        followed = bool(options.followed[0, best])
        steps = int(options.steps[0, best])
        if followed:  # the states before the end show the start's labels
            space = ConstraintSpace(self.constraints)
            start, last = int(goals.state_bits[here]), int(goals.state_bits[end])
            violated = space.step(space.step(0, start, start) if steps > 1 else 0, start, last)
        else:
            violated = int(goals.violated[best])
        return Leg(
            machine_state=machine_state,
            goal=best,
            target=int(goals.state[best]),
            state=end,
            labels=goals.state_labels[end] or frozenset(),
            violated=ConstraintSpace(self.constraints).subset(violated),
            next_machine_state=int(options.next_state[0, best]),
            reward=float(options.reward[0, best]),
            steps=steps,
            value=score,
            followed=followed,
        )

    def action_table(self, q_max: np.ndarray) -> np.ndarray:
        """The plan as a policy of ``(machine state, state)``: int ``(U, S)``, -1 where no leg is worth taking.

        Each entry is the goal-conditioned greedy action toward the leg
        :meth:`leg` would choose there, so acting on the table re-plans at
        every step (the executor re-plans only when the labels change; with
        exact values in a deterministic env both reach the same return).
        States whose labels the bundle does not know get -1. ``q_max`` is
        the primitives' ``Q_MAX`` table the plan was made from.
        """
        machine = self._machine
        n_states, n_actions = q_max.shape[0], q_max.shape[3] - 1
        table = np.full((machine.terminal.shape[0], n_states), -1, dtype=np.int64)
        known = np.flatnonzero(machine.letter_of >= 0)
        for u in np.flatnonzero(~machine.terminal):
            chosen, scores, _ = self._choose(known, int(u))
            actions = q_max[known, 0, chosen, :n_actions].argmax(axis=-1)
            table[u, known] = np.where(scores > 0.0, actions, -1)
        table.setflags(write=False)
        return table

    def value(self, observation: int, machine_state: int) -> float:
        """The return the plan expects from ``observation`` in ``machine_state`` (0 if no leg is worth taking)."""
        found = self.leg(observation, machine_state)
        return 0.0 if found is None else found.value

    def route(self, start: int, machine_state: int | None = None) -> Route:
        """The legs the plan takes from ``start`` when nothing surprises it.

        Args:
            start: the start observation.
            machine_state: the machine state there (default: the machine's
                initial state).
        """
        u = self.initial if machine_state is None else machine_state
        legs: list[Leg] = []
        here = int(start)
        first = self.leg(here, u)
        outcome = "none"
        limit = len(self._goals.position) * self._machine.terminal.shape[0] + 1
        following = first
        while following is not None and len(legs) < limit:
            legs.append(following)
            here, u = following.state, following.next_machine_state
            if self._machine.terminal[u]:
                outcome = "accept" if u in self.accepting_states else "reject"
                break
            following = self.leg(here, u)
        return Route(start=int(start), machine_state=self.initial if machine_state is None else machine_state,
                     legs=tuple(legs), value=0.0 if first is None else first.value, outcome=outcome)


def blind_spot_warnings(plan: GlobalPlan) -> tuple[str, ...]:
    """One warning per proposition the plan is blind to, naming the machine states and the fix."""
    by_name: dict[str, list[BlindSpot]] = {}
    for spot in plan.blind_spots:
        by_name.setdefault(spot.proposition, []).append(spot)
    lines = []
    for name, spots in by_name.items():
        first = spots[0]
        more = f" (and in machine states {', '.join(str(s.machine_state) for s in spots[1:])})" if spots[1:] else ""
        fix = (
            f"; a bundle with {name} among its constraints sees it (smc train --constraints "
            f"{','.join([*plan.constraints, name])} --goals states)"
            if not first.constraint
            else ""
        )
        lines.append(f"the global plan may cross what it cannot see: {first.describe()}{more}{fix}")
    return tuple(lines)


def state_goal_problem(primitives: SkillPrimitives, purpose: str = "the global planner") -> str | None:
    """Why ``primitives`` cannot be planned over globally, or None when they can.

    The planner needs tables over state goals: label-goal bundles (including
    every version-1 bundle) and network bundles say where labels hold, not
    how to reach one particular state.
    """
    if not isinstance(primitives, TabularSkillPrimitives):
        return f"{purpose} needs tabular primitives with state goals; these are {type(primitives).__name__}"
    if getattr(primitives, "goal_kind", "labels") != "states":
        return f"{purpose} needs a bundle with state goals; this one has label goals"
    return None


def planner_for(primitives: SkillPrimitives, requested: str | None, *, bundle: str | None = None) -> str:
    """The planner to run: ``requested``, or by default ``"global"`` where the bundle allows it, else ``"greedy"``.

    Args:
        primitives: what the planner would plan over.
        requested: ``"global"``, ``"greedy"`` or None.
        bundle: where the primitives came from, named in the error.

    Raises:
        InputError: an unknown planner, or ``"global"`` over primitives
            without state goals.
    """
    if requested is None:
        return "greedy" if state_goal_problem(primitives) else "global"
    if requested not in PLANNERS:
        raise InputError(f"planner must be one of {', '.join(PLANNERS)}, got {requested!r}")
    if requested == "global":
        problem = state_goal_problem(primitives, "--planner global")
        if problem is not None:
            raise InputError(
                f"{problem} (train one with smc train --goals states, or use --planner greedy)", file=bundle or None
            )
    return requested


def _submasks(mask: int) -> Iterable[int]:
    """Every subset of the bits of ``mask``, the empty one included."""
    sub = mask
    while True:
        yield sub
        if sub == 0:
            return
        sub = (sub - 1) & mask


def _machine_values(
    machine: RewardMachineLike, letters: Sequence[frozenset[str]], gamma: float, step: Callable[[int, frozenset[str]], tuple[int, float]]
) -> np.ndarray:
    """The machine's own best discounted return from each state over ``letters`` (one letter per step)."""
    values = np.zeros(machine.states)
    live = [u for u in range(machine.states) if u not in machine.terminal_states]
    for _ in range(10 * machine.states + 10):
        moving = False
        for u in live:
            best = max((r + gamma * values[v] for v, r in (step(u, letter) for letter in letters)), default=0.0)
            moving = moving or abs(best - values[u]) > _TOLERANCE * abs(best)
            values[u] = best
        if not moving:
            break
    return values


def _assumed_lengths(raw: np.ndarray, bundle_gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Leg lengths from the values (``log D / log gamma``; whole numbers snapped) and where a leg is possible."""
    possible = (raw > 0.0) & (raw <= bundle_gamma * (1.0 + _ONE_STEP_SLACK))  # one step or more, reachable
    lengths = np.log(np.where(possible, raw, 1.0)) / np.log(bundle_gamma)
    # float32 tables hold gamma ** d to about 1e-7: snap whole step counts, so
    # equally long routes tie exactly (stochastic values stay as they are).
    whole = np.rint(lengths)
    return np.where(np.abs(lengths - whole) < 1e-4, whole, lengths), possible


def _follow_routes(
    q_max: np.ndarray, n_actions: int, bundle_gamma: float, task_gamma: float, goals: _Goals, letter_of: np.ndarray,
    n_violated: int, continuing: np.ndarray,
) -> _Routes:
    """Every leg's route, followed through the values where they say where each action leads (module docstring).

    ``continuing[s]`` is the leg's violated set on reaching ``s`` with the
    leg's start labels still showing (its first step reads violated set 0).
    """
    n_states, n_goals = q_max.shape[0], q_max.shape[2]
    rows = q_max[:, 0]
    # A max over the env actions as a reduction over columns: a last-axis max
    # of the strided (S, H, A) view is forty times slower.
    # A state that ends the episode: every action stays and terminates at once, worth 1 at its own goal.
    absorbing = np.zeros(n_states, dtype=bool)
    seen = np.flatnonzero(goals.position >= 0)
    own = goals.position[seen] * n_violated
    absorbing[seen] = rows[seen, own, :n_actions].max(axis=1) > bundle_gamma * (1.0 + _ONE_STEP_SLACK)
    # Entering such a goal is worth 1, not gamma, so a goal that ends the
    # episode d steps away is worth gamma ** (d - 1), as much as another goal
    # one step nearer: scaling its column by gamma puts every goal on
    # gamma ** d, so a one-step leg into it is possible, lengths count its
    # last step, and it cannot tie with the state an action enters.
    scale = np.where(absorbing[goals.state], bundle_gamma, 1.0)  # (H,)
    # A max over the env actions as a reduction over columns: a last-axis max
    # of the strided (S, H, A) view is forty times slower.
    raw = np.maximum.reduce([rows[:, :, a] for a in range(n_actions)]).astype(np.float64) * scale  # (S, H)
    lengths, possible = _assumed_lengths(raw, bundle_gamma)
    one_step = possible & (raw >= bundle_gamma * (1.0 - _ONE_STEP_SLACK))
    # Where each action leads: the goal worth gamma (scaled as above) when terminating right after it.
    successor = np.stack([(rows[:, :, a] * scale).argmax(axis=1) for a in range(n_actions)], axis=1)  # (S, A) goal
    known = np.take_along_axis(rows[:, :, :n_actions], successor[:, None, :], axis=1)[:, 0, :] * scale[
        successor
    ] >= bundle_gamma * (1.0 - _ONE_STEP_SLACK)
    successor = goals.state[successor]

    # One step toward every goal from every state, then pointer doubling:
    # a leg that goes on from its first state s goes on as the continuation
    # from s toward h does (the executor reads violated set continuing[s]
    # there), so log2(S) rounds of "jump to where that stops" suffice.
    columns = np.arange(n_goals)[None, :]
    here = np.arange(n_states)[:, None]

    def leads(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where the executor's greedy action on ``values`` (S, H, A + 1) leads, whether that is unknown, and whether the leg ends."""
        greedy = np.ascontiguousarray(values[:, :, :n_actions]).argmax(axis=-1)  # (S, H): the executor's action
        to = successor[here, greedy]
        lost = ~known[here, greedy]  # the values do not say where this action leads
        return to, lost, lost | (letter_of[to] != letter_of[here]) | (to == goals.state[None, :]) | absorbing[to]

    first, first_lost, first_done = leads(rows)
    to, lost, done = leads(q_max[np.arange(n_states), continuing]) if continuing.any() else leads(rows)
    length = np.ones((n_states, n_goals), dtype=np.int64)
    for _ in range(int(np.ceil(np.log2(max(n_states, 2)))) + 1):
        if done.all():
            break
        later = ~done
        jump = to[later]
        cols = np.broadcast_to(columns, to.shape)[later]
        length[later] += length[jump, cols]
        lost[later] = lost[jump, cols]
        done_next = done[jump, cols]
        to[later] = to[jump, cols]
        done[later] = done_next
    to = np.where(first_done, first, to[first, columns])
    length = np.where(first_done, 1, 1 + length[first, columns])
    lost = np.where(first_done, first_lost, lost[first, columns])
    done = first_done | done[first, columns]
    # A route that never changes its labels nor arrives goes round in circles: no leg.
    reachable = possible & done & (letter_of >= 0)[:, None]
    followed = done & ~lost
    end = np.where(followed, to, goals.state[None, :])
    steps = np.where(followed, length, np.where(possible, np.rint(lengths), 0)).astype(np.int64)
    reachable &= ~absorbing[:, None]
    discount = np.where(followed, task_gamma ** steps.astype(np.float64), task_gamma**lengths)
    routes = _Routes(
        followed=followed, reachable=reachable, end=end, first=first,
        discount=np.where(reachable, discount, 0.0), steps=steps, one_step=one_step,
    )
    for array in vars(routes).values():
        array.setflags(write=False)
    return routes


def _machine_tables(
    machine: RewardMachineLike, letters: Sequence[frozenset[str]], letter_of: np.ndarray, space: ConstraintSpace,
    step: Callable[[int, frozenset[str]], tuple[int, float]],
) -> _Machine:
    """The machine's moves on the bundle's label sets, and which assumed middles keep it where it is."""
    n_machine, k = int(machine.states), space.size
    terminal = np.zeros(n_machine, dtype=bool)
    terminal[list(machine.terminal_states)] = True
    next_state = np.tile(np.arange(n_machine)[:, None], (1, len(letters)))
    reward = np.zeros((n_machine, len(letters)))
    for u in np.flatnonzero(~terminal):
        for i, letter in enumerate(letters):
            next_state[u, i], reward[u, i] = step(int(u), letter)
    keeps_letter = (next_state == np.arange(n_machine)[:, None]) & (reward == 0.0) & ~terminal[:, None]
    keeps = np.where(letter_of >= 0, keeps_letter[:, np.maximum(letter_of, 0)], False)
    # middle_ok[u, c, b]: every middle label set an assumed leg to constraint
    # bits b with violated set c may show (some goal state shows it) has a
    # completion that keeps the machine in u. A middle state shows no
    # constraint outside c, and those of c that are false at the end each
    # show in some middle state; which of them show together is unknown.
    by_bits: dict[int, list[int]] = {}
    for i, letter in enumerate(letters):
        by_bits.setdefault(space.bits(letter), []).append(i)
    middle_ok = np.zeros((n_machine, k, k), dtype=bool)
    for u in np.flatnonzero(~terminal):
        kept = {bits: bool(keeps_letter[u, shown].any()) for bits, shown in by_bits.items()}
        for c in range(k):
            for b in range(k):
                middle_ok[u, c, b] = all(kept.get(t, True) for t in _submasks(c & ~b))
    tables = _Machine(next_state=next_state, reward=reward, terminal=terminal, letter_of=letter_of, keeps=keeps,
                      middle_ok=middle_ok)
    for array in vars(tables).values():
        array.setflags(write=False)
    return tables


def plan_globally(
    machine: RewardMachineLike,
    primitives: SkillPrimitives,
    *,
    gamma: float | None = None,
) -> GlobalPlan:
    """Plan ``machine``'s task over the state-goal ``primitives``: no model, no learning.

    Args:
        machine: the task's reward machine (a skill machine is one).
        primitives: tabular primitives with state goals.
        gamma: the task's discount (default: the machine's ``gamma`` if it
            has one, else the bundle's). Legs measured in the bundle's
            discount are converted (``D ** (log gamma / log gamma_bundle)``).

    Raises:
        InputError: primitives without state goals (:func:`state_goal_problem`).

    Example:
        >>> from smc.envs import make_env
        >>> from smc.pipeline import read_compile_input, skill_machine_for_env
        >>> from smc.skills import default_bundle, load_bundle
        >>> env = make_env("office", start="classic")
        >>> primitives = load_bundle(default_bundle("office"), env)
        >>> sm, _ = skill_machine_for_env(read_compile_input("tasks/office/coffee.ltl"), env,
        ...                               bundle_constraints=primitives.constraints)
        >>> route = plan_globally(sm, primitives).route(env.unwrapped.state_of((2, 1)))
        >>> route.steps, [sorted(leg.labels) for leg in route.legs if leg.next_machine_state != leg.machine_state]
        (15, [['coffee'], ['office']])
    """
    problem = state_goal_problem(primitives)
    if problem is not None:
        raise InputError(problem, hint="train one with smc train --goals states")
    assert isinstance(primitives, TabularSkillPrimitives)
    task_gamma = float(gamma if gamma is not None else getattr(machine, "gamma", primitives.gamma))
    space = ConstraintSpace(tuple(primitives.constraints))
    k, n_states = space.size, primitives.n_states
    goal_list = primitives.goals
    goal_states = tuple(int(goal.state) for goal in goal_list[::k])  # type: ignore[arg-type]
    state_labels: list[frozenset[str] | None] = [None] * n_states
    position = np.full(n_states, -1, dtype=np.int64)
    for i, state in enumerate(goal_states):
        state_labels[state] = goal_list[i * k].labels
        position[state] = i
    state_bits = np.array([-1 if labels is None else space.bits(labels) for labels in state_labels], dtype=np.int64)
    goals = _Goals(
        state=np.array([g.state for g in goal_list], dtype=np.int64),
        violated=np.arange(len(goal_list)) % k,
        bits=np.array([space.bits(g.labels) for g in goal_list], dtype=np.int64),
        state_bits=state_bits, state_labels=tuple(state_labels), position=position,
    )

    # The machine on every label set the bundle knows of (the goal states' labels).
    letters = sorted({g.labels for g in goal_list[::k]}, key=sorted)
    letter_index = {letter: i for i, letter in enumerate(letters)}
    letter_of = np.array([-1 if labels is None else letter_index[labels] for labels in state_labels], dtype=np.int64)
    memo: dict[tuple[int, frozenset[str]], tuple[int, float]] = {}

    def step(u: int, letter: frozenset[str]) -> tuple[int, float]:
        if (u, letter) not in memo:
            following, reward = machine.step(u, letter)
            memo[(u, letter)] = (int(following), float(reward))
        return memo[(u, letter)]

    tables = _machine_tables(machine, letters, letter_of, space, step)
    # A leg's violated set once it has stepped through states showing its start's labels.
    shown = np.maximum(state_bits, 0)
    continuing = space.step(np.zeros_like(shown), shown, shown)
    routes = _follow_routes(
        primitives.q_max, primitives.n_actions, float(primitives.gamma), task_gamma, goals, letter_of, k, continuing
    )
    plan = GlobalPlan(
        gamma=task_gamma, initial=int(machine.initial), accepting_states=frozenset(machine.accepting_states),
        constraints=space.constraints, goal_states=goal_states, values=np.zeros((len(goal_states), machine.states)),
        sweeps=0, followed=float(routes.followed[routes.reachable].mean()) if routes.reachable.any() else 1.0,
        blind_spots=(), _routes=routes, _machine=tables, _goals=goals,
    )
    # Value iteration over (goal state, machine state), in place: each machine
    # state's options from every goal state are fixed, only the values move.
    rows = np.array(goal_states, dtype=np.int64)
    live = [int(u) for u in np.flatnonzero(~tables.terminal)]
    options = {u: plan._options(rows, u) for u in live}
    values, sweeps = plan.values, 0
    while True:
        sweeps += 1
        moving = False
        for u in live:
            best = np.maximum(plan._scores(options[u], u).max(axis=1, initial=-np.inf), 0.0)
            moving = moving or bool((np.abs(best - values[:, u]) > _TOLERANCE * best).any())
            values[:, u] = best
        if not moving or sweeps >= 100_000:
            break
    values.setflags(write=False)
    assumed = routes.reachable & ~routes.followed
    blind = () if not assumed.any() else _blind_spots(
        machine, letters, space, goal_list[::k], step, task_gamma, tables.terminal
    )
    return dataclasses.replace(plan, sweeps=sweeps, blind_spots=blind)


def _blind_spots(
    machine: RewardMachineLike,
    letters: Sequence[frozenset[str]],
    space: ConstraintSpace,
    goal_rows: Sequence[Any],
    step: Callable[[int, frozenset[str]], tuple[int, float]],
    gamma: float,
    terminal: np.ndarray,
) -> tuple[BlindSpot, ...]:
    """What the plan's legs assume and the bundle cannot check, where it would set the task back.

    Two things are invisible (module docstring): label sets with the same
    constraint bits look alike, so a leg allowed because a middle state *may*
    keep the machine where it is may cross one that does not; and a constraint
    true at a leg's end may also be crossed on the way. A crossing
    is a setback when the reward it pays plus the machine's best return from
    where it leads is below the best return from where it was (the machine's
    own values over the bundle's label sets, one label set per step).
    """
    worth = _machine_values(machine, letters, gamma, step)
    shown_by: dict[str, int] = {}
    for goal in goal_rows:
        for name in goal.labels:
            shown_by[name] = shown_by.get(name, 0) + 1
    constraints = frozenset(space.constraints)
    reachable, frontier = {machine.initial}, [machine.initial]
    while frontier:
        u = frontier.pop()
        for letter in letters:
            v = step(u, letter)[0]
            if v not in reachable and not terminal[u]:
                reachable.add(v)
                frontier.append(v)
    found: dict[tuple[str, bool, int], BlindSpot] = {}

    def note(name: str, shown: bool, u: int, moved: int) -> None:
        key = (name, shown, u)
        if key not in found:
            failed = bool(terminal[moved]) and moved not in machine.accepting_states
            found[key] = BlindSpot(name, shown, u, moved, failed, name in constraints)

    def gain(u: int, letter: frozenset[str]) -> float:
        moved, reward = step(u, letter)
        return reward + worth[moved]

    live = sorted(u for u in reachable if not terminal[u])
    # Constraints a leg in u may end on (reaching such a state is worth something).
    ends: dict[int, set[str]] = {u: set() for u in live}
    for u in live:
        for letter in letters:
            moved, reward = step(u, letter)
            if reward + worth[moved] > 0.0:
                ends[u].update(letter & constraints)
    for u in live:
        neutral = [letter for letter in letters if step(u, letter) == (u, 0.0)]
        for letter in letters:
            if gain(u, letter) >= worth[u] - 1e-9:
                continue  # neutral, or progress: re-planning takes it from there
            moved = step(u, letter)[0]
            # It looks like the neutral middle states with the same constraint
            # bits; the nearest of them say which propositions tell it apart.
            alike = [other for other in neutral if space.bits(other) == space.bits(letter)]
            nearest = min((len(letter ^ other) for other in alike), default=0)
            for other in (other for other in alike if len(letter ^ other) == nearest):
                for name in sorted(letter - other):
                    note(name, True, u, moved)
                for name in sorted(other - letter):
                    note(name, False, u, moved)
            for name in sorted(letter & ends[u]):
                if shown_by.get(name, 0) > 1:
                    note(name, True, u, moved)
    return tuple(found.values())


class PlannedEpisode:
    """Executes a :class:`GlobalPlan` for one episode: follow the leg's target, re-plan on label changes.

    Between re-plans the labels do not change; the greedy action reads
    ``Q_MAX(s, c, h, a)`` with ``c`` the leg's own violated set, empty at
    its start and updated by :meth:`ConstraintSpace.step` (it holds the
    start's constraints once a step has entered a state showing them), as
    the plan's followed routes assumed.

    Args:
        plan: the solved plan.
        primitives: the state-goal primitives it was planned over (their
            ``Q_MAX`` gives the goal-conditioned greedy action).
        fallback: the action to take where no leg is worth taking, as
            ``fallback(machine_state, observation, violated)`` (the skill
            machine's greedy action, say).

    Attributes:
        leg: the leg being followed (None while falling back).
        surprises: in this episode, steps where the machine moved or paid
            other than at the leg's end as planned (while a leg was being
            followed).
    """

    def __init__(
        self, plan: GlobalPlan, primitives: TabularSkillPrimitives, fallback: Callable[[int, Any, int], int]
    ) -> None:
        self.plan = plan
        self.q_max = primitives.q_max
        self.n_actions = primitives.n_actions
        self.fallback = fallback
        self.leg: Leg | None = None
        self.labels: frozenset[str] = frozenset()
        self.surprises = 0
        self._space = ConstraintSpace(plan.constraints)
        self._violated = 0  # the leg's violated set

    def begin(self, observation: int, machine_state: int, labels: frozenset[str]) -> None:
        """Plan the first leg of an episode."""
        self.surprises = 0
        self._replan(observation, machine_state, labels)

    def _replan(self, observation: int, machine_state: int, labels: frozenset[str]) -> None:
        self.leg = self.plan.leg(int(observation), machine_state)
        self.labels = labels
        self._violated = 0

    def action(self, machine_state: int, observation: int, violated: int) -> int:
        """The goal-conditioned greedy action toward the target (the fallback's where there is none)."""
        if self.leg is None:
            return self.fallback(machine_state, observation, violated)
        return int(np.argmax(self.q_max[int(observation), self._violated, self.leg.goal, : self.n_actions]))

    def moved(self, observation: int, labels: frozenset[str], before: int, after: int, reward: float) -> None:
        """Account for a step from machine state ``before`` to ``after``: count a surprise, re-plan where due."""
        leg = self.leg
        arrived = leg is not None and int(observation) in (leg.state, leg.target)
        planned = leg is not None and int(observation) == leg.state and after == leg.next_machine_state
        if leg is not None and (after != before or reward) and not planned:
            self.surprises += 1
        if labels != self.labels or after != before or arrived or leg is None:
            self._replan(observation, after, labels)
        else:
            self._violated = self._space.step(self._violated, self._space.bits(self.labels), self._space.bits(labels))
