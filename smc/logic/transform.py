"""Rewriting formulas: negation normal form and a sound simplifier.

Both preserve the finite-trace semantics of :mod:`smc.logic.semantics`, which
the tests check on random formulas and traces. Note what does *not* hold on
finite traces and is therefore never rewritten: ``X true`` is not ``true``
(it says "this is not the last step"), and ``G F a`` is not ``F a`` (it says
"``a`` holds at the last step").
"""

from __future__ import annotations

from smc.logic import formula as fm
from smc.logic.formula import FALSE, TRUE, Formula
from smc.logic.recursion import deep_recursion

__all__ = ["nnf", "simplify", "negate"]

_DUAL = {"X": "WX", "WX": "X", "F": "G", "G": "F", "U": "R", "R": "U", "W": "M", "M": "W"}


@deep_recursion
def nnf(f: Formula) -> Formula:
    """Negation normal form: negation only on propositions; ``->``, ``<->``, ``xor`` expanded.

    Temporal operators are dualised under negation (``!X f = WX !f``,
    ``!(f U g) = !f R !g``, ``!(f W g) = !f M !g``, ...).
    """
    memo: dict[tuple[Formula, bool], Formula] = {}

    def go(node: Formula, negative: bool) -> Formula:
        key = (node, negative)
        done = memo.get(key)
        if done is not None:
            return done
        op = node.op
        if op == "true":
            result = FALSE if negative else TRUE
        elif op == "false":
            result = TRUE if negative else FALSE
        elif op == "ap":
            result = fm.Not(node) if negative else node
        elif op == "!":
            result = go(node.args[0], not negative)
        elif op in ("&", "|"):
            parts = [go(a, negative) for a in node.args]
            if not negative and all(p is a for p, a in zip(parts, node.args, strict=True)):
                result = node  # already in negation normal form (building it again costs a look-up)
            else:
                result = fm.And(*parts) if (op == "&") != negative else fm.Or(*parts)
        elif op == "->":
            a, b = node.args
            result = go(fm.Or(fm.Not(a), b), negative)
        elif op in ("<->", "xor"):
            a, b = node.args
            same = fm.Or(fm.And(a, b), fm.And(fm.Not(a), fm.Not(b)))
            differ = fm.Or(fm.And(a, fm.Not(b)), fm.And(fm.Not(a), b))
            positive_form = same if op == "<->" else differ
            negative_form = differ if op == "<->" else same
            result = go(negative_form if negative else positive_form, False)
        else:
            args = tuple([go(a, negative) for a in node.args])
            result = node if not negative and args == node.args else fm.Formula(_DUAL[op] if negative else op, args)
        memo[key] = result
        return result

    return go(f, False)


def negate(f: Formula) -> Formula:
    """``!f`` in negation normal form."""
    return nnf(fm.Not(f))


def _complementary(a: Formula, b: Formula) -> bool:
    return (a.op == "!" and a.args[0] is b) or (b.op == "!" and b.args[0] is a)


def _junction(op: str, args: tuple[Formula, ...]) -> Formula:
    unit, zero = (TRUE, FALSE) if op == "&" else (FALSE, TRUE)
    kept: dict[Formula, None] = {}
    for a in args:
        for part in a.args if a.op == op else (a,):
            if part is zero:
                return zero
            if part is not unit:
                kept.setdefault(part, None)
    items = list(kept)
    # a & !a: a negation whose operand is kept too (nodes are unique, so
    # no node needs building to ask).
    if any(x.op == "!" and x.args[0] in kept for x in items):
        return zero
    return fm.And(*items) if op == "&" else fm.Or(*items)


def _step(node: Formula) -> Formula:
    """Apply the identities at the root of ``node`` (children already simplified)."""
    op, args = node.op, node.args
    if op in ("&", "|"):
        return _junction(op, args)
    if op == "!":
        (a,) = args
        if a is TRUE:
            return FALSE
        if a is FALSE:
            return TRUE
        if a.op == "!":
            return a.args[0]
        return node
    if op in ("X", "WX", "F", "G"):
        (a,) = args
        if op == "X" and a is FALSE:
            return FALSE
        if op == "WX" and a is TRUE:
            return TRUE
        if op in ("F", "G"):
            if a in (TRUE, FALSE):
                return a
            if a.op == op:  # F F a = F a, G G a = G a
                return a
        return node
    if op == "->":
        a, b = args
        if a is TRUE:
            return b
        if a is FALSE or b is TRUE or a is b:
            return TRUE
        if b is FALSE:
            return _step(fm.Not(a))
        return node
    if op in ("<->", "xor"):
        a, b = args
        same = op == "<->"
        if a is b:
            return TRUE if same else FALSE
        for x, y in ((a, b), (b, a)):
            if x is TRUE:
                return y if same else _step(fm.Not(y))
            if x is FALSE:
                return _step(fm.Not(y)) if same else y
        return node
    a, b = args
    if a is b:
        return a
    if op == "U":
        if b in (TRUE, FALSE):
            return b
        if a is FALSE:
            return b
        if a is TRUE:
            return _step(fm.Eventually(b))
    elif op == "R":
        if b in (TRUE, FALSE):
            return b
        if a is FALSE:
            return _step(fm.Always(b))
        if a is TRUE:
            return b
    elif op == "W":
        if b is TRUE or a is TRUE:
            return TRUE
        if a is FALSE:
            return b
        if b is FALSE:
            return _step(fm.Always(a))
    elif op == "M":
        if b is FALSE or a is FALSE:
            return FALSE
        if a is TRUE:
            return b
        if b is TRUE:
            return _step(fm.Eventually(a))
    return node


@deep_recursion
def simplify(f: Formula) -> Formula:
    """Apply the obvious identities bottom-up until none applies.

    ``true & a = a``, ``false | a = a``, ``a & !a = false``, ``!!a = a``,
    ``F F a = F a``, ``G G a = G a``, ``G true = true``, ``F false = false``,
    ``X false = false``, ``WX true = true``, ``a U false = false``,
    ``true U a = F a``, ``false R a = G a``, ``a W false = G a``,
    ``a M true = F a``, ``a U a = a`` and the like. Each rule is checked
    against the reference evaluator by the tests.
    """
    memo: dict[Formula, Formula] = {}

    def go(node: Formula) -> Formula:
        done = memo.get(node)
        if done is not None:
            return done
        rebuilt = node
        if node.args:
            children = tuple([go(a) for a in node.args])
            if node.op in ("&", "|"):
                # The junction rules are all the rules for & and |, and what
                # they give is already simplified (operands simplified, none
                # repeated, no unit, no complementary pair).
                result = memo[node] = _junction(node.op, children)
                return result
            if children != node.args:
                rebuilt = fm.Formula(node.op, children)
        result = rebuilt
        while True:
            nxt = _step(result) if result.args else result
            if nxt is result:
                break
            result = go(nxt) if nxt.args and nxt is not rebuilt else nxt
        memo[node] = result
        return result

    return go(f)
