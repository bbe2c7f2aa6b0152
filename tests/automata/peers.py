"""The two peer translators (ltlf2dfa with MONA, Spot) as finite automata we can compare against.

Each peer's automaton is read into :class:`FiniteAutomaton` (possibly
incomplete or nondeterministic, as the peers' outputs may be), and compared
with ours by :func:`counterexample`: a breadth-first product over symbolic
letter regions that returns a shortest trace the two disagree on, or
``None``. The empty trace is not compared (MONA accepts it for some
formulas; smc never does). :func:`as_minimal_dfa` determinises a peer's
automaton for non-empty traces, so its minimal state count can be compared.
"""

from __future__ import annotations

import re
import shutil
import warnings
from collections import deque
from dataclasses import dataclass

from smc.automata import DFA, Edge, minimize
from smc.automata.bdd import Alphabet
from smc.automata.peer_syntax import to_ltlf2dfa, to_spot
from smc.logic import boolexpr as bx
from smc.logic.boolexpr import BoolExpr
from smc.logic.formula import Formula
from smc.logic.parser import parse_label

__all__ = [
    "FiniteAutomaton",
    "mona_automaton",
    "mona_automaton_of_text",
    "spot_automaton",
    "spot_read",
    "counterexample",
    "as_minimal_dfa",
    "as_dfa",
    "explicit_table",
    "canonical_table",
    "mona_missing",
    "spot_missing",
]


@dataclass(frozen=True)
class FiniteAutomaton:
    """An automaton on finite words: state 0.. ``states - 1``, labelled edges."""

    states: int
    initial: int
    accepting: frozenset[int]
    edges: tuple[tuple[int, int, BoolExpr], ...]


def mona_missing() -> str | None:
    """Why the ltlf2dfa peer cannot run here, or ``None``."""
    try:
        import ltlf2dfa  # noqa: F401
    except ImportError:
        return "ltlf2dfa is not installed (pip install ltlf2dfa)"
    if shutil.which("mona") is None:
        return "the mona binary is not installed (apt-get install mona)"
    return None


def spot_missing() -> str | None:
    """Why the Spot peer cannot run here, or ``None``."""
    try:
        with warnings.catch_warnings():  # its SWIG types lack __module__ (Python 3.12 warns)
            warnings.simplefilter("ignore", DeprecationWarning)
            import spot  # noqa: F401
    except ImportError:
        return "Spot's Python bindings are not installed (pip install spottl)"
    return None


_MONA_EDGE = re.compile(r'^\s*(\d+) -> (\d+) \[label="(.*)"\];\s*$')


def mona_automaton(f: Formula) -> FiniteAutomaton:
    """ltlf2dfa+MONA's DFA of ``f`` (initial state may accept the empty trace)."""
    return mona_automaton_of_text(to_ltlf2dfa(f))


def mona_automaton_of_text(text: str) -> FiniteAutomaton:
    """ltlf2dfa+MONA's DFA of formula text in ltlf2dfa's own syntax."""
    from ltlf2dfa.parser.ltlf import LTLfParser

    dot = LTLfParser()(text).to_dfa()
    accepting: set[int] = set()
    initial = None
    edges = []
    for line in dot.splitlines():
        stripped = line.strip()
        if stripped.startswith("node [shape = doublecircle]"):
            accepting = {int(x) for x in re.findall(r"\d+", stripped.split("]", 1)[1])}
        elif stripped.startswith("init ->"):
            initial = int(stripped.split("->")[1].strip(" ;"))
        else:
            match = _MONA_EDGE.match(line)
            if match:
                label = parse_label(match.group(3).replace("~", "!"))
                edges.append((int(match.group(1)), int(match.group(2)), label))
    assert initial is not None, dot
    names = sorted({initial, *accepting, *(e[0] for e in edges), *(e[1] for e in edges)})
    index = {n: i for i, n in enumerate(names)}
    return FiniteAutomaton(
        len(names),
        index[initial],
        frozenset(index[a] for a in accepting),
        tuple((index[s], index[t], label) for s, t, label in edges),
    )


