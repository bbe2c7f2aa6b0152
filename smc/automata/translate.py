"""LTL on finite traces to a minimal DFA, by symbolic progression over BDDs.

The construction (see also ``man smc-compile``):

1. The task is simplified and put in negation normal form, so every temporal
   operator appears positively and has an unfolding law:
   ``F g = g | X F g``, ``G g = g & WX G g``, ``f U g = g | (f & X(f U g))``,
   ``f R g = g & (f | WX(f R g))``, ``f W g = g | (f & WX(f W g))``,
   ``f M g = g & (f | X(f M g))``.
2. Each formula of the shape ``X g`` or ``WX g`` met while unfolding is an
   *obligation* on the rest of the trace and gets a BDD variable, ordered
   below every proposition. A state is a BDD over obligations (what the rest
   of the trace still has to satisfy); the initial state is the single
   obligation ``X task``: "the first label set starts a trace satisfying the
   task".
3. Reading a letter: substitute every obligation of the state by the
   unfolding of its body, in one vector composition. The result is a BDD
   whose top part decides propositions and whose nodes just below the
   proposition levels are the successor states; the letters leading to each
   are collected by one top-down pass (no letter is enumerated).
4. A state accepts when the trace may end there: strong obligations ``X g``
   are false at the end of a trace and weak ones ``WX g`` true. The BDD
   ``false`` is the rejecting sink; the initial state never accepts.
5. The explicit automaton is then minimised by symbolic partition refinement
   and numbered canonically (:mod:`smc.automata.minimize`).

Progression builds states that are equal as Boolean functions of
obligations, which already merges most equivalent states; minimisation
merges the rest (states that are equal only semantically, such as
``X F a & WX G !a`` and ``false``).
"""

from __future__ import annotations

import heapq
import itertools

from smc.automata.bdd import Alphabet, Function, cofactors, releases_bdds
from smc.automata.dfa import DFA
from smc.automata.minimize import Move, SymbolicMachine, canonical, refine, to_dfa
from smc.errors import LimitError, UnachievableTaskError
from smc.limits import MAX_STATES_LIMIT, check_range
from smc.logic.formula import Formula, propositions
from smc.logic.recursion import deep_recursion
from smc.logic.transform import nnf, simplify

__all__ = ["translate", "check_task", "first_step_warning", "DEFAULT_MAX_STATES", "EDGES_PER_STATE"]

#: Default bound on the states explored while translating. The paper's tasks
#: need fewer than 20; ``F p1 & ... & F p10`` needs 1024.
DEFAULT_MAX_STATES = 10_000

#: Edges allowed per allowed state. States can have exponentially many
#: successors (``F p1 & ... & F pn`` starts with ``2**n``), so the state bound
#: alone would not keep time and memory in check.
EDGES_PER_STATE = 100


class _Progression:
    """Obligation variables and the unfolding of formulas into BDDs."""

    def __init__(self, alphabet: Alphabet) -> None:
        self.alphabet = alphabet
        self.manager = alphabet.manager
        self._variable: dict[tuple[bool, Formula], str] = {}
        self._body: dict[str, Formula] = {}
        self._strong: dict[str, bool] = {}
        self._unfolded: dict[Formula, Function] = {}
        self._substitution: dict[str, Function] = {}

    def obligation(self, strong: bool, body: Formula) -> Function:
        """The BDD of ``X body`` (strong) or ``WX body`` (weak).

        Both nexts distribute over ``&`` and ``|`` and fold constants
        (``X false = false``, ``WX true = true``), so only obligations on
        temporal formulas and literals get a variable, declared on first
        use. That makes equal obligations equal BDDs more often: the initial
        state ``X (F a & F b)`` *is* the state "``a`` and ``b`` both pending".
        """
        op = body.op
        if op in ("&", "|"):
            parts = [self.obligation(strong, a) for a in body.args]
            result = parts[0]
            for part in parts[1:]:
                result = result & part if op == "&" else result | part
            return result
        if op == ("false" if strong else "true"):
            return self.manager.false if strong else self.manager.true
        key = (strong, body)
        name = self._variable.get(key)
        if name is None:
            name = f"o{len(self._variable)}"
            self.manager.declare(name)  # declared last, so below every proposition
            self._variable[key] = name
            self._body[name] = body
            self._strong[name] = strong
        return self.manager.var(name)

    def unfold(self, f: Formula) -> Function:
        """What ``f`` says about the current letter, with obligations for the rest of the trace."""
        done = self._unfolded.get(f)
        if done is not None:
            return done
        op, args = f.op, f.args
        if op == "true":
            result = self.manager.true
        elif op == "false":
            result = self.manager.false
        elif op == "ap":
            result = self.alphabet.proposition(f.name)  # type: ignore[arg-type]
        elif op == "!":  # negation normal form: only above a proposition
            result = ~self.alphabet.proposition(args[0].name)  # type: ignore[arg-type]
        elif op == "&":
            result = self.manager.true
            for a in args:
                result = result & self.unfold(a)
        elif op == "|":
            result = self.manager.false
            for a in args:
                result = result | self.unfold(a)
        elif op == "X":
            result = self.obligation(True, args[0])
        elif op == "WX":
            result = self.obligation(False, args[0])
        elif op == "F":
            result = self.unfold(args[0]) | self.obligation(True, f)
        elif op == "G":
            result = self.unfold(args[0]) & self.obligation(False, f)
        elif op == "U":
            result = self.unfold(args[1]) | (self.unfold(args[0]) & self.obligation(True, f))
        elif op == "R":
            result = self.unfold(args[1]) & (self.unfold(args[0]) | self.obligation(False, f))
        elif op == "W":
            result = self.unfold(args[1]) | (self.unfold(args[0]) & self.obligation(False, f))
        elif op == "M":
            result = self.unfold(args[1]) & (self.unfold(args[0]) | self.obligation(True, f))
        else:  # pragma: no cover - nnf leaves no other operator
            raise ValueError(f"operator {op!r} is not in negation normal form")
        self._unfolded[f] = result
        return result

    def advance(self, state: Function) -> Function:
        """The state after one more letter, as a BDD over propositions and obligations."""
        if state.var is None:  # true and false stay as they are
            return state
        substitution = {}
        for name in state.support:
            unfolded = self._substitution.get(name)
            if unfolded is None:
                unfolded = self._substitution[name] = self.unfold(self._body[name])
            substitution[name] = unfolded
        return self.manager.let(substitution, state)

    def accepts(self, state: Function) -> bool:
        """Whether a trace may end in ``state``: strong obligations fail, weak ones hold."""
        if state.var is None:
            return state == self.manager.true
        values = {name: not self._strong[name] for name in state.support}
        return self.manager.let(values, state) == self.manager.true


