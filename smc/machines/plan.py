"""Planning over a reward machine: the first half of the thesis' Algorithm 10.

Value iteration on the (tiny) reward machine gives ``Q(u, sigma)`` for every
non-terminal state ``u`` and outgoing edge label ``sigma``. From those values
each state gets its skill: ``sigma_P`` (the label of the best edge: what to
achieve), ``sigma_C`` (the labels of edges that lead to no reward: what to
avoid), and the skill expression ``sigma_P & !hat(sigma_C)`` in negation
normal form.

``hat(sigma_C)`` (:func:`constraint_avoidance`) says, with constraint
primitives ``@p`` ("``p`` held at some step of this stage"), which stages may have
crossed a ``sigma_C`` state on the way. It reads the path, not the state the
stage ends in, so it keeps only what constraint primitives can see: for every
letter satisfying ``sigma_C``, the conjunction of ``@p`` over the constraints
true in it. Replacing constraint propositions by primitives in place would
mix the two (``!decoration U coffee`` fails on ``decoration & !coffee``,
whose ``!coffee`` the goal ``coffee`` makes false, so the skill would have
avoided nothing). Letters with no constraint true cannot be seen at all:
:func:`unavoidable` names them, and the commands warn.

Alphabet-aware planning (beyond the paper): when the label sets that can
actually occur are known, edges no occurring set satisfies are dropped before
value iteration, so ``sigma_P`` is never an impossible combination such as
``coffee & office`` in the office world.

What can be reached is decided on the machine's graph, never by a value:
a state is *achievable* when some path of possible edges leads to an edge
that pays, and ``sigma_C`` holds the possible edges from which nothing
paying can be reached. A value compared with a threshold would call a
300-stage task (``0.9 ** 300`` is about ``1e-14``) hopeless. Values only
choose among the edges that lead somewhere, so they must stay positive
floats: a ``gamma`` whose power over the machine's depth underflows is
refused (:func:`check_depth`), and value iteration stops on a change
relative to each value, not an absolute one.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

from smc.automata.bdd import Alphabet, Function
from smc.discount import DEFAULT_GAMMA, check_gamma
from smc.errors import InputError, UnachievableTaskError
from smc.logic import boolexpr as bx
from smc.logic.boolexpr import B_FALSE, BoolExpr, conj, constraint, disj, evaluate, neg

__all__ = [
    "EdgeLike",
    "PlannableMachine",
    "StatePlan",
    "Plan",
    "plan_machine",
    "constraint_avoidance",
    "unavoidable",
    "check_depth",
    "DEFAULT_TOLERANCE",
    "SMALLEST_VALUE",
]

#: Value iteration stops when no value moves by more than this fraction of itself.
DEFAULT_TOLERANCE = 1e-12

#: The smallest value planning trusts: the least positive normal float (about 2.2e-308).
#: Below it floats lose precision, and further down round to 0.
SMALLEST_VALUE = sys.float_info.min


class EdgeLike(Protocol):
    """What planning needs of a reward-machine edge."""

    @property
    def source(self) -> int: ...
    @property
    def target(self) -> int: ...
    @property
    def label(self) -> BoolExpr: ...
    @property
    def reward(self) -> float: ...


class PlannableMachine(Protocol):
    """What planning needs of a reward machine."""

    @property
    def propositions(self) -> tuple[str, ...]: ...
    @property
    def initial(self) -> int: ...
    @property
    def states(self) -> int: ...
    @property
    def terminal_states(self) -> frozenset[int]: ...
    @property
    def edges(self) -> tuple[EdgeLike, ...]: ...


@dataclass(frozen=True)
class StatePlan:
    """The skill chosen for one non-terminal state.

    Attributes:
        state: the reward-machine state.
        sigma_p: label of the highest-valued edge: what to achieve.
        sigma_c: disjunction of the labels of the possible edges from which
            no reward can be reached: what to avoid.
        skill: ``sigma_P & !hat(sigma_C)`` as a compact DNF (so in negation
            normal form).
        value: the state's value: ``Q`` of its best edge.
        best_edge: index (into the machine's edges) of the edge ``sigma_p``
            labels, or -1 when no edge is possible.
        achievable: whether a path of possible edges leads from this state
            to an edge that pays (decided on the graph, whatever the values).
    """

    state: int
    sigma_p: BoolExpr
    sigma_c: BoolExpr
    skill: BoolExpr
    value: float
    best_edge: int
    achievable: bool


@dataclass(frozen=True)
class Plan:
    """The outcome of planning over a reward machine.

    Attributes:
        gamma: discount factor used.
        tolerance: value iteration stopped once no value moved by more than
            this fraction of itself.
        constraints: propositions whose constraint primitives skills use.
        alphabet: the label sets assumed possible, or ``None`` for all of them.
        edge_values: ``Q(u, sigma)`` per edge, in the machine's edge order;
            ``None`` for edges out of terminal states or removed by the alphabet.
        state_plans: per state, its :class:`StatePlan`, or ``None`` when terminal.
        iterations: value-iteration sweeps until convergence.
    """

    gamma: float
    tolerance: float
    constraints: tuple[str, ...]
    alphabet: tuple[frozenset[str], ...] | None
    edge_values: tuple[float | None, ...]
    state_plans: tuple[StatePlan | None, ...]
    iterations: int

    def unachievable_states(self) -> tuple[int, ...]:
        """Non-terminal states from which no reward can be reached."""
        return tuple(p.state for p in self.state_plans if p is not None and not p.achievable)


def _possible(edge: EdgeLike, letters: Sequence[frozenset[str]] | None, alphabet: Alphabet) -> bool:
    """Whether some letter that can occur takes ``edge`` (any letter at all without ``letters``).

    An edge that keeps its letters as a BDD (a translated machine's,
    :attr:`smc.machines.reward.RMEdge.letters`) is decided on them, so
    planning makes no label it does not choose.
    """
    kept = getattr(edge, "letters", None)
    if kept is not None:
        own, guard = kept
        if letters is None:
            return bool(guard != own.false)
        return any(own.holds(guard, letter) for letter in letters)
    label = edge.label
    if letters is None:
        return label.op != "false" and alphabet.from_expr(label) != alphabet.false
    return any(evaluate(label, letter) for letter in letters)


_PRIMITIVE_PREFIX = "\x00@"  # cannot occur in a proposition name read from a task


def _skill_alphabet(propositions: Sequence[str], constraints: Sequence[str]) -> Alphabet:
    """The alphabet :func:`_compact_skill` writes skills over: the propositions, then a primitive per constraint.

    One per plan: a machine of a thousand states made a thousand BDD
    managers, most of planning's time.
    """
    return Alphabet([*propositions, *(_PRIMITIVE_PREFIX + c for c in constraints)])


def _compact_skill(expr: BoolExpr, alphabet: Alphabet) -> BoolExpr:
    """``expr`` as an irredundant DNF (negation normal form), constraint primitives included.

    ``sigma_P & !hat(sigma_C)`` written out literally repeats what ``sigma_P``
    already implies (``office & coffee & (!office | coffee)``); the BDD round
    trip gives the compact equivalent (``office & coffee``), with literals in
    proposition order and constraint primitives last. ``alphabet`` is
    :func:`_skill_alphabet`'s.
    """

    def encode(node: BoolExpr) -> BoolExpr:
        if node.op == "var":
            return bx.var(_PRIMITIVE_PREFIX + node.name) if node.is_constraint else node  # type: ignore[operator]
        return bx.BoolExpr(node.op, tuple(encode(a) for a in node.args)) if node.args else node

    def decode(node: BoolExpr) -> BoolExpr:
        if node.op == "var" and node.name.startswith(_PRIMITIVE_PREFIX):  # type: ignore[union-attr]
            return bx.constraint(node.name[len(_PRIMITIVE_PREFIX):])  # type: ignore[index]
        if node.op == "!":
            return neg(decode(node.args[0]))
        if node.op == "&":
            return conj(*(decode(a) for a in node.args))
        if node.op == "|":
            return disj(*(decode(a) for a in node.args))
        return node

    return decode(alphabet.to_expr(alphabet.from_expr(encode(expr))))


def _occurring(alphabet: Alphabet, letters: Sequence[frozenset[str]] | None) -> Function:
    """The letters that can occur: all of them without an alphabet."""
    if letters is None:
        return alphabet.true
    names = alphabet.propositions
    return alphabet.disjunction(
        alphabet.conjunction(alphabet.proposition(p) if p in letter else ~alphabet.proposition(p) for p in names)
        for letter in letters
    )


def constraint_avoidance(
    sigma_c: BoolExpr,
    propositions: Sequence[str],
    constraints: Sequence[str],
    letters: Sequence[frozenset[str]] | None = None,
) -> BoolExpr:
    """``hat(sigma_C)``: the constraint primitives a stage that crossed a ``sigma_C`` state has set.

    A disjunction, over the letters satisfying ``sigma_c`` (that can occur),
    of the conjunction of ``@p`` for the constraints ``p`` true in the
    letter; letters with no constraint true contribute nothing (see
    :func:`unavoidable`). False when nothing can be seen.
    """
    if not constraints or sigma_c.op == "false":
        return B_FALSE
    alphabet = Alphabet(propositions)
    failing = alphabet.from_expr(sigma_c) & _occurring(alphabet, letters)
    hidden = [alphabet.variables[i] for i, p in enumerate(propositions) if p not in constraints]
    patterns = alphabet.manager.exist(hidden, failing) if hidden else failing  # over the constraints only
    seen = patterns & alphabet.disjunction(alphabet.proposition(c) for c in constraints)
    cubes = _cubes(alphabet.to_expr(seen))
    # A cube's negative literals only narrow which constraints never held;
    # any stage in which the cube's positive ones all held may have crossed it.
    return disj(*(conj(*(constraint(lit.name) for lit in cube if lit.op == "var")) for cube in cubes))  # type: ignore[arg-type]


def unavoidable(
    sigma_c: BoolExpr,
    propositions: Sequence[str],
    constraints: Sequence[str],
    letters: Sequence[frozenset[str]] | None = None,
) -> BoolExpr:
    """The ``sigma_C`` letters (that can occur) with no constraint true: failures no skill can steer around.

    The skill only avoids what its constraint primitives see; a stage may
    pass through these states and fail. False when there are none.
    """
    if sigma_c.op == "false":
        return B_FALSE
    alphabet = Alphabet(propositions)
    # Only letters that occur with every constraint false matter: the rest is don't-care.
    care = _occurring(alphabet, letters) & alphabet.conjunction(~alphabet.proposition(c) for c in constraints)
    return alphabet.to_expr_where(alphabet.from_expr(sigma_c) & care, care)


def _cubes(expr: BoolExpr) -> list[tuple[BoolExpr, ...]]:
    """The cubes of a DNF, each as its literals (plain names or negated names)."""
    if expr.op == "false":
        return []
    terms = expr.args if expr.op == "|" else (expr,)
    return [term.args if term.op == "&" else (term,) for term in terms]


def _rewarding(machine: PlannableMachine, outgoing: dict[int, list[int]]) -> dict[int, int]:
    """Per state from which a paying edge can be reached, the fewest edges to one (1: it has one).

    A breadth-first search backwards from the possible edges that pay, over
    possible edges only (``outgoing``): no value is involved, so the answer
    is the same for every ``gamma``.
    """
    edges = machine.edges
    into: dict[int, list[int]] = {}
    depth: dict[int, int] = {}
    for u, indices in outgoing.items():
        for i in indices:
            into.setdefault(edges[i].target, []).append(u)
            if edges[i].reward > 0:
                depth[u] = 1
    frontier = list(depth)
    while frontier:
        reached = []
        for v in frontier:
            for u in into.get(v, ()):
                if u not in depth:
                    depth[u] = depth[v] + 1
                    reached.append(u)
        frontier = reached
    return depth


def check_depth(gamma: float, depth: int, reward: float = 1.0) -> None:
    """Refuse a ``gamma`` whose values over ``depth`` stages underflow.

    A reward ``depth`` stages away is worth ``reward * gamma ** (depth - 1)``
    from the state that must head for it, and ``gamma`` times that from the
    same state staying put; below :data:`SMALLEST_VALUE` the two can no
    longer be told apart (the coffee task's first skill would stop wanting
    the coffee it needs), so the plan would be arbitrary.

    Raises:
        InputError: naming the depth and the smallest ``gamma`` that works.
    """
    if depth <= 0 or reward <= 0:
        return
    floor = math.exp((math.log(SMALLEST_VALUE) - math.log(reward)) / depth)
    if gamma < floor:
        raise InputError(
            f"gamma {gamma:g} is too small for this machine: a reward is {depth} stages away and "
            f"gamma**{depth} underflows below {SMALLEST_VALUE:.3g}, so the plan could not tell edges apart; "
            f"use a gamma of at least {floor * 1.001:.3g}"
        )


def _moved(old: float, new: float, tolerance: float) -> bool:
    """Whether value iteration moved a value by more than ``tolerance`` of itself (a value 0 stays settled)."""
    return abs(new - old) > tolerance * abs(new)


def plan_machine(
    machine: PlannableMachine,
    *,
    gamma: float = DEFAULT_GAMMA,
    constraints: Iterable[str] = (),
    alphabet: Iterable[Iterable[str]] | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> Plan:
    """Value-iterate over ``machine`` and choose a skill per non-terminal state.

    Which states are achievable, and which edges ``sigma_C`` avoids, is
    graph reachability over the possible edges (module docstring); values
    choose the best of the edges that still lead to a reward. Ties between
    equally valued edges (within ``tolerance`` of their value) are broken
    by the machine's edge order (the first edge wins; the compiler numbers
    edges deterministically), so the same machine always gets the same plan.

    Raises:
        InputError: ``gamma`` outside (0, 1), or so small that the values of
            the machine's farthest reward underflow (:func:`check_depth`); a
            constraint that is not a proposition of the machine.
        UnachievableTaskError: with an alphabet, when the initial state can no
            longer reach a reward; the message names the blocked state.
    """
    gamma = check_gamma(gamma)
    chosen = tuple(constraints)
    unknown = [c for c in chosen if c not in machine.propositions]
    if unknown:
        raise InputError(
            f"unknown constraint {unknown[0]!r}: not a proposition of the task "
            f"(propositions: {', '.join(machine.propositions) or 'none'})"
        )
    # Letters are projected onto the machine's propositions: no label reads the others.
    known = frozenset(machine.propositions)
    letters = None if alphabet is None else tuple(sorted({frozenset(s) & known for s in alphabet}, key=sorted))
    edges = machine.edges
    names = Alphabet(machine.propositions)
    live = [
        i for i, e in enumerate(edges)
        if e.source not in machine.terminal_states and _possible(e, letters, names)
    ]
    outgoing: dict[int, list[int]] = {}
    for i in live:
        outgoing.setdefault(edges[i].source, []).append(i)
    rewarding = _rewarding(machine, outgoing)
    if rewarding:
        check_depth(gamma, max(rewarding.values()), min(edges[i].reward for i in live if edges[i].reward > 0))

    values = [0.0] * machine.states
    # Nearest the rewards first: a state's successors toward them are then already
    # updated, and a chain of stages settles in two sweeps instead of one per stage.
    order = sorted(outgoing.items(), key=lambda item: rewarding.get(item[0], len(rewarding) + 1))
    iterations = 0
    moving = True
    while moving:
        iterations += 1
        moving = False
        for u, indices in order:
            best = max(edges[i].reward + gamma * values[edges[i].target] for i in indices)
            moving = moving or _moved(values[u], best, tolerance)
            values[u] = best

    edge_values: list[float | None] = [None] * len(edges)
    for i in live:
        edge_values[i] = edges[i].reward + gamma * values[edges[i].target]

    state_plans: list[StatePlan | None] = [None] * machine.states
    skills = _skill_alphabet(machine.propositions, chosen)
    for u in range(machine.states):
        if u in machine.terminal_states:
            continue
        indices = outgoing.get(u, [])
        if not indices:
            # Every edge was impossible under the alphabet: nothing to aim for.
            state_plans[u] = StatePlan(u, B_FALSE, B_FALSE, B_FALSE, 0.0, -1, False)
            continue
        # An edge leads somewhere when it pays or enters a state a reward can be reached from.
        leading = {i for i in indices if edges[i].reward > 0 or edges[i].target in rewarding}
        candidates = [i for i in indices if i in leading] or indices
        best_index = candidates[0]
        for i in candidates[1:]:
            q, top = edge_values[i] or 0.0, edge_values[best_index] or 0.0  # live edges all have values
            if q > top + tolerance * abs(top):
                best_index = i
        sigma_p = edges[best_index].label
        sigma_c = disj(*(edges[i].label for i in indices if i not in leading))
        avoided = constraint_avoidance(sigma_c, machine.propositions, chosen, letters)
        skill = _compact_skill(conj(sigma_p, neg(avoided)), skills)
        state_plans[u] = StatePlan(
            u, sigma_p, sigma_c, skill, edge_values[best_index] or 0.0, best_index, u in rewarding
        )

    initial_plan = state_plans[machine.initial]
    if letters is not None and initial_plan is not None and not initial_plan.achievable:
        raise UnachievableTaskError(
            f"task cannot be achieved with the given alphabet: state {machine.initial} "
            "(the initial state) has no possible path to acceptance"
        )
    return Plan(
        gamma=gamma,
        tolerance=tolerance,
        constraints=chosen,
        alphabet=letters,
        edge_values=tuple(edge_values),
        state_plans=tuple(state_plans),
        iterations=iterations,
    )