def _spot_label(g) -> BoolExpr:
    import spot

    kind = g.kind()
    if kind == spot.op_tt:
        return bx.B_TRUE
    if kind == spot.op_ff:
        return bx.B_FALSE
    if kind == spot.op_ap:
        return bx.var(g.ap_name())
    children = [_spot_label(c) for c in g]
    if kind == spot.op_Not:
        return bx.neg(children[0])
    if kind == spot.op_And:
        return bx.conj(*children)
    if kind == spot.op_Or:
        return bx.disj(*children)
    raise AssertionError(f"unexpected Spot label operator {g.kindstr()}")


def spot_read(aut) -> FiniteAutomaton:
    """A Spot automaton with state-based acceptance, read as an automaton on finite words."""
    import spot

    edges = []
    for state in range(aut.num_states()):
        for e in aut.out(state):
            edges.append((e.src, e.dst, _spot_label(spot.bdd_to_formula(e.cond, aut.get_dict()))))
    accepting = frozenset(s for s in range(aut.num_states()) if aut.state_is_accepting(s))
    return FiniteAutomaton(aut.num_states(), aut.get_init_state_number(), accepting, tuple(edges))


def spot_automaton(f: Formula) -> FiniteAutomaton:
    """Spot's DFA of ``f``: ``to_finite(translate(from_ltlf(f), "deterministic", "sbacc"))``."""
    import spot

    aut = spot.to_finite(spot.translate(spot.from_ltlf(to_spot(f)), "deterministic", "sbacc"))
    return spot_read(aut)


def _regions(alphabet: Alphabet, peer: FiniteAutomaton, states: frozenset[int], within):
    """Split the letters ``within`` by the set of peer states they lead to from ``states``."""
    regions = [(within, frozenset())]
    for source, target, label in peer.edges:
        if source not in states:
            continue
        guard = alphabet.from_expr(label)
        split = []
        for region, targets in regions:
            for part, reached in ((region & guard, targets | {target}), (region & ~guard, targets)):
                if part != alphabet.false:
                    split.append((part, reached))
        regions = split
    return regions


def counterexample(dfa: DFA, peer: FiniteAutomaton) -> list[frozenset[str]] | None:
    """A shortest non-empty trace on which ``dfa`` and ``peer`` disagree, or ``None``."""
    alphabet = Alphabet(dfa.propositions)

    def successors(pair):
        state, peer_states = pair
        for edge in dfa.successors(state):
            for region, reached in _regions(alphabet, peer, peer_states, alphabet.from_expr(edge.label)):
                bits = alphabet.greatest_letter(region)
                letter = frozenset(n for n, bit in zip(alphabet.propositions, bits, strict=True) if bit)
                yield (edge.target, reached), letter

    # The pair before any letter is not a visited node: the empty trace is
    # not compared, but reaching the same pair again after a letter is.
    origin: dict = {}
    queue: deque = deque([None])
    while queue:
        pair = queue.popleft()
        for successor, letter in successors(pair or (dfa.initial, frozenset({peer.initial}))):
            if successor in origin:
                continue
            origin[successor] = (pair, letter)
            state, reached = successor
            if (state in dfa.accepting) != bool(reached & peer.accepting):
                trace = []
                node = successor
                while node is not None:
                    node, step = origin[node]
                    trace.append(step)
                return trace[::-1]
            queue.append(successor)
    return None


def as_minimal_dfa(peer: FiniteAutomaton, propositions: tuple[str, ...]) -> DFA:
    """The peer's language on non-empty traces as a minimal DFA (:func:`as_dfa`, then smc's minimise)."""
    return minimize(as_dfa(peer, propositions))


