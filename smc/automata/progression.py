"""Progression of LTLf formulas over BDDs: obligations, one step of reading, exploration.

A *state* is what the rest of the trace still has to satisfy, written as a
BDD over two kinds of variable below the propositions:

- ``end``, true when the rest of the trace is empty (declared right after
  the propositions, so it is the top variable of every state);
- one *obligation* variable per formula ``g`` met under a next operator,
  true when the (non-empty) rest of the trace satisfies ``g``; a negated
  proposition ``!p`` has none of its own, it is the complement of ``p``'s.

``X g`` is ``!end & g`` and ``WX g`` is ``end | g`` over the same variable, so a
strong and a weak obligation on one formula are one variable, and ``X a &
WX b`` is the same state as ``X a & X b``. A state's value at ``end`` is a
constant: whether the trace may stop there.

Reading a letter substitutes ``end`` by false and every obligation by the
*unfolding* of its formula (what it says about the current letter, with
obligations for the rest): ``F g = g | X F g``, ``G g = g & WX G g``, ``f U g = g
| (f & X(f U g))``, ``f R g = g & (f | WX(f R g))``, ``f W g = g | (f & WX(f W
g))``, ``f M g = g & (f | X(f M g))``. The result has the propositions on top;
the nodes where they end are the successor states, and the letters leading to
each are read off the proposition levels without enumerating a letter: along
one walk over them, or from a copy of them over binary codes of the
successors where the letters are deep BDDs (:func:`_split`).

An obligation can also stand for a state of an automaton built earlier
(:meth:`Progression.embed`): its unfolding is that state's transitions, so
a product of two automata can be explored like a formula. The translator
builds products from edges instead (:mod:`smc.automata.product`), which is
tested against this.

Progression meets states that differ as BDDs but agree on every trace. Two
kinds are merged on the way, which keeps the exploration near the minimal
automaton: states equal on every assignment of obligations that some trace
can produce, where :mod:`smc.automata.implication` proves that one
obligation's formula implies another's (``p U q`` implies ``a U (p U q)``)
or that a formula is unsatisfiable (``G X a`` on finite traces). Minimisation
(:mod:`smc.automata.minimize`) merges the rest.
"""

from __future__ import annotations

from smc.automata.bdd import Alphabet, Function, cofactors
from smc.automata.implication import Implications
from smc.automata.minimize import Move, SymbolicMachine
from smc.errors import LimitError
from smc.logic.formula import And, Formula, Or, propositions, subformulas

__all__ = ["Progression", "check_size", "explore"]

_END = "end"

#: In :meth:`Progression._next_readers`: a proposition read under next operators by several nodes.
_SEVERAL = object()

#: The prefix of the code variables that number a state's successors in :func:`_split`.
_CODE = "s"

#: States of at most this many BDD nodes are composed node by node here; larger
#: ones by CUDD's vector composition, whose set-up walks every declared variable.
_COMPOSED_IN_PYTHON = 24


