"""Reward machines written by hand for the env tests, and a tiny LTLf oracle.

The real reward machines come from ``smc.machines``; these exist so that the
solver and the envs can be tested on their own. :class:`ExplicitMachine`
enumerates a machine from a Python transition function; the transition
functions below are the office tasks of TASKS.md written out by hand, and
:func:`ltlf_machine` builds a machine from an LTLf formula by progression
(used for the long task 4, whose automaton is too big to write by hand).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable

__all__ = [
    "ACCEPT",
    "REJECT",
    "ExplicitMachine",
    "sequence",
    "coffee_and_mail",
    "ltlf_machine",
    "AP",
    "Not",
    "And",
    "Or",
    "X",
    "F",
    "G",
    "U",
]

ACCEPT = "accept"
REJECT = "reject"

Key = Hashable
Transition = Callable[[Key, frozenset[str]], Key]


class ExplicitMachine:
    """A reward machine over hashable keys, enumerated breadth-first over ``alphabet``.

    Reward 1 on entering :data:`ACCEPT`, 0 otherwise; :data:`ACCEPT` and
    :data:`REJECT` are terminal.
    """

    def __init__(self, initial: Key, transition: Transition, alphabet: Iterable[frozenset[str]]) -> None:
        letters = sorted(set(alphabet), key=sorted)
        self.keys: list[Key] = [initial]
        index = {initial: 0}
        self._table: dict[tuple[int, frozenset[str]], int] = {}
        for state in range(len(self.keys) + 10**9):
            if state >= len(self.keys):
                break
            key = self.keys[state]
            if key in (ACCEPT, REJECT):
                continue
            for labels in letters:
                following = transition(key, labels)
                if following not in index:
                    index[following] = len(self.keys)
                    self.keys.append(following)
                self._table[state, labels] = index[following]
        self.initial = 0
        self.states = len(self.keys)
        self.accepting_states = frozenset(index[k] for k in (ACCEPT,) if k in index)
        self.terminal_states = frozenset(index[k] for k in (ACCEPT, REJECT) if k in index)

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        if state in self.terminal_states:
            return state, 0.0
        following = self._table[state, labels]
        return following, 1.0 if following in self.accepting_states else 0.0


def sequence(*stages: str, avoid: str = "decoration") -> Transition:
    """Visit ``stages`` in order, each on a later step than the one before; never ``avoid``."""

    def transition(stage: Key, labels: frozenset[str]) -> Key:
        assert isinstance(stage, int)
        if avoid in labels:
            return REJECT
        if stages[stage] in labels:
            return ACCEPT if stage + 1 == len(stages) else stage + 1
        return stage

    return transition


def coffee_and_mail(collected: Key, labels: frozenset[str]) -> Key:
    """Task 3: coffee and mail in either order, then the office; never a decoration."""
    assert isinstance(collected, frozenset)
    if "decoration" in labels:
        return REJECT
    if collected == {"coffee", "mail"} and "office" in labels:
        return ACCEPT
    return collected | (labels & {"coffee", "mail"})


# -- LTLf by progression ------------------------------------------------------
# Formulas in negation normal form as tuples; And/Or flatten and absorb
# constants so that progression reaches finitely many formulas.


def AP(name: str) -> tuple:
    return ("ap", name)


def Not(name: str) -> tuple:
    return ("not", name)


def _junction(kind: str, unit: bool, parts: Iterable) -> object:
    members: set = set()
    for part in parts:
        if part is (not unit):
            return not unit
        if part is unit:
            continue
        members |= part[1] if part[0] == kind else {part}
    if not members:
        return unit
    if len(members) == 1:
        return next(iter(members))
    return (kind, frozenset(members))


def And(*parts: object) -> object:
    return _junction("and", True, parts)


def Or(*parts: object) -> object:
    return _junction("or", False, parts)


def X(f: object) -> tuple:
    return ("X", f)


def F(f: object) -> tuple:
    return ("F", f)


def G(f: object) -> tuple:
    return ("G", f)


def U(f: object, g: object) -> tuple:
    return ("U", f, g)


def _progress(f: object, labels: frozenset[str]) -> object:
    """What must hold from the next step on, after reading ``labels`` now."""
    if f is True or f is False:
        return f
    kind = f[0]
    if kind == "ap":
        return f[1] in labels
    if kind == "not":
        return f[1] not in labels
    if kind == "and":
        return And(*(_progress(g, labels) for g in f[1]))
    if kind == "or":
        return Or(*(_progress(g, labels) for g in f[1]))
    if kind == "X":
        return f[1]
    if kind == "F":
        return Or(_progress(f[1], labels), f)
    if kind == "G":
        return And(_progress(f[1], labels), f)
    return Or(_progress(f[2], labels), And(_progress(f[1], labels), f))


def _holds_at_last(f: object, labels: frozenset[str]) -> bool:
    """Whether ``f`` holds at a position that is the last one of the trace."""
    if f is True or f is False:
        return f
    kind = f[0]
    if kind == "ap":
        return f[1] in labels
    if kind == "not":
        return f[1] not in labels
    if kind == "and":
        return all(_holds_at_last(g, labels) for g in f[1])
    if kind == "or":
        return any(_holds_at_last(g, labels) for g in f[1])
    if kind == "X":
        return False  # strong next: there is no next position
    if kind in ("F", "G"):
        return _holds_at_last(f[1], labels)
    return _holds_at_last(f[2], labels)


def ltlf_machine(formula: object, alphabet: Iterable[frozenset[str]]) -> ExplicitMachine:
    """The reward machine of an LTLf formula: accept at the first step the trace satisfies it."""

    def transition(f: Key, labels: frozenset[str]) -> Key:
        if _holds_at_last(f, labels):
            return ACCEPT
        following = _progress(f, labels)
        return REJECT if following is False else following

    return ExplicitMachine(formula, transition, alphabet)
