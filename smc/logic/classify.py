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

from smc.logic.formula import Formula, to_string

__all__ = ["Classification", "classify", "fragment"]

Fragment = Literal["propositional", "co-safe", "safe", "neither"]

_COSAFE_OPS = {"X", "F", "U", "M"}
_SAFE_OPS = {"WX", "G", "R", "W"}
_BOOLEAN_OPS = {"true", "false", "ap", "!", "&", "|"}


_DUAL = {"&": "|", "|": "&", "X": "WX", "WX": "X", "F": "G", "G": "F", "U": "R", "R": "U", "W": "M", "M": "W",
         "true": "false", "false": "true"}


class _NormalOperators:
    """The operators of a formula's negation normal form, without building it.

    Memoised on (subformula, polarity) across calls, so classifying every
    conjunct of a task and then the task costs one walk of its distinct
    subformulas; :func:`smc.logic.transform.nnf` would be rebuilt per call.
    """

    def __init__(self) -> None:
        self.memo: dict[tuple[Formula, bool], frozenset[str]] = {}

    def of(self, f: Formula) -> frozenset[str]:
        memo = self.memo
        stack: list[tuple[Formula, bool, bool]] = [(f, True, False)]
        while stack:  # iterative: formulas may be deep
            node, positive, ready = stack.pop()
            if (node, positive) in memo:
                continue
            children = self._children(node, positive)
            if not ready and any(child not in memo for child in children):
                stack.append((node, positive, True))
                stack.extend((child, polarity, False) for child, polarity in children if (child, polarity) not in memo)
                continue
            ops = set(self._own(node, positive))
            for child in children:
                ops |= memo[child]
            memo[node, positive] = frozenset(ops)
        return memo[f, True]

    @staticmethod
    def _children(node: Formula, positive: bool) -> list[tuple[Formula, bool]]:
        op, args = node.op, node.args
        if op == "!":
            return [(args[0], not positive)]
        if op == "->":
            return [(args[0], not positive), (args[1], positive)]
        if op in ("<->", "xor"):  # each side appears in both polarities
            return [(a, polarity) for a in args for polarity in (True, False)]
        return [(a, positive) for a in args]

    @staticmethod
    def _own(node: Formula, positive: bool) -> tuple[str, ...]:
        op = node.op
        if op == "ap":
            return ("ap",) if positive else ("ap", "!")
        if op == "!":
            return ()
        if op == "->":
            return ("|",) if positive else ("&",)
        if op in ("<->", "xor"):
            return ("&", "|")
        return (op,) if positive else (_DUAL[op],)


def _fragment_of(ops: frozenset[str]) -> Fragment:
    if ops <= _BOOLEAN_OPS:
        return "propositional"
    if ops <= _BOOLEAN_OPS | _COSAFE_OPS:
        return "co-safe"
    if ops <= _BOOLEAN_OPS | _SAFE_OPS:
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
    """

    fragment: Fragment
    conjuncts: tuple[tuple[str, Fragment, str], ...]

    def explanation(self) -> str:
        """Several sentences, one per conjunct, for people."""
        return " ".join(f"`{text}` {meaning}." for text, _, meaning in self.conjuncts)


def classify(f: Formula) -> Classification:
    """Classify ``f`` and explain what each top-level conjunct means for an episode."""
    parts = f.args if f.op == "&" else (f,)
    operators = _NormalOperators()
    fragments = [_fragment_of(operators.of(p)) for p in parts]
    conjuncts = tuple((to_string(p), kind, _MEANING[kind]) for p, kind in zip(parts, fragments, strict=True))
    return Classification(_fragment_of(operators.of(f)), conjuncts)