def _split(alphabet: Alphabet, advanced: Function) -> dict[Function, Function]:
    """Successor state -> letters leading to it, read off at the proposition boundary.

    Nodes are visited in level order, so a node's guard is complete (the
    union over every path from the root) before it is passed down.
    """
    guards = {advanced: alphabet.true}
    order = itertools.count()
    heap = [(0, next(order), advanced)]
    result: dict[Function, Function] = {}
    while heap:
        _, _, node = heapq.heappop(heap)
        guard = guards.pop(node)
        if not alphabet.is_letter_variable(node.var):
            result[node] = guard
            continue
        literal = alphabet.manager.var(node.var)
        low, high = cofactors(node)
        for child, branch in ((low, guard & ~literal), (high, guard & literal)):
            if child in guards:
                guards[child] = guards[child] | branch
            else:
                guards[child] = branch
                level = child.level if alphabet.is_letter_variable(child.var) else len(alphabet.variables)
                heapq.heappush(heap, (level, next(order), child))
    return result


@releases_bdds
@deep_recursion
def translate(formula: Formula, *, max_states: int = DEFAULT_MAX_STATES) -> DFA:
    """The minimal complete DFA of ``formula`` over non-empty finite traces.

    Args:
        formula: the task (any LTL formula; read with finite-trace semantics).
        max_states: stop with :class:`~smc.errors.LimitError` once the
            construction has met more states than this, or more than
            :data:`EDGES_PER_STATE` times as many edges. States are counted
            before minimisation, which rarely merges more than a few.

    Returns:
        A :class:`DFA` over ``propositions(formula)`` that accepts exactly the
        traces satisfying ``formula``, numbered canonically.

    Example:
        >>> from smc.logic import parse_formula
        >>> dfa = translate(parse_formula("F (coffee & X F office) & G !decoration"))
        >>> dfa.states, sorted(dfa.accepting), dfa.rejecting_sink
        (4, [2], 3)
    """
    check_range("the state limit", max_states, 1, MAX_STATES_LIMIT)
    alphabet = Alphabet(propositions(formula))
    progression = _Progression(alphabet)
    initial = progression.obligation(True, nnf(simplify(formula)))
    number = {initial: 0}
    found = [initial]
    moves: list[dict[Move, Function]] = []
    edges = 0
    for state in found:  # grows while iterating: a breadth-first search
        successors = {}
        split = _split(alphabet, progression.advance(state))
        edges += len(split)
        if edges > EDGES_PER_STATE * max_states:
            raise LimitError(
                f"more than {EDGES_PER_STATE * max_states} edges were needed while building the automaton "
                f"({EDGES_PER_STATE} per allowed state)",
                hint="raise --max-states, or split the task into smaller ones",
            )
        for successor, guard in split.items():
            target = number.get(successor)
            if target is None:
                if len(found) >= max_states:
                    raise LimitError(
                        f"more than {max_states} states were needed while building the automaton",
                        hint="raise --max-states, or split the task into smaller ones",
                    )
                target = number[successor] = len(found)
                found.append(successor)
            successors[(target, 0.0)] = guard
        moves.append(successors)
    machine = SymbolicMachine(alphabet, 0, [progression.accepts(s) for s in found], moves)
    return to_dfa(canonical(refine(machine)), formula)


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
    ends = [(edge.target in dfa.accepting, edge.target == dfa.rejecting_sink) for edge in dfa.successors(dfa.initial)]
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