class Progression:
    """Obligation variables, unfoldings and one step of reading, in one BDD manager.

    Attributes:
        alphabet: the propositions and the manager.
        end: the BDD variable ``end``.
    """

    def __init__(self, alphabet: Alphabet, task: Formula | None = None) -> None:
        """``task``: the formula (in negation normal form) whose subformulas will be unfolded, if known.

        It lets :meth:`unfold` gather next operators whose propositions no
        other part of the task reads under a next operator (:meth:`_junction`).
        """
        self.alphabet = alphabet
        self._task = task
        self._readers: dict[str, object] | None = None
        self.manager = alphabet.manager
        self.manager.declare(_END)
        self.end = self.manager.var(_END)
        self._implications = Implications()
        self._variable: dict[Formula, Function] = {}
        self._body: dict[str, Formula] = {}
        self._unfolding: dict[str, Function] = {}
        self._unfolded: dict[Formula, Function] = {}
        self._related: dict[tuple[str, str], bool] = {}
        self._scopes: dict[str, frozenset[str] | None] = {}
        self._canonical: dict[Function, Function] = {}
        self._pairs: dict[frozenset[str], tuple[tuple[str, str], ...]] = {}
        self._count = 0

    # ------------------------------------------------------------ obligations

    def _fresh(self) -> tuple[str, Function]:
        name = f"t{self._count}"
        self._count += 1
        self.manager.declare(name)  # declared last: below the propositions and `end`
        return name, self.manager.var(name)

    def holds_next(self, body: Formula) -> Function:
        """The BDD over obligations of "the non-empty rest of the trace satisfies ``body``".

        Distributes over ``&`` and ``|`` and folds constants, so that an
        obligation on a conjunction is the conjunction of obligations: the
        initial state ``X (F a & F b)`` *is* the state "``a`` and ``b`` pending".
        A propositional body is one obligation however many propositions it
        has: the next letter decides it at once, so there is nothing pending
        to share (``X p1 & ... & X pn`` is one obligation, not ``n``).

        ``!p`` is the complement of ``p``'s obligation, not a variable of
        its own: where the trace goes on, its rest satisfies ``!p`` exactly
        where it does not satisfy ``p``, and where it stops, ``X`` and
        ``WX`` do not read the obligation. So ``X p -> g`` (``WX !p | g``)
        and ``g -> WX p`` read one variable. With two, the rules that tie
        one bit's next value to another's (SYNTCOMP's counters: ``X
        counter_0 -> !(counter_0 <-> X carry_0)`` and its converse under
        ``WX``) each constrain a different variable of the same bit, and
        the states grow with the bits: Single-Counter 5's had 680 BDD
        nodes on average, 13 with one variable per bit, and Single-Counter
        8 took 3.8 s instead of 0.2 s.
        """
        op = body.op
        if op in ("&", "|") and body.temporal:
            parts = [self.holds_next(a) for a in body.args]
            result = parts[0]
            for part in parts[1:]:
                result = result & part if op == "&" else result | part
            return result
        if op == "true":
            return self.manager.true
        if op == "false":
            return self.manager.false
        if op == "!":
            return ~self.holds_next(body.args[0])
        done = self._variable.get(body)
        if done is not None:
            return done
        if self._implications.unsatisfiable(body):
            variable = self.manager.false
        else:
            name, variable = self._fresh()
            self._body[name] = body
        self._variable[body] = variable
        return variable

    def strong_next(self, body: Formula) -> Function:
        """``X body``: the trace goes on and its rest satisfies ``body``."""
        return ~self.end & self.holds_next(body)

    def weak_next(self, body: Formula) -> Function:
        """``WX body``: the trace stops here or its rest satisfies ``body``."""
        return self.end | self.holds_next(body)

    def embed(self, machine: SymbolicMachine) -> Function:
        """Obligations for the states of a (minimal) automaton; returns its initial state's.

        Every state that is not a sink becomes an obligation whose unfolding
        is the state's transitions, so "the rest of the trace is accepted
        from the initial state" is a BDD like any ``holds_next``, and a
        product of two automata is an exploration from the conjunction (or
        disjunction) of their initial obligations: the plain construction
        that :mod:`smc.automata.product` builds faster from edges, and the
        reference it is tested against.
        """
        manager = self.manager
        atoms: list[Function] = []
        variables: list[str | None] = []
        for state in range(machine.states):
            if machine.is_sink(state):
                atoms.append(manager.false)
                variables.append(None)
            elif machine.is_accepting_sink(state):
                atoms.append(manager.true)
                variables.append(None)
            else:
                fresh, variable = self._fresh()
                variables.append(fresh)
                atoms.append((self.end | variable) if machine.accepting[state] else (~self.end & variable))
        for state, known in enumerate(variables):
            if known is None:
                continue
            unfolding = manager.false
            for (target, _), guard in machine.moves[state].items():
                unfolding = unfolding | (guard & atoms[target])
            self._unfolding[known] = unfolding
        initial = variables[machine.initial]
        # The initial state never accepts, so a sink there is the rejecting one.
        return manager.false if initial is None else manager.var(initial)

    # ------------------------------------------------------------ unfolding

    def unfold(self, f: Formula) -> Function:
        """What ``f`` says about the current letter, with obligations for the rest of the trace."""
        done = self._unfolded.get(f)
        if done is not None:
            return done
        op, args = f.op, f.args
        manager = self.manager
        if op == "true":
            result = manager.true
        elif op == "false":
            result = manager.false
        elif op == "ap":
            result = self.alphabet.proposition(f.name)  # type: ignore[arg-type]
        elif op == "!":  # negation normal form: only above a proposition
            result = ~self.alphabet.proposition(args[0].name)  # type: ignore[arg-type]
        elif op == "&":
            result = manager.true
            for a in self._junction(f):
                result = result & self.unfold(a)
        elif op == "|":
            result = manager.false
            for a in self._junction(f):
                result = result | self.unfold(a)
        elif op == "X":
            result = self.strong_next(args[0])
        elif op == "WX":
            result = self.weak_next(args[0])
        elif op == "F":
            result = self.unfold(args[0]) | self.strong_next(f)
        elif op == "G":
            result = self.unfold(args[0]) & self.weak_next(f)
        elif op == "U":
            result = self.unfold(args[1]) | (self.unfold(args[0]) & self.strong_next(f))
        elif op == "R":
            result = self.unfold(args[1]) & (self.unfold(args[0]) | self.weak_next(f))
        elif op == "W":
            result = self.unfold(args[1]) | (self.unfold(args[0]) & self.weak_next(f))
        elif op == "M":
            result = self.unfold(args[1]) & (self.unfold(args[0]) | self.strong_next(f))
        else:  # pragma: no cover - nnf leaves no other operator
            raise ValueError(f"operator {op!r} is not in negation normal form")
        # Merging here, not only in the states read, keeps unfoldings small:
        # p1 U (p2 U (... pn)) unfolds to a decision list, not to the 2**n
        # disjunctions of obligations its BDD would otherwise distinguish.
        # A propositional formula unfolds to letters alone: nothing to merge.
        if f.temporal:
            result = self.canonical(result)
        self._unfolded[f] = result
        return result

    def _junction(self, f: Formula) -> tuple[Formula, ...]:
        """The operands of ``f`` (``&`` or ``|``), its next operators over propositions read nowhere else gathered.

        ``X a & X b = X (a & b)``, and likewise for ``WX`` and under ``|``:
        gathered, ``F (p1 & X p2 & ... & X pn)`` has one obligation where
        it had ``n - 1``. Only where each of those propositions is read
        under a next operator by this junction alone: where others read it
        too (``G (X !a | X !b) & G (X !a | X !c)``), each one obligation
        per literal is shared by all of them, and gathering would make one
        per junction instead, which meets more states.
        """
        args = f.args
        candidates = [a for a in args if a.op in ("X", "WX") and not a.args[0].temporal]
        if len(candidates) < 2 or self._task is None:
            return args
        readers = self._next_readers()
        gathered: dict[str, list[Formula]] = {"X": [], "WX": []}
        for a in candidates:
            if all(readers.get(name) is f for name in propositions(a)):
                gathered[a.op].append(a)
        merged = {a for parts in gathered.values() if len(parts) > 1 for a in parts}
        if not merged:
            return args
        junction = And if f.op == "&" else Or
        kept = [a for a in args if a not in merged]
        return (*kept, *(
            Formula(op, (junction(*(a.args[0] for a in parts)),)) for op, parts in gathered.items() if len(parts) > 1
        ))

    def _next_readers(self) -> dict[str, object]:
        """Per proposition read under a next operator over a propositional formula, the one task node with such operands reading it, or :data:`_SEVERAL`."""
        if self._readers is None:
            readers: dict[str, object] = {}
            task = self._task
            assert task is not None
            if task.op in ("X", "WX") and not task.args[0].temporal:
                readers.update(dict.fromkeys(propositions(task), _SEVERAL))  # read at the top: by no junction
            names: dict[Formula, tuple[str, ...]] = {}  # of each next operator met
            seen: set[Formula] = set()
            stack = [task]
            while stack:  # over temporal nodes only: below the others no next operator is left
                node = stack.pop()
                if node in seen:
                    continue
                seen.add(node)
                for a in node.args:
                    if not a.temporal:
                        continue
                    if a.op in ("X", "WX") and not a.args[0].temporal:
                        read = names.get(a)
                        if read is None:
                            read = names[a] = propositions(a)
                        for name in read:
                            if readers.setdefault(name, node) is not node:
                                readers[name] = _SEVERAL
                    else:
                        stack.append(a)
            self._readers = readers
        return self._readers

    def _unfolding_of(self, name: str) -> Function:
        done = self._unfolding.get(name)
        if done is None:
            done = self._unfolding[name] = self.unfold(self._body[name])
        return done

    # ------------------------------------------------------------ reading

    def advance(self, state: Function) -> Function:
        """The state after one more letter, as a BDD over propositions, ``end`` and obligations.

        A vector composition (``end`` := false, every obligation := its
        unfolding). Small states are composed here node by node with
        ``ite``: ``dd``'s own ``let`` walks every declared variable on each
        call, which costs more than composing a few nodes. Large ones (a
        counter's states have hundreds of nodes) go to CUDD's vector
        composition, which does the whole walk in C (SYNTCOMP's
        Single-Counter 7: 1.6 s -> 0.6 s).
        """
        if len(state) <= _COMPOSED_IN_PYTHON:
            memo: dict[Function, Function] = {}
            return self._compose(state, memo)
        manager = self.manager
        substitution = {
            name: manager.false if name == _END else self._unfolding_of(name) for name in manager.support(state)
        }
        return manager.let(substitution, state)

    def _compose(self, node: Function, memo: dict[Function, Function]) -> Function:
        if node.var is None:
            return node
        done = memo.get(node)
        if done is not None:
            return done
        low, high = cofactors(node)
        name = node.var
        if name == _END:
            result = self._compose(low, memo)
        else:
            result = self.manager.ite(self._unfolding_of(name), self._compose(high, memo), self._compose(low, memo))
        memo[node] = result
        return result

    def accepts(self, state: Function) -> bool:
        """Whether the trace may stop in ``state`` (its value where ``end`` is true)."""
        if state.var == _END:
            state = cofactors(state)[1]
        return state == self.manager.true

    def canonical(self, state: Function) -> Function:
        """``state`` with the obligations that implication makes redundant removed.

        Applied to a state just read (propositions on top), it changes every
        successor at once, so the successors merged here are never split
        apart.

        If ``g`` implies ``h``, no trace makes ``g`` true and ``h`` false, so a
        state may be changed freely on such assignments: where ``g`` holds,
        ``h`` is set true, and where ``h`` fails, ``g`` is set false. An
        unsatisfiable body was already replaced by false. The result agrees
        with ``state`` on every trace, and equal states often become equal
        BDDs (``X (p U q) | X (a U (p U q))`` becomes ``X (a U (p U q))``).
        """
        if len(self._body) < 2:  # no two obligations to relate (the support is not worth computing)
            return state
        done = self._canonical.get(state)
        if done is not None:
            return done
        result = state
        if state.var is not None:
            for stronger, weaker in self._implications_among(self.manager.support(state)):
                result = self._assume_implication(result, stronger, weaker)
        self._canonical[state] = result
        return result

    def _implications_among(self, support: set[str]) -> tuple[tuple[str, str], ...]:
        """The pairs of obligations in ``support`` whose first formula implies the second, in order of creation.

        Remembered per set of obligations: the states of one exploration
        read few distinct sets, and trying every pair of a set of 20 costs
        400 look-ups per state (SYNTCOMP's Double-Counter 5: 860,000
        look-ups, a fifth of its time, for 2,254 states).
        """
        names = frozenset(name for name in support if name in self._body)
        done = self._pairs.get(names)
        if done is None:
            ordered = sorted(names, key=_creation)
            done = ()
            if len(ordered) > 1 and not self._independent(ordered):
                implies = self._implies
                done = tuple((name, other) for name in ordered for other in ordered if other != name and implies(name, other))
            self._pairs[names] = done
        return done

    def _implies(self, stronger: str, weaker: str) -> bool:
        key = (stronger, weaker)
        done = self._related.get(key)
        if done is None:
            ours, theirs = self._scope(stronger), self._scope(weaker)
            if ours is not None and theirs is not None and ours.isdisjoint(theirs):
                # Every implication rule ends at a subformula the two share, or
                # at a constant: over disjoint propositions none can apply, and
                # a disjunction of n goals (F p1 | ... | F pn) would otherwise
                # try all n * (n - 1) pairs.
                done = False
            else:
                done = self._implications.implies(self._body[stronger], self._body[weaker])
            self._related[key] = done
        return done

    def _independent(self, names: list[str]) -> bool:
        """Whether no two of the obligations' formulas share a proposition (and none has a constant).

        Then :meth:`_implies` is false for every pair: one pass over the
        propositions instead of a check per pair.
        """
        seen: set[str] = set()
        for name in names:
            scope = self._scope(name)
            if scope is None or not seen.isdisjoint(scope):
                return False
            seen.update(scope)
        return True

    def _scope(self, name: str) -> frozenset[str] | None:
        """The propositions of an obligation's formula; ``None`` when it has a constant in it."""
        if name in self._scopes:
            return self._scopes[name]
        body = self._body[name]
        scope = None if any(g.op in ("true", "false") for g in subformulas(body)) else frozenset(propositions(body))
        self._scopes[name] = scope
        return scope

    def _assume_implication(self, f: Function, stronger: str, weaker: str) -> Function:
        manager = self.manager
        s, w = manager.var(stronger), manager.var(weaker)
        f = manager.ite(s, manager.let({weaker: manager.true}, f), f)
        return manager.ite(w, f, manager.let({stronger: manager.false}, f))


