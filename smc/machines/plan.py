"""Planning over a reward machine: the first half of the thesis' Algorithm 10.

Value iteration on the (tiny) reward machine gives ``Q(u, sigma)`` for every
non-terminal state ``u`` and outgoing edge label ``sigma``. From those values
each state gets its skill: ``sigma_P`` (the label of the best edge: what to
achieve), ``sigma_C`` (the labels of worthless edges: what to avoid), and the
skill expression ``sigma_P & !hat(sigma_C)`` in negation normal form, where
``hat`` turns every constraint proposition into its constraint primitive
``@p`` (see :mod:`smc.logic.boolexpr`).

Alphabet-aware planning (beyond the paper): when the label sets that can
actually occur are known, edges no occurring set satisfies are dropped before
value iteration, so ``sigma_P`` is never an impossible combination such as
``coffee & office`` in the office world.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Protocol

from smc.automata.bdd import Alphabet
from smc.discount import DEFAULT_GAMMA, check_gamma
from smc.errors import InputError, UnachievableTaskError
from smc.logic import boolexpr as bx
from smc.logic.boolexpr import B_FALSE, BoolExpr, conj, disj, evaluate, neg, replace_constraints

__all__ = [
    "EdgeLike",
    "PlannableMachine",
    "StatePlan",
    "Plan",
    "plan_machine",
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
    letters = None if alphabet is None else tuple(sorted({frozenset(s) for s in alphabet}, key=sorted))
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
        skill = _compact_skill(
            conj(sigma_p, neg(replace_constraints(sigma_c, chosen))), machine.propositions, chosen
        )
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
