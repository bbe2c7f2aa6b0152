"""Hypothesis strategies for the logic tests: formulas, names, traces, grammar strings.

Formulas are built through the public constructors of :mod:`smc.logic.formula`
(so they are flattened and hash-consed exactly as the parser builds them),
over every operator of the task language, with a bounded operator depth.
"""

from __future__ import annotations

from collections.abc import Sequence

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from smc.logic import boolexpr as bx
from smc.logic import formula as fm
from smc.logic.formula import Formula

__all__ = [
    "bool_exprs",
    "PROPS",
    "UNARY",
    "BINARY",
    "SETTINGS",
    "names",
    "formulas",
    "traces",
    "grammar_strings",
]

#: The propositions random formulas and traces are drawn over.
PROPS = ("a", "b", "c")

UNARY = {"!": fm.Not, "X": fm.Next, "WX": fm.WeakNext, "F": fm.Eventually, "G": fm.Always}
BINARY = {
    "&": fm.And,
    "|": fm.Or,
    "->": fm.Implies,
    "<->": fm.Equiv,
    "xor": fm.Xor,
    "U": fm.Until,
    "R": fm.Release,
    "W": fm.WeakUntil,
    "M": fm.StrongRelease,
}

#: Shared settings: no deadline (the evaluator is deliberately slow and CI
#: machines are shared), a modest number of examples to keep the suite fast.
SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])

#: Names that need quoting or look like keywords: the printer must quote them
#: and the parser must read them back.
AWKWARD_NAMES = (
    "F", "G", "U", "X", "WX", "R", "V", "M", "W", "A",
    "true", "false", "xor", "1", "0",
    "room A", 'say "hi"', "back\\slash", 'both \\ and "', "a#b", "(x)", "é", "Fa", "  ",
    "_", "x1", "xor1", "true_", "aB9",
)


def names() -> st.SearchStrategy[str]:
    """Proposition names: plain identifiers, awkward ones, and random text without line breaks."""
    return st.one_of(
        st.sampled_from(PROPS),
        st.sampled_from(AWKWARD_NAMES),
        st.text(st.characters(codec="utf-8", exclude_characters="\n"), min_size=1, max_size=6),
    )


def formulas(
    max_depth: int = 4,
    props: Sequence[str] = PROPS,
    *,
    name_strategy: st.SearchStrategy[str] | None = None,
    unary: Sequence[str] = tuple(UNARY),
    binary: Sequence[str] = tuple(BINARY),
) -> st.SearchStrategy[Formula]:
    """Random formulas at most ``max_depth`` operators deep.

    Args:
        max_depth: the deepest operator nesting generated.
        props: the proposition names to use (ignored when ``name_strategy`` is given).
        name_strategy: draw proposition names from this strategy instead.
        unary: which unary operators to use (keys of :data:`UNARY`).
        binary: which binary operators to use (keys of :data:`BINARY`).
    """
    leaves = st.sampled_from([fm.prop(p) for p in props]) if name_strategy is None else st.builds(fm.prop, name_strategy)
    atoms = st.one_of(leaves, st.sampled_from([fm.TRUE, fm.FALSE]))
    strategy: st.SearchStrategy[Formula] = atoms
    for _ in range(max_depth):
        sub = strategy
        choices = [atoms]
        if unary:
            choices.append(st.builds(lambda op, f: UNARY[op](f), st.sampled_from(list(unary)), sub))
        if binary:
            choices.append(st.builds(lambda op, f, g: BINARY[op](f, g), st.sampled_from(list(binary)), sub, sub))
        nary = [op for op in ("&", "|") if op in binary]
        if nary:  # three or four operands, as the parser builds `a & b & c`
            choices.append(
                st.builds(lambda op, fs: BINARY[op](*fs), st.sampled_from(nary), st.lists(sub, min_size=3, max_size=4))
            )
        strategy = st.one_of(choices)
    return strategy


def traces(props: Sequence[str] = PROPS, max_size: int = 6) -> st.SearchStrategy[list[frozenset[str]]]:
    """Non-empty finite traces: one set of true propositions per step."""
    return st.lists(st.frozensets(st.sampled_from(list(props))), min_size=1, max_size=max_size)


def _spaced(strategy: st.SearchStrategy[str]) -> st.SearchStrategy[str]:
    # A space on both sides keeps `F` `a` from gluing into the name `Fa`.
    return strategy.map(lambda token: f" {token} ")