def _creation(name: str) -> int:
    """The rank of obligation ``t{i}`` among the obligations: ``i``."""
    return int(name[1:])


#: A state read with at most this many successors and at least
#: :data:`_CODED_NODES` proposition nodes says that the next state of its
#: exploration is read by codes (:func:`_split`).
_CODED_SUCCESSORS = 8

#: See :data:`_CODED_SUCCESSORS`.
_CODED_NODES = 32


def _split(alphabet: Alphabet, advanced: Function, by_codes: bool) -> tuple[dict[Function, Function], bool]:
    """Successor state -> letters leading to it, read off at the proposition boundary; and how to read the next state.

    The successors are the nodes where paths through the proposition levels
    (the top levels, in order; reordering is off) leave them, in the order a
    level-by-level walk first meets them. Their letters are collected in one
    of two ways, which give the same result:

    - along the walk (``by_codes`` false), parents before children: a
      child's letters are its parents' with the parent's literal added
      (one ``&`` per node and child), complete before it is passed on;
    - from a copy of the proposition levels whose paths end in a binary
      code of their successor instead (one ``ite`` per node, whose variable
      is above both children, so CUDD only looks the node up), cofactored
      on the code bits inside CUDD.

    The first adds each literal at the bottom of a BDD over every level
    above, so it costs more the deeper the walk goes; the second walks the
    nodes twice and costs two cofactors per successor whatever the depth.
    SYNTCOMP's Double-Counter 5 (22 propositions, 62 proposition nodes and
    6 successors per state): 1.5 s along the walk, 0.4 s by codes; but a
    left-nested chain such as ``(((p1 R p2) R p3) ...) R p9`` has a few
    dozen successors per state and shallow letters, where codes cost 4-7
    times as much. Which way pays is only known once the nodes are
    counted, and the states of one exploration look alike, so each state
    tells the next: codes after a state of few successors over many nodes
    (:data:`_CODED_SUCCESSORS`, :data:`_CODED_NODES`). This runs once per
    node of every state read, which makes it the translator's innermost
    loop.
    """
    letters = len(alphabet.variables)
    if advanced.level >= letters:
        return {advanced: alphabet.true}, by_codes
    if by_codes:
        guards, nodes = _letters_by_codes(alphabet, advanced)
    else:
        guards, nodes = _letters_along(alphabet, advanced)
    return guards, len(guards) <= _CODED_SUCCESSORS and nodes >= _CODED_NODES


