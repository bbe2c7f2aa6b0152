"""The default syntax as ``grammars/ltl.lark`` defines it, read by Lark: the oracle for smc's own parser.

smc reads formulas with a hand-written operator-precedence parser (for
speed); the grammar file is the specification. :func:`reference_formula`
parses with Lark's LALR parser and builds the formula from the tree, so the
tests can hold the two to the same answers on random text.
"""

from __future__ import annotations

import functools
import re

from lark import Lark, Token, Tree

from smc.logic import formula as fm
from smc.logic.formula import Formula
from smc.logic.parser import grammar_text

__all__ = ["reference_formula"]

_UNARY = {"not_": fm.Not, "next": fm.Next, "weak_next": fm.WeakNext, "eventually": fm.Eventually,
          "always": fm.Always}
_BINARY = {"xor": fm.Xor, "implies": fm.Implies, "equiv": fm.Equiv, "until": fm.Until, "release": fm.Release,
           "weak_until": fm.WeakUntil, "strong_release": fm.StrongRelease, "and_": fm.And, "or_": fm.Or}


@functools.lru_cache(maxsize=1)
def _parser() -> Lark:
    return Lark(grammar_text(), parser="lalr", start="formula")


def _build(tree: Tree | Token) -> Formula:
    # Iterative: the tests' formulas are small, but parentheses may nest deeply.
    done: dict[int, Formula] = {}
    stack: list[tuple[Tree, bool]] = [(tree, False)]  # type: ignore[list-item]
    while stack:
        node, ready = stack.pop()
        children = [c for c in node.children if isinstance(c, Tree)]
        if not ready and children:
            stack.append((node, True))
            stack.extend((c, False) for c in children)
            continue
        done[id(node)] = _node(node, [done[id(c)] for c in children])
    return done[id(tree)]


def _node(node: Tree, parts: list[Formula]) -> Formula:
    rule = node.data
    token = next((c for c in node.children if isinstance(c, Token)), None)
    if rule == "true":
        return fm.TRUE
    if rule in ("false", "end"):
        return fm.FALSE
    if rule == "last":
        return fm.WeakNext(fm.FALSE)
    if rule == "proposition":
        return fm.prop(str(token))
    if rule == "quoted_proposition":
        return fm.prop(re.sub(r"\\([\"\\])", r"\1", str(token)[1:-1]))
    if rule in _UNARY:
        return _UNARY[rule](parts[0])
    return _BINARY[rule](*parts)


def reference_formula(text: str) -> Formula:
    """``text`` read by Lark with ``grammars/ltl.lark``.

    Raises:
        lark.exceptions.LarkError: the grammar does not derive ``text``.
    """
    return _build(_parser().parse(text))
