"""Global zero-shot plans from state-goal world value functions (docs/THEORY.md section 10).

A skill machine is *recursively* optimal: in each reward-machine state it
heads for the nearest place where its best edge's label holds. With state
goals the same world value functions say how well, and how soon, the agent
can reach one particular state ``x'`` with a given violated set ``c'``:
from ``s``, ``D(s, (x', c')) = max_a Q_MAX(s, {}, (x', c'), a)`` is
``gamma ** d`` for a ``d``-step route in a deterministic env. This module
plans over the small abstract graph whose nodes are (goal state, machine
state) pairs, using only those values and the reward machine, never the
env's transition model:

* a *leg* from ``(s, u)`` to goal ``h = (x', c')`` takes the agent to ``x'``,
  where the machine reads ``L(x')`` and moves to ``u' = delta(u, L(x'))``
  with reward ``r``; it is worth ``D / gamma * r + D * V(x', u')``;
* ``V(x, u)``, the best sum over sequences of legs, is the fixed point of
  value iteration over those nodes (:func:`plan_globally`).

What a leg assumes about the states *between* ``s`` and ``x'``: the machine
must stay in ``u`` while the agent crosses them. The violated set says what
the route did with each constraint ``p`` of the bundle: a constraint not in
``c'`` kept its truth value the whole way; one in ``c'`` but true at neither
end was crossed. A leg is allowed only if every middle label set consistent
with that (and shown by some goal state) can keep the machine in ``u``, so
with constraints covering the task's relevant propositions, routes through a
decoration or an office the task forbids are never planned. Propositions
the bundle has no constraint for, and re-entering a proposition already
toggled at the leg's ends, are *blind*: the plan assumes the route does not
cross them. :attr:`GlobalPlan.blind_spots` names the blind propositions
whose crossing would set the task back (the machine moves to a state from
which its best discounted return is lower), so callers can warn; one-step
legs have no middle and are always allowed.

Executing a plan (:class:`PlannedEpisode`, used by
:func:`smc.runtime.execute.execute` with ``planner="global"``) follows the
chosen leg's target with the goal-conditioned greedy action
``argmax_a Q_MAX(s, c, h, a)`` and re-plans from the true machine state after
every label change and on reaching the target, so a surprise (a label
crossed on the way, a stochastic slip into another state) is recovered from.
In a deterministic env where every route between the places that move the
machine is visible to the violated sets, the plan is the product-MDP
optimum (the tests check it against :func:`smc.envs.solve`).
"""

from __future__ import annotations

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
    "plan_globally",
    "planner_for",
    "state_goal_problem",
]

#: The planners ``smc run --planner`` offers: the paper's skill machine and this module's.
PLANNERS = ("global", "greedy")

#: Relative slack when telling a one-step leg (``D = gamma``) or a zero-step one (``D = 1``) apart.
_ONE_STEP_SLACK = 1e-6
#: Value iteration over the abstract graph stops when no value moves by more.
_TOLERANCE = 1e-12