def _letters_along(alphabet: Alphabet, advanced: Function) -> tuple[dict[Function, Function], int]:
    """The successors' letters collected along the walk (see :func:`_split`), and the proposition nodes met."""
    letters = len(alphabet.variables)
    top = advanced.level
    guards = {advanced: alphabet.true}
    pending: list[list[Function]] = [[] for _ in range(letters)]
    pending[top].append(advanced)
    literals = alphabet.literals
    nodes = 0
    for level in range(top, letters):
        at_level = pending[level]
        if not at_level:
            continue
        nodes += len(at_level)
        positive, negative = literals[level]
        for node in at_level:
            guard = guards.pop(node)
            if node.negated:
                low, high = ~node.low, ~node.high
            else:
                low, high = node.low, node.high
            # The two branches written out: this runs once per node of every
            # state read, and a loop over them cost a fifth of the time.
            previous = guards.get(low)
            if previous is None:
                guards[low] = guard & negative
                below = low.level
                if below < letters:
                    pending[below].append(low)
            else:
                guards[low] = previous | (guard & negative)
            previous = guards.get(high)
            if previous is None:
                guards[high] = guard & positive
                below = high.level
                if below < letters:
                    pending[below].append(high)
            else:
                guards[high] = previous | (guard & positive)
    return guards, nodes