def _one_of(*spellings: str) -> st.SearchStrategy[str]:
    return _spaced(st.sampled_from(spellings))


def _quote(name: str) -> str:
    return '"' + name.replace("\\", "\\\\").replace('"', '\\"') + '"'


class _FavourShortRules:
    """A view of a Lark grammar in which every one-symbol alternative counts five times.

    ``from_lark`` picks among a rule's alternatives uniformly. In a precedence
    cascade that is explosive: each level multiplies the expected size of a
    derivation (about 120 atoms per parenthesis level here, and 24 nested
    parenthesised formulas per formula), so nearly every attempt overruns
    Hypothesis' buffer and the test is slow and flaky. Repeating the
    non-recursive alternatives (``conjunction: binary_temporal``, ``atom:
    NAME``, ...) makes derivations finite on average without changing which
    strings can be generated: the language is the grammar's own.
    """

    def __init__(self, grammar, weight: int = 5) -> None:
        self._grammar = grammar
        self._weight = weight

    def compile(self, start, terminals_to_keep):  # the signature from_lark inspects
        terminals, rules, ignore = self._grammar.compile(start, terminals_to_keep)
        extra = [rule for rule in rules if len(rule.expansion) == 1 for _ in range(self._weight - 1)]
        return terminals, rules + extra, ignore


def grammar_strings() -> st.SearchStrategy[str]:
    """Strings derived from the grammar itself (``grammars/ltl.lark``, start ``formula``).

    ``from_lark`` cannot generate regular expressions with lookaheads, so
    every terminal gets an explicit strategy, with all of its spellings.
    """
    from hypothesis.extra.lark import from_lark
    from lark import Lark

    from smc.logic.parser import grammar_text

    grammar = Lark(grammar_text(), parser="lalr", start="formula")
    grammar.grammar = _FavourShortRules(grammar.grammar)
    explicit = {
        # Cheap, fixed choices: from_lark's derivations are large, so every draw counts.
        "NAME": _one_of("a", "b", "c", "x1", "_t", "aB9", "falsey", "xor_", "true1", "f", "u"),
        "QUOTED": _spaced(st.sampled_from(AWKWARD_NAMES).map(_quote)),
        "IMPLIES": _one_of("->", "=>", "→"),
        "EQUIV": _one_of("<->", "<=>", "↔"),
        "OR": _one_of("|", "||", "\\/", "∨"),
        "XOR": _one_of("xor", "^"),
        "AND": _one_of("&", "&&", "/\\", "∧"),
        "NOT": _one_of("!", "~", "¬"),
        "UNTIL": _one_of("U"),
        "RELEASE": _one_of("R", "V"),
        "WEAK_UNTIL": _one_of("W"),
        "STRONG_RELEASE": _one_of("M"),
        "NEXT": _one_of("X", "()", "○", "X[!]", "X [!]"),
        "WEAK_NEXT": _one_of("WX"),
        "EVENTUALLY": _one_of("F", "<>", "◇"),
        "ALWAYS": _one_of("G", "[]", "□"),
        "TRUE": _one_of("true", "1", "⊤", "True", "TRUE"),
        "FALSE": _one_of("false", "0", "⊥", "False", "FALSE"),
        "LAST": _one_of("last", "Last", "LAST"),
        "END": _one_of("end", "End"),
        "LPAR": _one_of("("),
        "RPAR": _one_of(")"),
        "WS": st.sampled_from([" ", "\n", "\t", "\r\n", "\x0c", "   "]),
        "COMMENT": st.sampled_from(["#\n", "# a comment\n", "# (F U) \"x #\n"]),
    }
    return from_lark(grammar, start="formula", explicit=explicit)


def bool_exprs(leaves: st.SearchStrategy[bx.BoolExpr], max_leaves: int = 8) -> st.SearchStrategy[bx.BoolExpr]:
    """Labels: ``!``, ``&`` and ``|`` (two or three operands) nested over ``leaves``."""
    return st.recursive(
        leaves,
        lambda sub: st.one_of(
            st.builds(bx.neg, sub),
            st.builds(lambda xs: bx.conj(*xs), st.lists(sub, min_size=2, max_size=3)),
            st.builds(lambda xs: bx.disj(*xs), st.lists(sub, min_size=2, max_size=3)),
        ),
        max_leaves=max_leaves,
    )
