"""The ways LTLf formulas are written: smc's own syntax, Spot's and ltlf2dfa's.

Each :class:`Syntax` says how a tool reads formula text: which tokens may
start an operand and which may follow one (the lexer works by position, as
Spot's and Lark's contextual lexers do), how tightly each binary operator
binds and how a chain of them groups, and what each operator and constant
means. :mod:`smc.logic.parser` runs any of them.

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

import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Literal

from smc.logic import formula as fm
from smc.logic.formula import Formula

__all__ = ["Syntax", "SyntaxName", "SYNTAXES", "syntax_named", "LEVEL_PREFIX"]

#: The syntax names ``--syntax`` and ``# syntax:`` accept.
SyntaxName = Literal["smc", "spot", "ltlf2dfa"]

#: Binding strength of prefix operators: tighter than every binary operator.
LEVEL_PREFIX = 100

Associativity = Literal["left", "right", "chain", "equal"]

_SKIP = r"(?:[ \t\f\r\n]+|\#[^\n]*)*"
_WORD_END = r"(?![A-Za-z0-9_])"
# F, G and X glue to what follows, as in Spot's lexer, except to a digit
# (Spot reads F1 as a proposition), to "[" that is not "[]" (Spot's bounded
# operators), and F to "alse" (Spot reads False as the constant).
_NO_BRACKET = r"(?![ \t\f\r\n]*\[(?!\]))"


def _pattern(*alternatives: tuple[str, str], skip: str = _SKIP, flags: int = 0) -> re.Pattern[str]:
    """``skip`` then the first alternative that matches, as named groups, or the end of the text."""
    body = "|".join(f"(?P<{kind}>{regex})" for kind, regex in alternatives)
    return re.compile(f"{skip}(?:{body}|(?P<EOF>\\Z))", flags)


@dataclass(frozen=True)
class Syntax:
    """How one tool reads formula text.

    Attributes:
        name: ``smc``, ``spot`` or ``ltlf2dfa``.
        operand: tokens where an operand may start (after whitespace and
            ``#`` comments); the group name is the token kind.
        operator: tokens after a complete operand.
        binary: binary token kind -> ``(level, associativity, operator)``:
            ``right``/``left`` fold pairs, ``chain`` builds one n-ary node
            (``&``, ``|``), ``equal`` one "all operands equal" node.
        prefix: prefix token kind -> constructor.
        constants: atom token kind -> the formula it stands for.
        names: for Spot, the proposition names of its lexer, which compete
            with the other tokens by length (the longer match wins, a tie
            goes to the other token).
        operator_words: words that are operators, never names, in operand
            position (Spot's lexer prefers the operator on a tie).
    """

    name: SyntaxName
    operand: re.Pattern[str]
    operator: re.Pattern[str]
    binary: Mapping[str, tuple[int, Associativity, str]]
    prefix: Mapping[str, Callable[[Formula], Formula]]
    constants: Mapping[str, Formula]
    names: re.Pattern[str] | None = None
    operator_words: frozenset[str] = frozenset()
    skip: re.Pattern[str] = re.compile(_SKIP)


_LAST = fm.WeakNext(fm.FALSE)  # the last step: no next one exists

_SMC = Syntax(
    name="smc",
    operand=_pattern(
        ("TRUE", rf"(?:true|1|T(?i:rue)){_WORD_END}|⊤"),
        ("FALSE", rf"(?:false|0|F(?i:alse)){_WORD_END}|⊥"),
        ("LAST", rf"(?:last|L(?i:ast)){_WORD_END}"),
        ("END", rf"(?:end|E(?i:nd)){_WORD_END}"),
        ("NAME", rf"(?!xor{_WORD_END})[a-z_][a-zA-Z0-9_]*"),
        ("QUOTED", r'"(?:[^"\\\n]|\\["\\])+"'),
        ("NOT", r"[!~¬]"),
        ("NEXT", rf"X[ \t\f\r\n]*\[!\]|X(?![0-9]){_NO_BRACKET}|\(\)|○"),
        # WX glues to an operator letter or a bracket (WXG a), not to a name
        # (Spot reads WXa as one).
        ("WEAK_NEXT", r"WX(?![a-z0-9_])"),
        ("EVENTUALLY", rf"F(?![0-9])(?!(?i:alse)){_NO_BRACKET}|<>|◇"),
        ("ALWAYS", rf"G(?![0-9]){_NO_BRACKET}|\[\]|□"),
        ("LPAR", r"\("),
    ),
    operator=_pattern(
        ("AND", r"&&|&|/\\|∧"),
        ("OR", r"\|\||\||\\/|∨"),
        ("XOR", rf"xor{_WORD_END}|\^"),
        ("IMPLIES", r"->|=>|→"),
        ("EQUIV", r"<->|<=>|↔"),
        ("UNTIL", r"U(?![0-9])"),
        ("RELEASE", r"[RV](?![0-9])"),
        ("WEAK_UNTIL", r"W(?![0-9])"),
        ("STRONG_RELEASE", r"M(?![0-9])"),
        ("RPAR", r"\)"),
    ),
    binary={
        "IMPLIES": (1, "right", "->"), "EQUIV": (1, "right", "<->"),
        "OR": (2, "chain", "|"), "XOR": (3, "left", "xor"), "AND": (4, "chain", "&"),
        "UNTIL": (5, "right", "U"), "RELEASE": (5, "right", "R"),
        "WEAK_UNTIL": (5, "right", "W"), "STRONG_RELEASE": (5, "right", "M"),
    },
    prefix={"NOT": fm.Not, "NEXT": fm.Next, "WEAK_NEXT": fm.WeakNext, "EVENTUALLY": fm.Eventually, "ALWAYS": fm.Always},
    constants={"TRUE": fm.TRUE, "FALSE": fm.FALSE, "LAST": _LAST, "END": fm.FALSE},
)

_SPOT_WS = r"[ \t\n\r]"
_SPOT = Syntax(
    name="spot",
    operand=_pattern(
        ("TRUE", r"1|[tT][rR][uU][eE]"),
        ("FALSE", r"0|[fF][aA][lL][sS][eE]"),
        ("NOT", r"[!~¬]"),
        ("STRONG_NEXT", rf"X{_SPOT_WS}*\[{_SPOT_WS}*!\]|Ⓧ"),
        ("BOUNDED", rf"[XFG]{_SPOT_WS}*\[(?!\])"),
        ("NEXT", r"X|\(\)|○|◯"),
        ("EVENTUALLY", r"F|<>|◇|⋄|♢"),
        ("ALWAYS", r"G|\[\]|□|⬜|◻"),
        ("LPAR", r"\("),
        ("QUOTED", r'"(?:\\.|[^\\"])*"'),
        skip=r"",
        flags=re.DOTALL,
    ),
    operator=_pattern(
        ("AND", r"&&|/\\|∧|∩|&|\*"),
        ("OR", r"\|\||\|(?!-->|->|→|⟶|=>|⇒|⟹)|\+|\\/|∨|∪"),
        ("XOR", r"\^|⊕|xor(?![a-zA-Z0-9_.])"),
        ("IMPLIES", r"-->|->|→|⟶|=>|⇒|⟹"),
        ("EQUIV", r"<-->|<->|↔|<=>|⇔"),
        ("UNTIL", r"U"),
        ("RELEASE", r"[RV]"),
        ("WEAK_UNTIL", r"W"),
        ("STRONG_RELEASE", r"M"),
        ("RPAR", r"\)"),
        skip=r"(?:[ \t\n\r]+|\#[^\n]*)*",
    ),
    binary=_SMC.binary,
    # Spot's LTLf: X is the weak next, X[!] the strong one.
    prefix={"NOT": fm.Not, "NEXT": fm.WeakNext, "STRONG_NEXT": fm.Next, "EVENTUALLY": fm.Eventually,
            "ALWAYS": fm.Always},
    constants={"TRUE": fm.TRUE, "FALSE": fm.FALSE},
    names=re.compile(r"[a-zA-EH-WYZ_.][a-zA-Z0-9_.]*|[FGX][0-9][a-zA-Z0-9_.]*"),
    operator_words=frozenset({"xor", "U", "R", "V", "W", "M", "first_match"}),
    skip=re.compile(r"(?:[ \t\n\r]+|\#[^\n]*)*"),
)

_LTLF2DFA_OP = r"(?=[^a-z]|$)"
_LTLF2DFA = Syntax(
    name="ltlf2dfa",
    operand=_pattern(
        ("FALSE", r"(?i:false)"),
        ("TRUE", r"(?i:true)"),
        ("LAST", r"(?i:last)"),
        ("WEAK_NEXT", rf"WX{_LTLF2DFA_OP}"),
        ("ALWAYS", rf"G{_LTLF2DFA_OP}"),
        ("EVENTUALLY", rf"F{_LTLF2DFA_OP}"),
        ("NEXT", rf"X{_LTLF2DFA_OP}"),
        ("NOT", r"!|~"),
        ("LPAR", r"\("),
        ("NAME", r"[a-z][a-z0-9_]*"),
        skip=r"(?:\s+|\#[^\n]*)*",
    ),
    operator=_pattern(
        ("UNTIL", rf"U{_LTLF2DFA_OP}"),
        ("RELEASE", rf"R{_LTLF2DFA_OP}"),
        ("AND", r"&&|&"),
        ("OR", r"\|\||\|"),
        ("IMPLIES", r"->|=>"),
        ("EQUIV", r"<->|<=>"),
        ("RPAR", r"\)"),
        skip=r"(?:\s+|\#[^\n]*)*",
    ),
    binary={
        "EQUIV": (1, "equal", "<->"), "IMPLIES": (2, "left", "->"),
        "OR": (3, "chain", "|"), "AND": (4, "chain", "&"),
        "UNTIL": (5, "right", "U"), "RELEASE": (6, "right", "R"),
    },
    prefix={"NOT": fm.Not, "NEXT": fm.Next, "WEAK_NEXT": fm.WeakNext, "EVENTUALLY": fm.Eventually, "ALWAYS": fm.Always},
    constants={"TRUE": fm.TRUE, "FALSE": fm.FALSE, "LAST": _LAST},
    skip=re.compile(r"(?:\s+|\#[^\n]*)*"),
)

#: Every syntax by name.
SYNTAXES: dict[str, Syntax] = {s.name: s for s in (_SMC, _SPOT, _LTLF2DFA)}


def syntax_named(name: str) -> Syntax:
    """The syntax called ``name``.

    Raises:
        KeyError: not one of :data:`SYNTAXES`.
    """
    return SYNTAXES[name]
