"""Syntactic classes of tasks: co-safe, safe, or neither.

On negation normal form, a formula is *syntactically co-safe* when it uses
only ``X F U M & |`` over literals: once satisfied, every extension still
satisfies it, so an episode can stop the moment it is achieved. It is
*syntactically safe* when it uses only ``WX G R W & |`` over literals: it can
only be violated, never "achieved", by a finite prefix. Tasks in the paper
are usually a co-safe goal conjoined with safety conjuncts, which an episode
enforces until the goal is reached.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from smc.logic.formula import Formula, to_strings

__all__ = ["Classification", "classify", "fragment"]

Fragment = Literal["propositional", "co-safe", "safe", "neither"]

_COSAFE_OPS = {"X", "F", "U", "M"}
_SAFE_OPS = {"WX", "G", "R", "W"}
_BOOLEAN_OPS = {"true", "false", "ap", "!", "&", "|"}


_DUAL = {"&": "|", "|": "&", "X": "WX", "WX": "X", "F": "G", "G": "F", "U": "R", "R": "U", "W": "M", "M": "W",
         "true": "false", "false": "true"}


# Each operator of a negation normal form as one bit, so that the operators
# of a subformula are an int and their union an "or".
_BIT = {op: 1 << i for i, op in enumerate(sorted(_BOOLEAN_OPS | _COSAFE_OPS | _SAFE_OPS))}
_BOOLEAN_BITS = sum(_BIT[op] for op in _BOOLEAN_OPS)
_COSAFE_BITS = _BOOLEAN_BITS | sum(_BIT[op] for op in _COSAFE_OPS)
_SAFE_BITS = _BOOLEAN_BITS | sum(_BIT[op] for op in _SAFE_OPS)
# (op, positive) -> the bits a node adds itself (for -> <-> xor, those of their expansions).
_EXPANDED = _BIT["&"] | _BIT["|"]
_OWN: dict[str, tuple[int, int]] = {
    **{op: (_BIT[op], _BIT[_DUAL[op]]) for op in _BIT if op not in ("!", "ap")},
    "ap": (_BIT["ap"], _BIT["ap"] | _BIT["!"]), "->": (_BIT["|"], _BIT["&"]),
    "<->": (_EXPANDED, _EXPANDED), "xor": (_EXPANDED, _EXPANDED),
}


# Each operator of a negation normal form as one bit, so that the operators
# of a subformula are an int and their union an "or".
_BIT = {op: 1 << i for i, op in enumerate(sorted(_BOOLEAN_OPS | _COSAFE_OPS | _SAFE_OPS))}
_BOOLEAN_BITS = sum(_BIT[op] for op in _BOOLEAN_OPS)
_COSAFE_BITS = _BOOLEAN_BITS | sum(_BIT[op] for op in _COSAFE_OPS)
_SAFE_BITS = _BOOLEAN_BITS | sum(_BIT[op] for op in _SAFE_OPS)
# op -> the bits a node adds itself, where it stands positively and negated
# (for -> <-> xor, the operators of their expansions).
_OWN = {
    **{op: (_BIT[op], _BIT[_DUAL[op]]) for op in _BIT if op not in ("!", "ap")},
    "ap": (_BIT["ap"], _BIT["ap"] | _BIT["!"]), "->": (_BIT["|"], _BIT["&"]),
    "<->": (_BIT["&"] | _BIT["|"],) * 2, "xor": (_BIT["&"] | _BIT["|"],) * 2,
}


class _NormalOperators:
    """The operators of a formula's negation normal form, without building it.

    Each distinct subformula gets two sets of operators at once, for where it
    stands positively and negated (as bits, :data:`_BIT`), from its
    operands' in one walk, children first; memoised across calls, so
    classifying every conjunct of a task and then the task costs one walk of
    its distinct subformulas. (:func:`smc.logic.transform.nnf` would build
    the normal form.)
    """

    def __init__(self) -> None:
        self.memo: dict[Formula, tuple[int, int]] = {}

    def of(self, f: Formula) -> int:
        """The bits of the operators of ``f``'s negation normal form."""
        memo = self.memo
        stack: list[tuple[Formula, bool]] = [(f, False)]
        while stack:  # iterative: formulas may be deep
            node, ready = stack.pop()
            if node in memo:
                continue
            if ready or not node.args:
                memo[node] = self._bits(node)
                continue
            stack.append((node, True))
            stack.extend([(a, False) for a in node.args if a not in memo])
        return memo[f][0]

    def _bits(self, node: Formula) -> tuple[int, int]:
        """``node``'s bits (positive, negated) from its operands'."""
        op, memo = node.op, self.memo
        if op == "!":
            positive, negated = memo[node.args[0]]
            return negated, positive
        positive, negated = _OWN[op]
        if op == "->":
            (left_positive, left_negated), (right_positive, right_negated) = memo[node.args[0]], memo[node.args[1]]
            return positive | left_negated | right_positive, negated | left_positive | right_negated
        if op in ("<->", "xor"):  # each side stands in both polarities
            for arg in node.args:
                positive |= memo[arg][0] | memo[arg][1]
            return positive, positive
        for arg in node.args:
            arg_positive, arg_negated = memo[arg]
            positive |= arg_positive
            negated |= arg_negated
        return positive, negated


def _fragment_of(bits: int) -> Fragment:
    if not bits & ~_BOOLEAN_BITS:
        return "propositional"
    if not bits & ~_COSAFE_BITS:
        return "co-safe"
    if not bits & ~_SAFE_BITS:
        return "safe"
    return "neither"


def fragment(f: Formula) -> Fragment:
    """The syntactic fragment of ``f`` (computed on its negation normal form)."""
    return _fragment_of(_NormalOperators().of(f))


_MEANING: dict[str, str] = {
    "propositional": "is decided by the first step alone",
    "co-safe": "is a goal: the episode succeeds as soon as it is achieved",
    "safe": "is a safety conjunct: it is enforced until the task is achieved, and breaking it fails the episode",
    "neither": "mixes goals and obligations: success and failure depend on how the episode continues",
}


@dataclass(frozen=True)
class Classification:
    """The class of a task and a one-line explanation per top-level conjunct.

    Attributes:
        fragment: the class of the whole formula.
        conjuncts: ``(conjunct text, its fragment, what it means for an episode)``.
        text: the canonical text of the whole formula (printed with the
            conjuncts, which share it: a big formula is printed once).
    """

    fragment: Fragment
    conjuncts: tuple[tuple[str, Fragment, str], ...]
    text: str

    def explanation(self) -> str:
        """Several sentences, one per conjunct, for people."""
        return " ".join(f"`{text}` {meaning}." for text, _, meaning in self.conjuncts)


def classify(f: Formula) -> Classification:
    """Classify ``f`` and explain what each top-level conjunct means for an episode."""
    parts = f.args if f.op == "&" else (f,)
    operators = _NormalOperators()
    fragments = [_fragment_of(operators.of(p)) for p in parts]
    text, *texts = to_strings([f, *parts]) if f.op == "&" else to_strings([f]) * 2
    conjuncts = tuple((text, kind, _MEANING[kind]) for text, kind in zip(texts, fragments, strict=True))
    return Classification(_fragment_of(operators.of(f)), conjuncts, text)
