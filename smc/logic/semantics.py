"""The reference semantics of LTL on finite traces (LTLf), written plainly.

This is the oracle the automata are tested against, so it is a direct
transcription of the definitions, with no cleverness beyond memoisation:

* a trace is a non-empty finite sequence of label sets; position ``i`` ranges
  over ``0 .. n-1``;
* ``X f`` (strong next) needs a position ``i+1``; ``WX f`` (weak next) also
  holds at the last position;
* ``F``, ``U``, ``M`` need their witness inside the trace; ``G``, ``R``,
  ``W`` are weak at the end: they hold when their obligation lasts to the end.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence

from smc.logic.formula import Formula
from smc.logic.recursion import deep_recursion

__all__ = ["holds", "Trace"]

#: A finite trace: one set of true propositions per step.
Trace = Sequence[frozenset[str]]


@deep_recursion
def holds(formula: Formula, trace: Iterable[Iterable[str]], i: int = 0) -> bool:
    """Whether ``trace`` satisfies ``formula`` at position ``i`` under LTLf semantics.

    Raises:
        ValueError: for an empty trace or a position outside it.
    """
    steps = tuple(frozenset(letter) for letter in trace)
    n = len(steps)
    if n == 0:
        raise ValueError("traces are non-empty")
    if not 0 <= i < n:
        raise ValueError(f"position {i} is outside a trace of length {n}")

    @functools.cache
    def at(f: Formula, j: int) -> bool:
        op = f.op
        if op == "true":
            return True
        if op == "false":
            return False
        if op == "ap":
            return f.name in steps[j]
        if op == "!":
            return not at(f.args[0], j)
        if op == "&":
            return all(at(a, j) for a in f.args)
        if op == "|":
            return any(at(a, j) for a in f.args)
        if op == "->":
            return (not at(f.args[0], j)) or at(f.args[1], j)
        if op == "<->":
            return at(f.args[0], j) == at(f.args[1], j)
        if op == "xor":
            return at(f.args[0], j) != at(f.args[1], j)
        if op == "X":
            return j + 1 < n and at(f.args[0], j + 1)
        if op == "WX":
            return j + 1 >= n or at(f.args[0], j + 1)
        if op == "F":
            return any(at(f.args[0], k) for k in range(j, n))
        if op == "G":
            return all(at(f.args[0], k) for k in range(j, n))
        left, right = f.args
        if op == "U":  # right at some k >= j, left strictly before k
            return any(at(right, k) and all(at(left, m) for m in range(j, k)) for k in range(j, n))
        if op == "W":  # f U g, or f to the end
            return at(f.__class__("U", (left, right)), j) or all(at(left, k) for k in range(j, n))
        if op == "R":  # right holds up to and including the first k where left holds, or to the end
            return all(at(right, k) or any(at(left, m) for m in range(j, k)) for k in range(j, n))
        if op == "M":  # f R g with a witness for f inside the trace
            return any(at(left, k) and all(at(right, m) for m in range(j, k + 1)) for k in range(j, n))
        raise ValueError(f"unknown operator {op!r}")

    return at(formula, i)