def as_dfa(peer: FiniteAutomaton, propositions: tuple[str, ...]) -> DFA:
    """The peer's language on non-empty traces as a complete DFA, by the subset construction (not minimised).

    A fresh, non-accepting initial state stands for "nothing read yet", so a
    peer that accepts the empty trace is compared on non-empty ones only.
    """
    alphabet = Alphabet(propositions)
    number: dict = {"start": 0}
    order: list = ["start"]
    edges: list[Edge] = []
    accepting = set()
    for key in order:
        current = frozenset({peer.initial}) if key == "start" else key
        if key != "start" and key & peer.accepting:
            accepting.add(number[key])
        for region, reached in _regions(alphabet, peer, current, alphabet.true):
            if reached not in number:
                number[reached] = len(order)
                order.append(reached)
            edges.append(Edge(number[key], number[reached], alphabet.to_expr(region)))
    merged: dict[tuple[int, int], object] = {}
    for e in edges:
        key = (e.source, e.target)
        merged[key] = merged[key] | alphabet.from_expr(e.label) if key in merged else alphabet.from_expr(e.label)
    return DFA(
        propositions,
        0,
        frozenset(accepting),
        len(order),
        tuple(Edge(s, t, alphabet.to_expr(g)) for (s, t), g in sorted(merged.items(), key=lambda item: item[0])),
    )


def _letters(propositions: tuple[str, ...]) -> list[frozenset[str]]:
    """Every letter, in the order of its code: the bits of the code, first proposition highest, say what holds."""
    n = len(propositions)
    return [frozenset(p for i, p in enumerate(propositions) if code >> (n - 1 - i) & 1) for code in range(2**n)]


Table = tuple[tuple[bool, ...], tuple[tuple[int, ...], ...]]


def explicit_table(dfa: DFA) -> Table:
    """``dfa`` as it is numbered: each state's acceptance, and its successor on each letter (by letter code)."""
    letters = _letters(dfa.propositions)
    return (
        tuple(s in dfa.accepting for s in range(dfa.states)),
        tuple(tuple(dfa.step(s, letter) for letter in letters) for s in range(dfa.states)),
    )


def canonical_table(dfa: DFA) -> Table:
    """The minimal DFA of ``dfa``'s language, numbered by the rule smc documents, computed here letter by letter.

    Written apart from smc's minimisation and numbering (which work on BDDs, never on letters): Moore
    refinement over the explicit table of the reachable states, then a breadth-first numbering from the
    initial state in which the not yet numbered successors of a state come in decreasing order of the
    greatest letter that reaches them (a letter's code read as a binary number, first proposition highest:
    the lexicographic order with true above false), and the rejecting sink, unless it is the initial
    state, last (smc.automata.minimize's module docstring).
    """
    letters = _letters(dfa.propositions)
    order, table = [dfa.initial], {}
    for state in order:  # grows while iterating: the reachable states
        table[state] = tuple(dfa.step(state, letter) for letter in letters)
        order.extend(t for t in dict.fromkeys(table[state]) if t not in table and t not in order)
    block = {s: int(s in dfa.accepting) for s in order}
    while True:
        ids: dict = {}
        refined = {s: ids.setdefault((block[s], tuple(block[t] for t in table[s])), len(ids)) for s in order}
        if len(ids) == len(set(block.values())):
            break
        block = refined
    representative = {}
    for s in order:
        representative.setdefault(block[s], s)
    moves = {b: tuple(block[t] for t in table[s]) for b, s in representative.items()}
    accepting = {b: s in dfa.accepting for b, s in representative.items()}
    start = block[dfa.initial]
    sinks = [b for b in moves if not accepting[b] and set(moves[b]) == {b} and b != start]
    sink = sinks[0] if sinks else None
    number = {start: 0}
    queue = [start]
    for b in queue:
        greatest = {t: code for code, t in enumerate(moves[b]) if t not in number and t != sink}
        for t in sorted(greatest, key=greatest.__getitem__, reverse=True):
            number[t] = len(number)
            queue.append(t)
    if sink is not None:
        number[sink] = len(number)
    by_number = sorted(moves, key=number.__getitem__)
    return tuple(accepting[b] for b in by_number), tuple(tuple(number[t] for t in moves[b]) for b in by_number)