def _letters_by_codes(alphabet: Alphabet, advanced: Function) -> tuple[dict[Function, Function], int]:
    """The successors' letters read off a copy of the proposition levels over codes (see :func:`_split`), and the proposition nodes met."""
    letters = len(alphabet.variables)
    top = advanced.level
    pending: list[list[Function]] = [[] for _ in range(letters)]
    pending[top].append(advanced)
    seen = {advanced}
    inner: list[tuple[Function, Function, Function, Function]] = []  # (literal, node, low, high), parents first
    successors: list[Function] = []
    literals = alphabet.literals
    for level in range(top, letters):
        positive = literals[level][0]
        for node in pending[level]:
            if node.negated:
                low, high = ~node.low, ~node.high
            else:
                low, high = node.low, node.high
            inner.append((positive, node, low, high))
            for child in (low, high):
                if child not in seen:
                    seen.add(child)
                    below = child.level
                    if below < letters:
                        pending[below].append(child)
                    else:
                        successors.append(child)
    manager = alphabet.manager
    bits = (len(successors) - 1).bit_length()
    coded = {successor: alphabet.code(_CODE, bits, i) for i, successor in enumerate(successors)}
    for positive, node, low, high in reversed(inner):
        coded[node] = manager.ite(positive, coded[high], coded[low])
    false, true = manager.false, manager.true
    parts = [coded[advanced]]
    for i in range(bits):  # part v + 2**i * b: code bits 0..i set to v + 2**i * b
        weight = 1 << i
        split = [false] * (2 * weight)
        name = f"{_CODE}{i}"
        unset, set_ = {name: false}, {name: true}  # BDD constants, not bools: one CUDD composition, no cube to build
        for value, part in enumerate(parts):
            if part != false:
                split[value] = manager.let(unset, part)
                split[value + weight] = manager.let(set_, part)
        parts = split
    return dict(zip(successors, parts)), len(inner)  # codes past the last successor's are never used


