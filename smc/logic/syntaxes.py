"""The ways LTLf formulas are written: smc's own syntax, Spot's and ltlf2dfa's.

Each syntax is a Lark grammar file under ``grammars/`` (shipped inside the
package): ``ltl.lark`` for ``smc``, ``spot.lark``, ``ltlf2dfa.lark``. The
grammar says what parses and how tightly each operator binds; a
:class:`Syntax` says what the parse *means*: which operator each token is,
how each precedence level's chain groups, what each constant is.
:mod:`smc.logic.parser` runs any of them.

``smc`` (the default) has Spot's precedence and spellings, glued operator
letters as Spot's lexer reads them (``GFa`` is ``G F a``), strong ``X``
(``X[!]`` too) and weak ``WX``, and the LTLf keywords ``last`` and ``end``.
``spot`` reads as Spot's parser and ``spot.from_ltlf`` do: ``X`` is the
*weak* next, ``X[!]`` the strong one, names may start with a capital.
``ltlf2dfa`` reads as ltlf2dfa (and flloat, which shares its grammar):
``<->`` binds looser than ``->``, ``->`` chains fold to the left, a chain of
``<->`` means "all equal", ``U`` binds looser than ``R``, ``true``,
``false`` and ``last`` in any case are keywords.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

from smc.logic import formula as fm
from smc.logic.formula import Formula

__all__ = ["Grouping", "Syntax", "SyntaxName", "SYNTAXES", "syntax_named"]

#: The syntax names ``--syntax`` and ``# syntax:`` accept.
SyntaxName = Literal["smc", "spot", "ltlf2dfa"]

#: How the chain of one precedence level (``a OP b OP c ...``) groups:
#: ``right``/``left`` fold pairs, ``chain`` builds one n-ary node (``&``,
#: ``|``), ``equal`` one "all operands equal" node.
Grouping = Literal["left", "right", "chain", "equal"]


@dataclass(frozen=True)
class Syntax:
    """What one tool's formula text means, given its grammar's parse.

    Attributes:
        name: ``smc``, ``spot`` or ``ltlf2dfa``.
        grammar: the grammar file under ``grammars/``.
        levels: grammar rule of a precedence level -> how its chain groups.
        binary: binary operator terminal -> the :class:`Formula` operator.
        prefix: prefix operator terminal -> the :class:`Formula` operator.
        constants: constant terminal -> the formula it stands for.
        part_levels: levels whose chain goes on at the next looser level
            for the warnings (ltlf2dfa splits one chain of Spot's over two
            levels, ``->`` under ``<->`` and ``R`` under ``U``).
        operand_after_constant: whether the lexer still reads an operand
            just after a constant, as Spot's does (``true Ub`` is the
            constant and a name ``Ub``).
    """

    name: SyntaxName
    grammar: str
    levels: Mapping[str, Grouping]
    binary: Mapping[str, str]
    prefix: Mapping[str, str]
    constants: Mapping[str, Formula]
    part_levels: frozenset[str] = frozenset()
    operand_after_constant: bool = False


_LAST = fm.WeakNext(fm.FALSE)  # the last step: no next one exists

_SPOT_LEVELS: Mapping[str, Grouping] = {
    "implication": "right", "disjunction": "chain", "exclusive": "left", "conjunction": "chain",
    "binary_temporal": "right",
}
_BINARY = {
    "IMPLIES": "->", "EQUIV": "<->", "OR": "|", "XOR": "xor", "AND": "&",
    "UNTIL": "U", "RELEASE": "R", "WEAK_UNTIL": "W", "STRONG_RELEASE": "M",
}

_SMC = Syntax(
    name="smc",
    grammar="ltl.lark",
    levels=_SPOT_LEVELS,
    binary=_BINARY,
    prefix={"NOT": "!", "NEXT": "X", "WEAK_NEXT": "WX", "EVENTUALLY": "F", "ALWAYS": "G"},
    constants={"TRUE": fm.TRUE, "FALSE": fm.FALSE, "LAST": _LAST, "END": fm.FALSE},
)

_SPOT = Syntax(
    name="spot",
    grammar="spot.lark",
    levels=_SPOT_LEVELS,
    binary=_BINARY,
    # Spot's LTLf: X is the weak next, X[!] the strong one.
    prefix={"NOT": "!", "NEXT": "WX", "STRONG_NEXT": "X", "EVENTUALLY": "F", "ALWAYS": "G"},
    constants={"TRUE": fm.TRUE, "FALSE": fm.FALSE},
    operand_after_constant=True,
)

_LTLF2DFA = Syntax(
    name="ltlf2dfa",
    grammar="ltlf2dfa.lark",
    levels={"equivalence": "equal", "implication": "left", "disjunction": "chain", "conjunction": "chain",
            "until": "right", "release": "right"},
    binary={"EQUIV": "<->", "IMPLIES": "->", "OR": "|", "AND": "&", "UNTIL": "U", "RELEASE": "R"},
    prefix={"NOT": "!", "NEXT": "X", "WEAK_NEXT": "WX", "EVENTUALLY": "F", "ALWAYS": "G"},
    constants={"TRUE": fm.TRUE, "FALSE": fm.FALSE, "LAST": _LAST},
    part_levels=frozenset({"implication", "release"}),
)

#: Every syntax by name.
SYNTAXES: dict[str, Syntax] = {s.name: s for s in (_SMC, _SPOT, _LTLF2DFA)}


def syntax_named(name: str) -> Syntax:
    """The syntax called ``name``.

    Raises:
        KeyError: not one of :data:`SYNTAXES`.
    """
    return SYNTAXES[name]
