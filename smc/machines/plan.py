"""Planning over a reward machine: the first half of the thesis' Algorithm 10.

Value iteration on the (tiny) reward machine gives ``Q(u, sigma)`` for every
non-terminal state ``u`` and outgoing edge label ``sigma``. From those values
each state gets its skill: ``sigma_P`` (the label of the best edge: what to
achieve), ``sigma_C`` (the labels of worthless edges: what to avoid), and the
skill expression ``sigma_P & !hat(sigma_C)`` in negation normal form.

``hat(sigma_C)`` (:func:`constraint_avoidance`) says, with constraint
primitives ``@p`` ("``p`` changed during this stage"), which stages may have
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
"""

from __future__ import annotations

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
    "DEFAULT_TOLERANCE",
]

#: Value iteration stops when no value moves by more than this.
DEFAULT_TOLERANCE = 1e-12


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
        sigma_c: disjunction of the labels of zero-valued edges: what to avoid.
        skill: ``sigma_P & !hat(sigma_C)`` as a compact DNF (so in negation
            normal form).
        value: the state's value ``max_sigma Q(u, sigma)``.
        best_edge: index (into the machine's edges) of the edge ``sigma_p``
            labels, or -1 when no edge is possible.
    """

    state: int
    sigma_p: BoolExpr
    sigma_c: BoolExpr
    skill: BoolExpr
    value: float
    best_edge: int

    @property
    def achievable(self) -> bool:
        """Whether anything rewarding can still be reached from this state."""
        return self.value > 0.0


@dataclass(frozen=True)
class Plan:
    """The outcome of planning over a reward machine.

    Attributes:
        gamma: discount factor used.
        tolerance: value-iteration stopping threshold.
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


def _possible(label: BoolExpr, alphabet: Sequence[frozenset[str]] | None) -> bool:
    return alphabet is None or any(evaluate(label, letter) for letter in alphabet)


_PRIMITIVE_PREFIX = "\x00@"  # cannot occur in a proposition name read from a task


def _compact_skill(expr: BoolExpr, propositions: Sequence[str], constraints: Sequence[str]) -> BoolExpr:
    """``expr`` as an irredundant DNF (negation normal form), constraint primitives included.

    ``sigma_P & !hat(sigma_C)`` written out literally repeats what ``sigma_P``
    already implies (``office & coffee & (!office | coffee)``); the BDD round
    trip gives the compact equivalent (``office & coffee``), with literals in
    proposition order and constraint primitives last.
    """
    alphabet = Alphabet([*propositions, *(_PRIMITIVE_PREFIX + c for c in constraints)])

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
    # A cube's negative literals only narrow which constraints stayed unchanged;
    # any stage that changed the cube's positive ones may have crossed it.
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


def plan_machine(
    machine: PlannableMachine,
    *,
    gamma: float = DEFAULT_GAMMA,
    constraints: Iterable[str] = (),
    alphabet: Iterable[Iterable[str]] | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> Plan:
    """Value-iterate over ``machine`` and choose a skill per non-terminal state.

    Ties between equally valued edges are broken by the machine's edge order
    (the first edge wins; the compiler numbers edges deterministically), so the
    same machine always gets the same plan. Values within ``tolerance`` of zero
    count as zero.

    Raises:
        InputError: ``gamma`` outside (0, 1), or a constraint that is not a
            proposition of the machine.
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
    live = [
        i for i, e in enumerate(edges)
        if e.source not in machine.terminal_states and _possible(e.label, letters)
    ]
    outgoing: dict[int, list[int]] = {}
    for i in live:
        outgoing.setdefault(edges[i].source, []).append(i)

    values = [0.0] * machine.states
    iterations = 0
    while True:
        iterations += 1
        delta = 0.0
        for u, indices in outgoing.items():
            best = max(edges[i].reward + gamma * values[edges[i].target] for i in indices)
            delta = max(delta, abs(best - values[u]))
            values[u] = best
        if delta <= tolerance:
            break

    edge_values: list[float | None] = [None] * len(edges)
    for i in live:
        edge_values[i] = edges[i].reward + gamma * values[edges[i].target]

    state_plans: list[StatePlan | None] = [None] * machine.states
    for u in range(machine.states):
        if u in machine.terminal_states:
            continue
        indices = outgoing.get(u, [])
        if not indices:
            # Every edge was impossible under the alphabet: nothing to aim for.
            state_plans[u] = StatePlan(u, B_FALSE, B_FALSE, B_FALSE, 0.0, -1)
            continue
        best_index = indices[0]
        for i in indices[1:]:
            if edge_values[i] > edge_values[best_index] + tolerance:  # type: ignore[operator]
                best_index = i
        best_value = edge_values[best_index] or 0.0
        if best_value <= tolerance:
            best_value = 0.0
        sigma_p = edges[best_index].label
        sigma_c = disj(*(edges[i].label for i in indices if (edge_values[i] or 0.0) <= tolerance))
        avoided = constraint_avoidance(sigma_c, machine.propositions, chosen, letters)
        skill = _compact_skill(conj(sigma_p, neg(avoided)), machine.propositions, chosen)
        state_plans[u] = StatePlan(u, sigma_p, sigma_c, skill, best_value, best_index)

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