#: Edges allowed per allowed state. States can have exponentially many
#: successors (``F p1 & ... & F pn`` starts with ``2**n``), so the state bound
#: alone would not keep time and memory in check.
EDGES_PER_STATE = 100


def check_size(states: int, edges: int, max_states: int) -> None:
    """Stop an exploration that has met more than ``max_states`` states or :data:`EDGES_PER_STATE` times as many edges.

    Raises:
        LimitError: it has.
    """
    if states > max_states:
        raise LimitError(
            f"more than {max_states} states were needed while building the automaton",
            hint="raise --max-states, or split the task into smaller ones",
        )
    if edges > EDGES_PER_STATE * max_states:
        raise LimitError(
            f"more than {EDGES_PER_STATE * max_states} edges were needed while building the automaton "
            f"({EDGES_PER_STATE} per allowed state)",
            hint="raise --max-states, or split the task into smaller ones",
        )


def explore(progression: Progression, initial: Function, max_states: int) -> SymbolicMachine:
    """The automaton reachable from ``initial`` by reading letters (state 0 is ``initial``).

    Raises:
        LimitError: more than ``max_states`` states, or more than
            :data:`EDGES_PER_STATE` times as many edges, were met.
    """
    alphabet = progression.alphabet
    number = {initial: 0}
    found = [initial]
    moves: list[dict[Move, Function]] = []
    edges = 0
    by_codes = False  # how to read the next state's successors (see _split)
    for state in found:  # grows while iterating: a breadth-first search
        successors: dict[Move, Function] = {}
        advanced = progression.advance(state)
        split, by_codes = _split(alphabet, progression.canonical(advanced), by_codes)
        edges += len(split)
        check_size(len(found), edges, max_states)
        for successor, guard in split.items():
            target = number.get(successor)
            if target is None:
                target = number[successor] = len(found)
                found.append(successor)
                check_size(len(found), edges, max_states)
            successors[(target, 0.0)] = guard  # successors are distinct BDDs, so targets are distinct
        moves.append(successors)
    accepting = [False] + [progression.accepts(s) for s in found[1:]]
    return SymbolicMachine(alphabet, 0, accepting, moves)
