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

from smc.logic.formula import Formula, subformulas, to_string
from smc.logic.transform import nnf

__all__ = ["Classification", "classify", "fragment"]

Fragment = Literal["propositional", "co-safe", "safe", "neither"]

_COSAFE_OPS = {"X", "F", "U", "M"}
_SAFE_OPS = {"WX", "G", "R", "W"}
_BOOLEAN_OPS = {"true", "false", "ap", "!", "&", "|"}


def fragment(f: Formula) -> Fragment:
    """The syntactic fragment of ``f`` (computed on its negation normal form)."""
    ops = {node.op for node in subformulas(nnf(f))}
    if ops <= _BOOLEAN_OPS:
        return "propositional"
    if ops <= _BOOLEAN_OPS | _COSAFE_OPS:
        return "co-safe"
    if ops <= _BOOLEAN_OPS | _SAFE_OPS:
        return "safe"
    return "neither"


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
    conjuncts = tuple((to_string(p), fragment(p), _MEANING[fragment(p)]) for p in parts)
    return Classification(fragment(f), conjuncts)
