"""LTL on finite traces to a minimal DFA: compositional where it pays, progression elsewhere.

The construction (see also ``man smc-compile``):

1. The task is simplified and put in negation normal form, so every temporal
   operator appears positively and has an unfolding law.
2. A conjunction or disjunction of temporal formulas is built from the
   minimal automata of its operands, combined pairwise and minimised after
   every product (:meth:`_Compiler._fold`), operands that share
   propositions first: intermediate results then stay as small as the
   operands need together, which exploring the whole conjunction at once
   does not achieve (``G F a & G F b & ...`` has two states, its
   progression ``2**n``). A product is built from the two automata's edges
   (:mod:`smc.automata.product`): every pair tried where most meet, and
   otherwise the pairs that meet found by one BDD conjunction per pair of
   states, inside CUDD. Operands that are temporal operators over
   propositional formulas are explored together instead, those under one
   operator that distributes over the junction gathered under it (``G a &
   G b`` is ``G (a & b)``, :func:`_gathered`); four or more that each keep a
   goal pending (``F a`` under ``&``) are folded, in runs of up to four
   neighbours that share propositions, each run explored together
   (:func:`_runs`). The task's own junction, where its operands fall into
   groups over disjoint propositions whose explicit product would have
   :data:`FACTORED_EDGES` edges or more, is kept factored
   (:mod:`smc.automata.factored`): its minimal automaton's states are
   counted from the groups' automata; numbering them, running traces and
   making edges is done from tuples of the groups' states when the
   automaton is first read (:class:`~smc.automata.factored.FactoredEdges`).
3. Any other formula is translated by progression over BDDs
   (:mod:`smc.automata.progression`): states are BDDs over obligations,
   reading a letter substitutes their unfoldings, and the successors and
   their letters are read off below the proposition levels. States equal on
   every trace the obligations' formulas allow are merged on the way,
   using implications proved between those formulas
   (:mod:`smc.automata.implication`).
4. Each automaton is minimised (Hopcroft's algorithm over symbolic letter
   sets) and the result numbered canonically (:mod:`smc.automata.minimize`).
   Its labels are written when first read (:class:`~smc.automata.dfa.EdgeSource`).

The cost therefore follows the sizes of the minimal automata of the task and
of its conjuncts, not the closure of its subformulas.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import TypeVar

from smc.automata.bdd import Alphabet, Function
from smc.automata.dfa import DFA, collector_paused
from smc.automata.factored import FactoredEdges, FactoredProduct, factored
from smc.automata.minimize import SymbolicMachine, canonical, refine, to_dfa
from smc.automata.product import product
from smc.automata.progression import EDGES_PER_STATE, Progression, explore
from smc.errors import UnachievableTaskError
from smc.limits import MAX_STATES_LIMIT, check_range
from smc.logic import formula as fm
from smc.logic.formula import Formula, is_propositional, propositions
from smc.logic.recursion import deep_recursion
from smc.logic.transform import nnf, simplify

__all__ = ["translate", "check_task", "first_step_warning", "DEFAULT_MAX_STATES", "EDGES_PER_STATE"]

_Item = TypeVar("_Item")

#: Default bound on the states explored while translating. The paper's tasks
#: need fewer than 20; ``F p1 & ... & F p10`` needs 1024.
DEFAULT_MAX_STATES = 10_000


class _Compiler:
    """Minimal automata for the subformulas of one task, sharing one BDD manager."""

    def __init__(self, progression: Progression, max_states: int) -> None:
        self.progression = progression
        self.max_states = max_states

    def machine(self, f: Formula) -> SymbolicMachine:
        """The minimal automaton of ``f`` (in negation normal form), all states reachable."""
        machine = self.task(f, factoring=False)
        assert isinstance(machine, SymbolicMachine)  # only a factoring junction keeps a product factored
        return machine

    def task(self, f: Formula, *, factoring: bool = True) -> SymbolicMachine | FactoredProduct:
        """The minimal automaton of ``f``, kept factored if ``factoring`` and its edges would be too many (:meth:`_fold`)."""
        if f.op in ("&", "|"):
            conjunction = f.op == "&"
            is_flat = [_flat(a) for a in f.args]
            flat = [a for a, yes in zip(f.args, is_flat, strict=True) if yes]
            multiplying = [a for a in flat if _multiplies(a, conjunction)]
            runs = _runs(conjunction, multiplying) if len(multiplying) >= _SEPARATELY else []
            if len(runs) < 2:  # a single run is explored with the other flat operands
                runs = multiplying = []
            together = [a for a in flat if a not in multiplying]
            operands = [a for a, yes in zip(f.args, is_flat, strict=True) if not yes] + runs
            if not operands:  # explored together: their product is already as small as it gets
                return self._explore(self.progression.strong_next(_gathered(conjunction, together)))
            if together:
                operands.append(_gathered(conjunction, together))
            return self._fold(conjunction, operands, factoring)
        return self._explore(self.progression.strong_next(f))

    def _explore(self, initial: Function) -> SymbolicMachine:
        return refine(explore(self.progression, initial, self.max_states), explored=True)

    def _fold(self, conjunction: bool, operands: list[Formula], factoring: bool) -> SymbolicMachine | FactoredProduct:
        """The conjunction (or disjunction) of the operands, built from their minimal automata.

        Each operand is translated on its own, smallest formula first, and
        products are minimised as they are made, so a product never grows
        beyond what its operands need together (``G F a & G F b & ...`` stays
        at two states, where exploring the conjunction at once meets
        ``2**n``). Operands that share propositions are combined first
        (:func:`_components`): they constrain each other, and their product
        may be far smaller than either would be times the independent rest
        (``G (a -> X b) & G (b -> X a)`` forbids ``a`` and ``b`` outright on
        finite traces). Products are formed like the runs of a merge sort:
        a new automaton is merged with the one before it while that one is no
        larger, so equal operands combine as a balanced tree (each large
        product is made once, ``F p1 & ... & F pn`` costs about one
        exploration of the result) and neighbours combine first (``G (p1 ->
        F p2) & G (p2 -> F p3) & ...`` stays linear). A product that absorbs
        everything (empty for ``&``, every trace for ``|``) ends the work
        before the larger operands are translated at all; to find one early,
        what is on the stack is combined before an operand larger than all of
        it is translated.

        Components over disjoint propositions whose explicit product would
        have :data:`FACTORED_EDGES` edges or more (counted as the product
        of their edge counts) are, if ``factoring``, kept as a factored
        product (:mod:`smc.automata.factored`): its states are counted
        exactly, and it is numbered and run from the groups' automata when
        read, each state's edges made when something reads them.
        """
        parts: list[SymbolicMachine] = []
        for component in _components(operands):
            part = self._fold_runs(conjunction, component, lambda f: f.size, self.machine)
            if _decides(part, conjunction):
                return part
            if not _decides(part, not conjunction):  # the unit: nothing to multiply
                parts.append(part)
        if factoring and len(parts) > 1 and math.prod(_edges(m) for m in parts) >= FACTORED_EDGES:
            kept = factored(parts, conjunction, self.max_states)
            if kept is not None:
                return kept
        return self._fold_runs(conjunction, parts, lambda m: m.states, lambda m: m)

    def _fold_runs(
        self,
        conjunction: bool,
        items: Sequence[_Item],
        size: Callable[[_Item], int],
        build: Callable[[_Item], SymbolicMachine],
    ) -> SymbolicMachine:
        """The merge-sort fold of :meth:`_fold` over ``items``, built in order of ``size``."""
        stack: list[SymbolicMachine] = []
        stacked = 0  # the size of what the stack holds
        for item in sorted(items, key=size):
            if len(stack) > 1 and size(item) > stacked:
                merged = self._collapse(conjunction, stack)
                if _decides(merged, conjunction):
                    return merged
                stack = [merged]
            part = build(item)
            stacked += size(item)
            if _decides(part, conjunction):
                return part
            if _decides(part, not conjunction):  # the unit: true in a conjunction, false in a disjunction
                continue
            stack.append(part)
            while len(stack) > 1 and stack[-2].states <= stack[-1].states:
                merged = self._product(conjunction, stack.pop(-2), stack.pop())
                if _decides(merged, conjunction):
                    return merged
                stack.append(merged)
        if not stack:  # every operand was the unit
            return self._explore(self.progression.strong_next(fm.TRUE if conjunction else fm.FALSE))
        return self._collapse(conjunction, stack)

    def _collapse(self, conjunction: bool, stack: list[SymbolicMachine]) -> SymbolicMachine:
        """The product of everything on ``stack``, smallest last first (stops at an absorbing one)."""
        stack = list(stack)
        while len(stack) > 1:
            merged = self._product(conjunction, stack.pop(-2), stack.pop())
            if _decides(merged, conjunction):
                return merged
            stack.append(merged)
        return stack[0]

    def _product(self, conjunction: bool, left: SymbolicMachine, right: SymbolicMachine) -> SymbolicMachine:
        return refine(product(left, right, conjunction, self.max_states), explored=True)


#: Explicit products of disjoint components are built up to this many edges
#: (the product of theirs); from it on the task's own junction stays
#: factored (:meth:`_Compiler._fold`). Below it an explicit product takes a
#: few milliseconds, about what counting the factored one costs; above it
#: counting is far cheaper (``G p1 & F p2 & ... & F p12``, 885,735 such
#: edges: 6 ms against 340 ms), and it is run without its edges.
FACTORED_EDGES = 20_000


def _edges(machine: SymbolicMachine) -> int:
    return sum(len(moves) for moves in machine.moves)


def _components(operands: list[Formula]) -> list[list[Formula]]:
    """The operands grouped by shared propositions (connected components), in order of first operand."""
    parent: dict[str, str] = {}

    def root(name: str) -> str:
        while parent.setdefault(name, name) != name:
            parent[name] = parent[parent[name]]
            name = parent[name]
        return name

    names = [propositions(f) for f in operands]
    for group in names:
        for name in group[1:]:
            parent[root(name)] = root(group[0])
    components: dict[str | None, list[Formula]] = {}
    for f, group in zip(operands, names, strict=True):
        components.setdefault(root(group[0]) if group else None, []).append(f)
    return list(components.values())


#: Flat operands that each double the states (:func:`_multiplies`) are folded
#: from this many on (one by one, or in runs where neighbours share
#: propositions): a product paired from edges is cheaper than exploring
#: ``2**n`` states together, and below it the fixed cost of one translation
#: per operand is not.
_SEPARATELY = 4


#: Multiplying flat operands that share propositions are folded in runs of
#: at most this many, each run explored together (:func:`_runs`).
_RUN = 4


def _runs(conjunction: bool, operands: list[Formula]) -> list[Formula]:
    """The operands in runs of up to :data:`_RUN` neighbours that share a proposition, each run one junction.

    Operands that constrain each other often keep their product as small
    as each of them (``(p1 M p2) & (p2 M p3) & ...`` has four states
    throughout), and then the fold's cost is the fixed one of each
    translation, product and minimisation: exploring four such operands
    together costs about what two of them and one product do. Operands
    over different propositions are left alone: their product does grow
    (``F p1 & F p2 & F p3`` has eight states), and pairing edges builds
    it more cheaply than exploring it. A chain of neighbours is cut into
    runs as equal as can be, the shorter ones first: the fold takes the
    smallest first, so the runs are then combined in the chain's order,
    neighbours with neighbours (the shorter ones last would combine the
    chain's end with its start, whose product is far larger).
    """
    junction = fm.And if conjunction else fm.Or
    chains: list[list[Formula]] = []
    previous: frozenset[str] = frozenset()
    for f in operands:
        names = frozenset(propositions(f))
        if chains and not names.isdisjoint(previous):
            chains[-1].append(f)
        else:
            chains.append([f])
        previous = names
    runs: list[Formula] = []
    for chain in chains:
        count = -(-len(chain) // _RUN)
        shorter, longer = divmod(len(chain), count)
        start = 0
        for i in range(count):
            end = start + shorter + (i >= count - longer)
            runs.append(chain[start] if end - start == 1 else junction(*chain[start:end]))
            start = end
    return runs


def _multiplies(f: Formula, conjunction: bool) -> bool:
    """Whether a flat operand keeps a bit of state that the others do not share.

    In a conjunction a goal still pending (``F a``, ``a U b``, ``a M b``) is
    remembered until met, so ``n`` of them need ``2**n`` states; in a
    disjunction an invariant not yet broken (``G a``, ``a R b``, ``a W b``)
    is. Such formulas are never merged by exploring them together.
    """
    return f.op in (("F", "U", "M") if conjunction else ("G", "R", "W"))


def _flat(f: Formula) -> bool:
    """Whether ``f`` is propositional, or temporal operators applied to propositional formulas only.

    Such formulas have one state besides the sinks (``F a``, ``a U b``,
    ``G (a -> b)``) or a chain of them (``X X a``): a product of them
    meets no state that a minimised intermediate product would have
    merged, so they are explored together rather than folded one by one.
    """
    if is_propositional(f):
        return True
    if f.op in ("X", "WX"):
        return _flat(f.args[0])
    return f.op not in ("&", "|") and all(is_propositional(a) for a in f.args)


#: Per junction (``&``: True), the unary operators that distribute over it.
_DISTRIBUTING = {True: ("G", "X", "WX"), False: ("F", "X", "WX")}


def _gathered(conjunction: bool, operands: Sequence[Formula]) -> Formula:
    """The junction of ``operands``, those under one operator that distributes over it gathered under one.

    ``G a & G b = G (a & b)``, ``X a & X b = X (a & b)`` and ``WX a & WX b =
    WX (a & b)`` hold on finite traces as on infinite ones, as do ``F a | F
    b = F (a | b)`` and ``X``, ``WX`` over ``|``; the bodies are gathered
    the same way (``X X a & X X b = X X (a & b)``). Explored together, ``G
    p1 & ... & G pn`` then needs one obligation instead of ``n``, with the
    same states. Only for operands explored together: gathering operands
    that are folded one by one would turn cheap products into one large
    exploration.
    """
    op, junction = ("&", fm.And) if conjunction else ("|", fm.Or)
    bodies: dict[str, list[Formula]] = {}
    order: list[Formula | str] = []
    for f in operands:
        if f.op in _DISTRIBUTING[conjunction]:
            if f.op not in bodies:
                bodies[f.op] = []
                order.append(f.op)
            body = f.args[0]
            bodies[f.op].extend(body.args if body.op == op else (body,))
        else:
            order.append(f)
    if len(order) == len(operands):  # no operator twice: nothing to gather
        return junction(*operands)
    return junction(*(
        item if isinstance(item, Formula) else Formula(item, (_gathered(conjunction, bodies[item]),))
        for item in order
    ))


def _decides(machine: SymbolicMachine, conjunction: bool) -> bool:
    """Whether ``machine`` accepts nothing (``conjunction``) or every non-empty trace (otherwise)."""
    initial = machine.initial
    if conjunction:
        return machine.is_sink(initial)
    moves = machine.moves[initial]
    if len(moves) != 1:
        return False
    ((target, _), guard), = moves.items()
    return guard == machine.alphabet.true and machine.is_accepting_sink(target)
@deep_recursion
@collector_paused
def translate(formula: Formula, *, max_states: int = DEFAULT_MAX_STATES, canonical_numbering: bool = True) -> DFA:
    """The minimal complete DFA of ``formula`` over non-empty finite traces.

    Args:
        formula: the task (any LTL formula; read with finite-trace semantics).
        max_states: stop with :class:`~smc.errors.LimitError` once one
            exploration (of the task, or of one product of its conjuncts'
            or disjuncts' automata) has met more states than this, or more
            than :data:`EDGES_PER_STATE` times as many edges. States are
            counted before minimisation, which rarely merges more than a few.
        canonical_numbering: number the states canonically (see
            :mod:`smc.automata.minimize`). ``False`` leaves a product kept
            factored numbered in the order its states were counted (the
            initial state first, the rejecting sink last), so that running
            traces through it needs none of its edges, where a canonical
            numbering may need millions
            (:class:`~smc.automata.factored.FactoredEdges`); every other
            automaton is numbered canonically either way.

    Returns:
        A :class:`DFA` over ``propositions(formula)`` that accepts exactly the
        traces satisfying ``formula``, numbered canonically if ``canonical_numbering``.

    Example:
        >>> from smc.logic import parse_formula
        >>> dfa = translate(parse_formula("F (coffee & X F office) & G !decoration"))
        >>> dfa.states, sorted(dfa.accepting), dfa.rejecting_sink
        (4, [2], 3)
    """
    check_range("the state limit", max_states, 1, MAX_STATES_LIMIT)
    alphabet = Alphabet(propositions(formula))
    task = nnf(simplify(formula))
    compiler = _Compiler(Progression(alphabet, task), max_states)
    machine = compiler.task(task)
    if isinstance(machine, FactoredProduct):
        product = machine

        @functools.cache
        @collector_paused
        def build() -> DFA:
            edges = FactoredEdges(product, max_states, canonical=canonical_numbering)
            return DFA(alphabet.propositions, 0, edges.accepting, product.states, edges, formula)

        return DFA.pending(alphabet.propositions, product.states, build, formula)
    return to_dfa(canonical(machine), formula)


def check_task(dfa: DFA, *, file: str | None = None) -> tuple[str, ...]:
    """Refuse a task that can never be achieved; return warnings about suspicious ones.

    Raises:
        UnachievableTaskError: no trace satisfies the task.

    Returns:
        Human-readable warnings, e.g. when every first step already achieves it.
    """
    if dfa.is_empty:
        raise UnachievableTaskError(
            "the task can never be achieved: no finite trace satisfies it",
            file=file,
            hint="check for contradictory conjuncts, such as F p & G !p",
        )
    ends = [(target in dfa.accepting, target == dfa.rejecting_sink) for target in dfa.targets(dfa.initial)]
    warning = first_step_warning(ends)
    return () if warning is None else (warning,)


def first_step_warning(ends: list[tuple[bool, bool]]) -> str | None:
    """What to say when the first step decides a task; ``None`` when it does not.

    Args:
        ends: per edge leaving the initial state, whether its target accepts
            (the task is achieved there) and whether it is a failure sink.

    A task achieved by every first step is trivial; one where every first
    step either achieves it or fails it is a pure safety condition (``G !p``
    on finite traces holds for a one-step trace that avoids ``p``), so an
    episode succeeds after one step, which is rarely what was meant.
    """
    if all(accepts for accepts, _ in ends):
        return "the task is achieved by any first step, whatever the agent does"
    if all(accepts or fails for accepts, fails in ends) and any(accepts for accepts, _ in ends):
        return (
            "the task is decided by the first step: any first step that does not fail achieves it "
            "(a safety condition such as G !p holds as soon as one step avoids p); "
            "give it a goal, e.g. F goal & G !p"
        )
    return None