@dataclass(frozen=True)
class Leg:
    """One planned stretch: reach a goal state, where the machine reads its labels.

    Attributes:
        machine_state: the machine state ``u`` during the leg.
        goal: index of the target goal ``(x', c')`` in the primitives' goal list.
        state: the target state ``x'`` (an observation index).
        labels: ``L(x')``, what the machine reads on arrival.
        violated: ``c'``, the constraints the route toggles on the way.
        next_machine_state: ``delta(u, L(x'))``.
        reward: the machine's reward on arrival.
        steps: the route's length as the values tell it (``log D / log gamma``,
            rounded; exact in deterministic envs).
        value: the discounted return the plan expects from the leg's start.
    """

    machine_state: int
    goal: int
    state: int
    labels: frozenset[str]
    violated: frozenset[str]
    next_machine_state: int
    reward: float
    steps: int
    value: float

    def to_json(self) -> dict[str, Any]:
        return {
            "machine_state": self.machine_state,
            "state": self.state,
            "labels": sorted(self.labels),
            "violated": sorted(self.violated),
            "next_machine_state": self.next_machine_state,
            "reward": self.reward,
            "steps": self.steps,
            "value": self.value,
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
    """Something on a route the plan cannot see, that would set the task back.

    Attributes:
        proposition: the proposition.
        shown: True when the setback is crossing a state that shows it,
            False when it is crossing one that lacks it (the plan assumed
            a state showing it, such as a ``p U q`` task's ``p``).
        machine_state: the machine state where it matters.
        moves_to: the machine state the crossing would move to.
        fails: whether that state is a rejecting terminal (the task fails).
        constraint: whether the proposition is one of the bundle's
            constraints (then only re-entering it on a leg that starts or
            ends on it is invisible, which matters where several states show it).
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
            "the violated set cannot see it re-entered on a leg that starts or ends on it"
            if self.constraint
            else f"{self.proposition} is not one of the bundle's constraints"
        )
        return f"crossing {what} in machine state {self.machine_state} {effect}, and {why}"


@dataclass(frozen=True, eq=False)
class _Tables:
    """The arrays a plan is computed from and chooses legs with (private, read-only)."""

    discount: np.ndarray  # (S, H) machine-discount of the leg from s to goal h, 0 where impossible
    one_step: np.ndarray  # (S, H) bool: a one-step leg (no middle states)
    goal_state: np.ndarray  # (H,) observation of each goal
    goal_position: np.ndarray  # (H,) index of each goal's state in the goal-state list
    goal_violated: np.ndarray  # (H,) violated index of each goal
    goal_bits: np.ndarray  # (H,) constraint bits of each goal's labels
    state_bits: np.ndarray  # (S,) constraint bits of each state (-1 where unknown)
    next_machine: np.ndarray  # (U, H) delta(u, L(x_h))
    reward: np.ndarray  # (U, H)
    middle_ok: np.ndarray  # (U, K, K, K) bool: [u, start bits, c', end bits]
    terminal: np.ndarray  # (U,) bool
    gamma: float
    labels: tuple[frozenset[str], ...]  # (H,) labels of each goal
    violated: tuple[frozenset[str], ...]  # (H,)
    steps: np.ndarray  # (S, H) int: estimated leg lengths


@dataclass(frozen=True, eq=False)
class GlobalPlan:
    """The solved abstract graph of one task over one bundle.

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
        blind_spots: propositions whose crossing the plan cannot see and
            that would set the task back (see the module docstring).
    """

    gamma: float
    initial: int
    accepting_states: frozenset[int]
    constraints: tuple[str, ...]
    goal_states: tuple[int, ...]
    values: np.ndarray
    sweeps: int
    blind_spots: tuple[BlindSpot, ...]
    _tables: _Tables = field(repr=False)

    def _scores(self, observation: int, machine_state: int, bits: int) -> np.ndarray:
        t = self._tables
        following = t.next_machine[machine_state]
        later = np.where(t.terminal[following], 0.0, self.values[t.goal_position, following])
        discount = t.discount[observation]
        allowed = (t.one_step[observation] | t.middle_ok[machine_state, bits, t.goal_violated, t.goal_bits]) & (
            discount > 0.0
        )
        scores = discount * (t.reward[machine_state] / self.gamma + later)
        return np.where(allowed, scores, -np.inf)

    def _bits(self, observation: int, labels: Iterable[str] | None) -> int:
        """The constraint bits of the labels at ``observation`` (given, or the bundle's)."""
        if labels is not None:
            return ConstraintSpace(self.constraints).bits(labels)
        bits = int(self._tables.state_bits[observation])
        if bits < 0:
            raise InputError(f"the labels of state {observation} are unknown to the bundle; pass them")
        return bits

    def leg(self, observation: int, machine_state: int, labels: Iterable[str] | None = None) -> Leg | None:
        """The best leg from ``observation`` in ``machine_state``, or None when none is worth taking.

        Args:
            observation: where the agent is (any state, not only a goal state).
            machine_state: the true machine state.
            labels: the labels the agent sees there (default: the bundle's
                labels of that state).
        """
        t = self._tables
        if t.terminal[machine_state]:
            return None
        scores = self._scores(int(observation), machine_state, self._bits(int(observation), labels))
        best = int(np.argmax(scores))
        if not scores[best] > 0.0:
            return None
        # Among equally good legs prefer one the machine moves on: a waypoint
        # on a shortest route is worth as much but explains nothing.
        ties = np.flatnonzero(scores >= scores[best] * (1.0 - 1e-9))
        moving = ties[(t.next_machine[machine_state, ties] != machine_state) | (t.reward[machine_state, ties] != 0.0)]
        best = int(moving[0]) if moving.size else best
        return Leg(
            machine_state=machine_state,
            goal=best,
            state=int(t.goal_state[best]),
            labels=t.labels[best],
            violated=t.violated[best],
            next_machine_state=int(t.next_machine[machine_state, best]),
            reward=float(t.reward[machine_state, best]),
            steps=int(t.steps[int(observation), best]),
            value=float(scores[best]),
        )

    def value(self, observation: int, machine_state: int, labels: Iterable[str] | None = None) -> float:
        """The return the plan expects from ``observation`` in ``machine_state`` (0 if no leg is worth taking)."""
        found = self.leg(observation, machine_state, labels)
        return 0.0 if found is None else found.value

    def route(self, start: int, machine_state: int | None = None, labels: Iterable[str] | None = None) -> Route:
        """The legs the plan takes from ``start`` when nothing surprises it.

        Args:
            start: the start observation.
            machine_state: the machine state there (default: the machine's
                initial state).
            labels: the labels at ``start`` (default: the bundle's).
        """
        u = self.initial if machine_state is None else machine_state
        legs: list[Leg] = []
        here, shown = int(start), labels
        first = self.leg(here, u, shown)
        value = 0.0 if first is None else first.value
        outcome = "none"
        limit = len(self.goal_states) * self._tables.next_machine.shape[0] + 1
        while len(legs) < limit:
            step = self.leg(here, u, shown) if legs else first
            if step is None:
                break
            legs.append(step)
            here, u, shown = step.state, step.next_machine_state, None
            if self._tables.terminal[u]:
                outcome = "accept" if u in self.accepting_states else "reject"
                break
        return Route(start=int(start), machine_state=self.initial if machine_state is None else machine_state,
                     legs=tuple(legs), value=value, outcome=outcome)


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


def planner_for(primitives: SkillPrimitives, requested: str | None) -> str:
    """The planner to run: ``requested``, or by default ``"global"`` where the bundle allows it, else ``"greedy"``.

    Raises:
        InputError: an unknown planner, or ``"global"`` over primitives
            without state goals.
    """
    if requested is None:
        return "greedy" if state_goal_problem(primitives) else "global"
    if requested not in PLANNERS:
        raise InputError(f"planner must be one of {', '.join(PLANNERS)}, got {requested!r}")
    if requested == "global":
        problem = state_goal_problem(primitives)
        if problem is not None:
            raise InputError(problem, hint="train one with smc train --goals states, or use --planner greedy")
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
        change = 0.0
        for u in live:
            best = max((r + gamma * values[v] for v, r in (step(u, letter) for letter in letters)), default=0.0)
            change = max(change, abs(best - values[u]))
            values[u] = best
        if change <= _TOLERANCE:
            break
    return values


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
        >>> route.steps, [sorted(leg.labels) for leg in route.legs]
        (15, [['coffee'], ['office']])
    """
    problem = state_goal_problem(primitives)
    if problem is not None:
        raise InputError(problem, hint="train one with smc train --goals states")
    assert isinstance(primitives, TabularSkillPrimitives)
    task_gamma = float(gamma if gamma is not None else getattr(machine, "gamma", primitives.gamma))
    bundle_gamma = float(primitives.gamma)
    space = ConstraintSpace(tuple(primitives.constraints))
    k, n_actions = space.size, primitives.n_actions
    goals = primitives.goals
    goal_states = tuple(int(goal.state) for goal in goals[::k])  # type: ignore[arg-type]
    n_goals = len(goals)

    # Leg discounts from every state with nothing violated yet, in the task's discount.
    raw = primitives.q_max[:, 0, :, :n_actions].max(axis=-1).astype(np.float64)  # (S, H)
    possible = (raw > 0.0) & (raw <= bundle_gamma * (1.0 + _ONE_STEP_SLACK))  # >= 1 step, reachable
    safe = np.where(possible, raw, 1.0)
    lengths = np.log(safe) / np.log(bundle_gamma)
    # float32 tables hold gamma ** d to about 1e-7: snap whole step counts, so
    # equally long routes tie exactly (stochastic values stay as they are).
    whole = np.rint(lengths)
    lengths = np.where(np.abs(lengths - whole) < 1e-4, whole, lengths)
    discount = np.where(possible, task_gamma**lengths, 0.0)
    one_step = possible & (raw >= bundle_gamma * (1.0 - _ONE_STEP_SLACK))
    steps = np.where(possible, np.rint(lengths), 0).astype(np.int64)

    goal_state = np.array([g.state for g in goals], dtype=np.int64)
    goal_position = np.arange(n_goals) // k
    goal_violated = np.arange(n_goals) % k
    labels = tuple(g.labels for g in goals)
    goal_bits = np.array([space.bits(g.labels) for g in goals], dtype=np.int64)
    state_bits = np.full(primitives.n_states, -1, dtype=np.int64)
    state_bits[list(goal_states)] = goal_bits[::k]

    # The machine on every label set the bundle knows of (the goal states' labels).
    letters = sorted({g.labels for g in goals[::k]}, key=sorted)
    memo: dict[tuple[int, frozenset[str]], tuple[int, float]] = {}

    def step(u: int, letter: frozenset[str]) -> tuple[int, float]:
        key = (u, letter)
        if key not in memo:
            following, reward = machine.step(u, letter)
            memo[key] = (int(following), float(reward))
        return memo[key]

    n_machine = int(machine.states)
    terminal = np.zeros(n_machine, dtype=bool)
    terminal[list(machine.terminal_states)] = True
    next_machine = np.zeros((n_machine, n_goals), dtype=np.int64)
    reward = np.zeros((n_machine, n_goals))
    letter_index = {letter: i for i, letter in enumerate(letters)}
    goal_letter = np.array([letter_index[g.labels] for g in goals])
    for u in range(n_machine):
        if terminal[u]:
            next_machine[u] = u
            continue
        moves = [step(u, letter) for letter in letters]
        next_machine[u] = np.array([m[0] for m in moves])[goal_letter]
        reward[u] = np.array([m[1] for m in moves])[goal_letter]

    # middle_ok[u, a, c, b]: every middle label set a leg from constraint bits
    # a to bits b with violated set c may show keeps the machine in u.
    by_bits: dict[int, list[frozenset[str]]] = {}
    for letter in letters:
        by_bits.setdefault(space.bits(letter), []).append(letter)
    middle_ok = np.zeros((n_machine, k, k, k), dtype=bool)
    full = k - 1
    for u in range(n_machine):
        if terminal[u]:
            continue
        keeps = {bits: any(step(u, letter) == (u, 0.0) for letter in shown) for bits, shown in by_bits.items()}
        for a in range(k):
            for c in range(k):
                base = a & (full & ~c)
                crossed = c & ~a
                for b in range(k):
                    middle_ok[u, a, c, b] = all(keeps.get(base | t, True) for t in _submasks(crossed & ~b))

    tables = _Tables(
        discount=discount, one_step=one_step, goal_state=goal_state, goal_position=goal_position,
        goal_violated=goal_violated, goal_bits=goal_bits, state_bits=state_bits, next_machine=next_machine,
        reward=reward, middle_ok=middle_ok, terminal=terminal, gamma=task_gamma, labels=labels,
        violated=tuple(g.violated for g in goals), steps=steps,
    )
    for array in (discount, one_step, goal_state, goal_position, goal_violated, goal_bits, state_bits, next_machine,
                  reward, middle_ok, terminal, steps):
        array.setflags(write=False)

    # Value iteration over (goal state, machine state).
    positions = np.array(goal_states, dtype=np.int64)
    values = np.zeros((len(goal_states), n_machine))
    allowed = {}
    gains = {}
    for u in range(n_machine):
        if terminal[u]:
            continue
        middle = middle_ok[u][state_bits[positions][:, None], goal_violated[None, :], goal_bits[None, :]]
        allowed[u] = (one_step[positions] | middle) & (discount[positions] > 0.0)
        gains[u] = reward[u] / task_gamma
    sweeps = 0
    while True:
        sweeps += 1
        change = 0.0
        for u, ok in allowed.items():
            following = next_machine[u]
            later = np.where(terminal[following], 0.0, values[goal_position, following])
            scores = np.where(ok, discount[positions] * (gains[u] + later)[None, :], 0.0)
            best = np.maximum(scores.max(axis=1), 0.0)
            change = max(change, float(np.abs(best - values[:, u]).max(initial=0.0)))
            values[:, u] = best
        if change <= _TOLERANCE or sweeps >= 100_000:
            break
    values.setflags(write=False)

    blind = _blind_spots(machine, letters, space, goals[::k], step, task_gamma, terminal)
    return GlobalPlan(
        gamma=task_gamma, initial=int(machine.initial), accepting_states=frozenset(machine.accepting_states),
        constraints=space.constraints, goal_states=goal_states, values=values, sweeps=sweeps, blind_spots=blind,
        _tables=tables,
    )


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
    already toggled at a leg's ends may be re-entered on the way. A crossing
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
    # Constraints a leg in u may start on (u is entered, or kept, on reaching a
    # state showing them) or end on (reaching such a state is worth something).
    ends: dict[int, set[str]] = {u: set() for u in live}
    for u in live:
        for letter in letters:
            moved, reward = step(u, letter)
            if moved in ends:
                ends[moved].update(letter & constraints)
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

    Between re-plans the labels do not change, so the violated set of the
    leg stays empty and the greedy action reads ``Q_MAX(s, {}, h, a)``.

    Args:
        plan: the solved plan.
        primitives: the state-goal primitives it was planned over (their
            ``Q_MAX`` gives the goal-conditioned greedy action).
        fallback: the action to take where no leg is worth taking, as
            ``fallback(machine_state, observation, violated)`` (the skill
            machine's greedy action, say).

    Attributes:
        target: the leg being followed (None while falling back).
        surprises: in this episode, steps where the machine moved or paid
            other than on arriving at the target as planned (while a leg
            was being followed).
    """

    def __init__(
        self, plan: GlobalPlan, primitives: TabularSkillPrimitives, fallback: Callable[[int, Any, int], int]
    ) -> None:
        self.plan = plan
        self.q_max = primitives.q_max
        self.n_actions = primitives.n_actions
        self.fallback = fallback
        self.target: Leg | None = None
        self.labels: frozenset[str] = frozenset()
        self.surprises = 0

    def begin(self, observation: int, machine_state: int, labels: frozenset[str]) -> None:
        """Plan the first leg of an episode."""
        self.surprises = 0
        self._replan(observation, machine_state, labels)

    def _replan(self, observation: int, machine_state: int, labels: frozenset[str]) -> None:
        self.target = self.plan.leg(int(observation), machine_state, labels)
        self.labels = labels

    def action(self, machine_state: int, observation: int, violated: int) -> int:
        """The goal-conditioned greedy action toward the target (the fallback's where there is none)."""
        if self.target is None:
            return self.fallback(machine_state, observation, violated)
        return int(np.argmax(self.q_max[int(observation), 0, self.target.goal, : self.n_actions]))

    def moved(self, observation: int, labels: frozenset[str], before: int, after: int, reward: float) -> None:
        """Account for a step from machine state ``before`` to ``after``: count a surprise, re-plan where due."""
        target = self.target
        arrived = target is not None and int(observation) == target.state
        planned = arrived and target is not None and after == target.next_machine_state
        if target is not None and (after != before or reward) and not planned:
            self.surprises += 1
        if labels != self.labels or after != before or arrived or target is None:
            self._replan(observation, after, labels)
