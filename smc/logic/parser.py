"""Reading LTL tasks and propositional labels with Lark, with errors that point at the problem.

Every formula and label is parsed by Lark's LALR parser from a grammar file
under ``grammars/`` (shipped inside the package): ``ltl.lark`` for smc's
syntax (start symbols ``formula`` and ``label``), ``spot.lark`` and
``ltlf2dfa.lark`` for the tools' syntaxes. What the parse means (which
operator a token is, how a chain groups) is :mod:`smc.logic.syntaxes`.

The grammar's rules are applied as they are reduced (an inline
transformer), so no parse tree is built: each precedence level hands its
whole chain to one callback, ``&``/``|`` chains stay pending until an
enclosing operator needs them (so ``a & (b & (c & ...))`` is built once,
not copied per parenthesis), and nodes are checked against
:data:`MAX_DEPTH` as they are made. LALR parsing is iterative and the
callbacks are too, so no Python recursion limit is raised here.

Lexing is contextual, as Lark's contextual lexer and Spot's lexer are: only
the terminals the parser accepts in its state are tried, which is what
lets ``GFa`` read ``G F a`` and ``a Ub`` read ``a U b``. :class:`_Lexer`
does it with one regular-expression match per token, blanks and comments
included, where Lark's own lexer matches those separately and counts lines
for every token: a megabyte of formula is a few hundred thousand tokens.
The LALR tables are built once and kept in the user's cache directory
(Lark's grammar cache).

Besides the formula, a parse reports *warnings*: text that other LTLf tools
read differently (an unparenthesised ``a -> b -> c``, a proposition spelt
like a keyword), so that a formula moved between tools never silently
changes meaning. Lark's errors become :class:`~smc.errors.ParseError`\\ s
that say what is wrong in the terms of the formula, at the right place.
"""

from __future__ import annotations

import functools
import gc
import hashlib
import os
import re
import threading
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal, cast

import lark
from lark import Lark, Token, Transformer
from lark.common import LexerConf
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken
from lark.lexer import Lexer

from smc.errors import InputError, ParseError
from smc.logic import boolexpr as bx
from smc.logic import formula as fm
from smc.logic.boolexpr import BoolExpr
from smc.logic.formula import Formula
from smc.logic.syntaxes import SYNTAXES, Syntax, SyntaxName

__all__ = [
    "MAX_DEPTH",
    "ParseWarning",
    "Parsed",
    "grammar_text",
    "parse",
    "parse_formula",
    "parse_label",
    "displayable",
]

#: Deepest operator nesting accepted (parentheses alone do not count).
MAX_DEPTH = 1000

_Start = Literal["formula", "label"]
_UPPER_WORD = re.compile(r"[A-Za-z0-9_]*")
# A comment, or a quoted name (which may contain '#') to step over.
_COMMENT = re.compile(r'"(?:[^"\\\n]|\\["\\])+"|#.*')


@dataclass(frozen=True)
class ParseWarning:
    """Text that parses, but that another common LTLf tool reads differently.

    Attributes:
        message: one line saying what differs and how to write it unambiguously.
        file: the file the text came from.
        line: 1-based line of the text concerned.
        column: 1-based column.
    """

    message: str
    file: str
    line: int
    column: int

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.column}: {self.message}"


@dataclass(frozen=True)
class Parsed:
    """A formula and the warnings its text deserves."""

    formula: Formula
    warnings: tuple[ParseWarning, ...] = ()


def grammar_text(syntax: SyntaxName = "smc") -> str:
    """The grammar of ``syntax`` (Lark EBNF), from the installed package or the source checkout.

    Found next to the package's modules (``smc/grammars/`` in the wheel,
    ``grammars/`` beside ``smc/`` in a checkout) rather than through
    :mod:`importlib.resources`, whose import alone costs a command's start
    more than reading the file.
    """
    name = SYNTAXES[syntax].grammar
    package = Path(__file__).resolve().parents[1]
    packaged = package / "grammars" / name
    return (packaged if packaged.is_file() else package.parent / "grammars" / name).read_text(encoding="utf-8")


# -- positions and messages ---------------------------------------------------------------------------------------


def displayable(line: str) -> str:
    """``line`` with control and other unprintable characters shown as U+FFFD.

    One character for one, so a column still points at the same place; the
    error context of a binary file must not send raw control bytes to a
    terminal.
    """
    return "".join(ch if ch.isprintable() or ch == "\t" else "\ufffd" for ch in line)


def _position(text: str, offset: int) -> tuple[int, int]:
    """1-based line and column (in characters) of ``offset``; only "\\n" ends a line, as for the lexer."""
    start = text.rfind("\n", 0, offset) + 1
    return text.count("\n", 0, offset) + 1, offset - start + 1


def _line_text(text: str, offset: int) -> str:
    start = text.rfind("\n", 0, offset) + 1
    end = text.find("\n", offset)
    return displayable(text[start : end if end >= 0 else len(text)].removesuffix("\r"))


def _end_offset(text: str) -> int:
    """The offset just past the last character that is neither blank nor in a comment (0 if none)."""
    offset = end = 0
    for line in text.split("\n"):
        content = _COMMENT.sub(lambda m: m.group() if m.group().startswith('"') else "", line).rstrip()
        if content:
            end = offset + len(content)
        offset += len(line) + 1
    return end


def _offset(token: Token) -> int:
    """Where a token starts (smc's lexer gives every token its offset; Lark's type allows none)."""
    return cast(int, token.start_pos)


class _Failure(Exception):
    """A parse error at an offset, turned into a :class:`ParseError` with line and caret by the entry points."""

    def __init__(self, offset: int, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.offset = offset
        self.message = message
        self.hint = hint


def _unquote(text: str) -> str:
    return re.sub(r"\\(.)", r"\1", text[1:-1], flags=re.DOTALL)


# -- the lexer --------------------------------------------------------------------------------------------------


class _Token(Token):
    """A token that knows its offset only, made at half the cost of Lark's, which also takes lines and columns.

    The position fields it leaves out read ``None`` (Lark's tokens have
    them ``None`` too when unknown); a message works its line and column
    out from the offset.
    """

    __slots__ = ()
    line = column = end_line = end_column = end_pos = None

    def __new__(cls, kind: str, value: str, start: int) -> _Token:  # noqa: D102
        token = str.__new__(cls, value)
        token.type = kind
        token.value = value
        token.start_pos = start
        return token


class _Lexer(Lexer):
    """Lark's contextual lexing, one regular-expression match per token.

    As in Lark's contextual lexer, only the terminals the parser accepts in
    its current state are tried, first to last in Lark's order (priority,
    then length), so a grammar reads the same with either. The blanks and
    comments to skip are the head of each state's expression, so a token is
    one match, and a token carries its offset only: lines and columns are
    worked out for a message, not for every token.
    """

    __future_interface__ = 2
    #: Terminals after which the lexer still reads an operand (Spot's lexer, after a constant).
    operand_after: frozenset[str] = frozenset()

    def __init__(self, conf: LexerConf) -> None:
        self.terminals = {t.name: t for t in conf.terminals}
        self.skip = "(?:" + "|".join(self.terminals[name].pattern.to_regexp() for name in conf.ignore) + ")*"
        self._by_accepted: dict[frozenset[str], re.Pattern[str]] = {}
        self._by_state: dict[int, re.Pattern[str]] = {}

    def scanner(self, accepted: object) -> re.Pattern[str]:
        """The expression that skips blanks and comments, then matches one of ``accepted`` (group ``_END`` at the end)."""
        key = frozenset(name for name in accepted if name in self.terminals)  # type: ignore[attr-defined]
        found = self._by_accepted.get(key)
        if found is None:
            ordered = sorted((self.terminals[name] for name in key),
                             key=lambda t: (-t.priority, -t.pattern.max_width, -len(t.pattern.value), t.name))
            body = "|".join(f"(?P<{t.name}>{t.pattern.to_regexp()})" for t in ordered)
            found = self._by_accepted[key] = re.compile(f"{self.skip}(?:{body}|(?P<_END>\\Z))")
        return found

    def lex(self, lexer_state: Any, parser_state: Any) -> Iterator[Token]:
        text: str = lexer_state.text.text
        states = parser_state.parse_conf.states
        by_state = self._by_state
        operand_after = self.operand_after
        position = 0
        state_stack = parser_state.state_stack
        new = str.__new__
        while True:
            state = state_stack[-1]
            scanner = by_state.get(state)
            if scanner is None:
                scanner = by_state[state] = self.scanner(states[state])
            match = scanner.match(text, position)
            if match is None:
                raise self._unexpected(text, position, states[state], parser_state)
            kind: str = match.lastgroup  # type: ignore[assignment]  # every alternative is a named group
            if kind == "_END":
                return
            start, position = match.span(kind)
            value = text[start:position]
            token = new(_Token, value)  # _Token(kind, value, start), without the call
            token.type = kind
            token.value = value
            token.start_pos = start
            yield token
            if kind in operand_after:
                glued = self._glued_name(text, position, parser_state)
                if glued is not None:
                    yield glued

    def _unexpected(self, text: str, position: int, accepted: object, parser_state: Any) -> UnexpectedCharacters:
        start = re.compile(self.skip).match(text, position).end()  # type: ignore[union-attr]
        allowed = {name for name in accepted if name in self.terminals}  # type: ignore[attr-defined]
        return UnexpectedCharacters(text, start, *_position(text, start), allowed=allowed, state=parser_state)

    def _glued_name(self, text: str, position: int, parser_state: Any) -> Token | None:
        """The name that Spot's lexer, still reading an operand, finds where an operator would be lexed (else ``None``)."""
        name = self.scanner({"NAME"}).match(text, position)
        if name is None or name.lastgroup != "NAME":
            return None
        operator = self.scanner(parser_state.parse_conf.states[parser_state.position]).match(text, position)
        if operator is not None and operator.lastgroup != "_END" and operator.end() >= name.end():
            return None
        return _Token("NAME", name.group("NAME"), name.start("NAME"))


class _SpotLexer(_Lexer):
    """Spot's lexer: just after a constant it still reads an operand, so ``true Ub`` is a name ``Ub`` there."""

    operand_after = frozenset({"TRUE", "FALSE"})


# -- building formulas as rules are reduced ---------------------------------------------------------------------


class _Chain:
    """An ``&``/``|`` chain read but not built yet.

    Formulas flatten ``&`` and ``|``, so building ``a & (b & (c & ...))``
    one parenthesis at a time would copy the growing operand tuple at every
    level: quadratic. A chain's parts may be chains of the same operator
    (through parentheses); the node is built once, when an enclosing
    operator or the end of the input needs it.
    """

    __slots__ = ("op", "parts", "token", "nested")

    def __init__(self, op: str, parts: list[Any], token: Token, nested: bool) -> None:
        self.op = op
        self.parts = parts
        self.token = token
        self.nested = nested  # whether a part is a chain


def _chain_operands(chain: _Chain) -> list[Formula]:
    """The operands of a chain: its parts, and their parts where they are chains of the same operator."""
    operands: list[Formula] = []
    stack: list[Any] = [chain]
    while stack:  # iterative: chains nest as deep as their parentheses
        item = stack.pop()
        if item.__class__ is _Chain and item.op == chain.op:
            stack.extend(reversed(item.parts))
        else:
            operands.append(item)
    return operands


class _Folded:
    """A chain folded into its node, whose grouping warning waits for the next looser level.

    ltlf2dfa splits one chain of Spot's over two precedence levels (``->``
    under ``<->``, ``R`` under ``U``); the warning is about the chain as a
    whole, so the tighter level hands its operators up with its node.
    """

    __slots__ = ("node", "operators")

    def __init__(self, node: Formula, operators: list[Token]) -> None:
        self.node = node
        self.operators = operators


class _Builder(Transformer[Token, Any]):
    """The grammar rules' callbacks: :class:`Formula` and :class:`BoolExpr` nodes, and the warnings.

    One instance per syntax, bound to its parser; :meth:`start` readies it
    for one parse (the caller holds the parser's lock).
    """

    def __init__(self, syntax: Syntax) -> None:
        super().__init__()
        self.syntax = syntax
        self.binary: Mapping[str, str] = syntax.binary
        self.prefix: Mapping[str, str] = syntax.prefix
        self.constants: Mapping[str, Formula] = syntax.constants
        folds = {"right": self.fold_right, "left": self.fold_left, "chain": self.chain, "equal": self.all_equal}
        for rule, grouping in syntax.levels.items():
            setattr(self, rule, self.deferred(folds[grouping]) if rule in syntax.part_levels else folds[grouping])
        self.notes: list[tuple[int, str]] = []
        self.names: dict[str, Formula] = {}

    @staticmethod
    def deferred(fold: Any) -> Any:
        """``fold`` for a level whose chain goes on at the next looser level (see :class:`_Folded`)."""

        def folded(children: list[Any]) -> _Folded:
            return _Folded(fold(children, warn=False), children[1::2])

        return folded

    def start(self) -> None:
        """Forget the previous parse's names and warnings."""
        self.notes = []
        self.names = {}

    def built(self, value: Any) -> Formula:
        """The node for a value: itself, or a pending chain built now."""
        if value.__class__ is not _Chain:
            if value.__class__ is _Folded:
                self.warn(value.operators)
                return value.node
            return value
        operands = _chain_operands(value) if value.nested else value.parts
        node = fm.And(*operands) if value.op == "&" else fm.Or(*operands)
        return self.checked(node, value.token)

    @staticmethod
    def checked(node: Formula, token: Token) -> Formula:
        if node.depth > MAX_DEPTH + 1:  # depth counts the proposition too
            raise _Failure(_offset(token),
                           f"formula nested more than {MAX_DEPTH} operators deep (the subformula marked is)")
        return node

    # atoms

    def constant(self, children: list[Token]) -> Formula:
        (token,) = children
        if token.type == "LAST" or token.type == "END":
            self.notes.append((_offset(token), _keyword_message(token.type, token.value)))
        return self.constants[token.type]

    def proposition(self, children: list[Token]) -> Formula:
        (token,) = children
        name: str = token.value
        node = self.names.get(name)
        if node is None:
            # The grammar's names are never empty and hold no line break, which fm.prop checks.
            node = self.names[name] = Formula("ap", (), name)
            if name.lower() in _KEYWORDS:
                message = _name_message(name, self.syntax.name)
                if message is not None:
                    self.notes.append((_offset(token), message))
        return node

    def quoted(self, children: list[Token]) -> Formula:
        (token,) = children
        return fm.prop(_quoted_name(token))

    # operators

    def prefixed(self, children: list[Any]) -> Formula:
        token, operand = children
        if operand.__class__ is _Chain or operand.__class__ is _Folded:
            operand = self.built(operand)
        node = Formula(self.prefix[token.type], (operand,))
        return self.checked(node, token) if node.depth > MAX_DEPTH + 1 else node

    def chain(self, children: list[Any]) -> _Chain:
        """``a & b & ...`` or ``a | b | ...``, pending (see :class:`_Chain`)."""
        token = children[1]
        op = self.binary[token.type]
        parts = children[::2]
        nested = False
        for i, part in enumerate(parts):
            if part.__class__ is _Chain:
                if part.op == op:
                    nested = True
                else:
                    parts[i] = self.built(part)
            elif part.__class__ is _Folded:
                parts[i] = self.built(part)
        return _Chain(op, parts, token, nested)

    def fold_right(self, children: list[Any], warn: bool = True) -> Formula:
        """``a OP b OP c`` as ``a OP (b OP c)``: ``->``, ``<->`` and ``U R W M`` in Spot's precedence."""
        operands, operators = self.level(children, warn)
        binary, checked = self.binary, self.checked
        node = operands[-1]
        for left, token in zip(reversed(operands[:-1]), reversed(operators), strict=True):
            node = Formula(binary[token.type], (left, node))
            if node.depth > MAX_DEPTH + 1:
                checked(node, token)
        return node

    def fold_left(self, children: list[Any], warn: bool = True) -> Formula:
        """``a OP b OP c`` as ``(a OP b) OP c``: ``xor``, and ltlf2dfa's ``->``."""
        operands, operators = self.level(children, warn)
        node = operands[0]
        for right, token in zip(operands[1:], operators, strict=True):
            node = self.checked(Formula(self.binary[token.type], (node, right)), token)
        return node

    def all_equal(self, children: list[Any], warn: bool = True) -> Formula:
        """ltlf2dfa's ``a <-> b <-> c``: all operands equal (plain equivalence for two)."""
        operands, operators = self.level(children, warn)
        if len(operands) == 2:
            node = fm.Equiv(*operands)
        else:
            node = fm.Or(fm.And(*operands), fm.And(*(fm.Not(x) for x in operands)))
        return self.checked(node, operators[0])

    def level(self, children: list[Any], warn: bool) -> tuple[list[Formula], list[Token]]:
        """The operands (built) and operators of one level's chain, warned about (if ``warn``) where other tools group it differently."""
        operators: list[Token] = children[1::2]
        operands = children[::2]
        chained = operators
        for i, operand in enumerate(operands):
            if operand.__class__ is _Folded and _family(operand.operators[0]) == _family(operators[0]):
                chained = chained + operand.operators  # a tighter level's part of the same chain
                operands[i] = operand.node
            elif operand.__class__ is _Chain or operand.__class__ is _Folded:
                operands[i] = self.built(operand)
        if warn:
            self.warn(operators if chained is operators else sorted(chained, key=_offset))
        return operands, operators

    def warn(self, operators: list[Token]) -> None:
        """Warn about one unparenthesised chain (its operators in order) if other tools group it differently."""
        if len(operators) > 1:
            kinds = [token.type for token in operators]
            if all(kind in _SPELLING for kind in kinds):
                message = _grouping_message(kinds)
                if message is not None:
                    self.notes.append((_offset(operators[1]), message))

    def group(self, children: list[Any]) -> Any:
        """A parenthesised formula: a chain's end for the warnings (``&``/``|`` chains link through it)."""
        (value,) = children
        return self.built(value) if value.__class__ is _Folded else value

    # labels: ! & | ( ) true false, names and @p

    def label(self, children: list[Any]) -> BoolExpr:
        return _flat("|", children[::2])

    def lconjunction(self, children: list[Any]) -> BoolExpr:
        return _flat("&", children[::2])

    def lnot(self, children: list[Any]) -> BoolExpr:
        return BoolExpr("!", (children[1],))

    def lconstant(self, children: list[Token]) -> BoolExpr:
        return bx.B_TRUE if children[0].type == "LTRUE" else bx.B_FALSE

    def lproposition(self, children: list[Token]) -> BoolExpr:
        return bx.var(children[0].value)

    def lquoted(self, children: list[Token]) -> BoolExpr:
        return bx.var(_quoted_name(children[0]))

    def constraint(self, children: list[Token]) -> BoolExpr:
        name = children[0].value[1:]
        return bx.constraint(_unquote(name) if name.startswith('"') else name)


def _flat(op: str, operands: list[BoolExpr]) -> BoolExpr:
    return BoolExpr(op, tuple(part for e in operands for part in (e.args if e.op == op else (e,))))


def _quoted_name(token: Token) -> str:
    name = _unquote(token.value)
    if not name:
        raise _Failure(_offset(token), "empty quoted proposition")
    if "\n" in name:
        raise _Failure(_offset(token), "a proposition name cannot contain a line break")
    return name


# -- warnings -----------------------------------------------------------------------------------------------------


def _keyword_message(kind: str, word: str) -> str:
    """The warning for ``last`` or ``end``, keywords that mean something else in another tool."""
    if kind == "LAST":
        return (f"'{word}' is read as the last step (WX false), as ltlf2dfa and flloat read it; "
                f"Spot reads a proposition called {word} (quote it, \"{word}\", for one)")
    return (f"'{word}' is flloat's keyword for the end of the trace, false at every step of a "
            f"non-empty trace; write 'last' for the last step, or quote it (\"{word}\") for a proposition")


#: What a name spelt like a keyword of another tool is, in lower case.
_KEYWORDS = frozenset({"true", "false", "last", "end"})


def _name_message(name: str, syntax: SyntaxName) -> str | None:
    """The warning for a proposition spelt like a keyword (ignoring case) of another tool, if it is."""
    lowered = name.lower()
    if lowered in ("true", "false") and syntax == "smc":
        return (f"'{name}' is a proposition here, but Spot and ltlf2dfa read it as the constant "
                f"{lowered}: write {lowered}, or quote it (\"{name}\") to keep the proposition")
    if lowered == "last":
        return (f"'{name}' is a proposition here, but ltlf2dfa and flloat read it as the last "
                f"step: quote it (\"{name}\") to keep the proposition, or write WX false")
    if lowered == "end":
        return (f"'{name}' is a proposition here, but flloat reads it as the end of the trace: "
                f"quote it (\"{name}\") to keep the proposition")
    return None


def _family(token: Token) -> bool:
    """Whether an operator is ``->``/``<->`` (the other chains that may be warned about are of ``U R W M``)."""
    return token.type in ("IMPLIES", "EQUIV")


_SPELLING = {"IMPLIES": "->", "EQUIV": "<->", "UNTIL": "U", "RELEASE": "R", "WEAK_UNTIL": "W", "STRONG_RELEASE": "M"}


def _fold_right(parts: list[str], ops: list[str]) -> str:
    text = parts[-1]
    for part, op in zip(reversed(parts[:-1]), reversed(ops), strict=True):
        text = f"{_wrap(part)} {op} {_wrap(text)}"
    return text


def _fold_left(parts: list[str], ops: list[str]) -> str:
    text = parts[0]
    for part, op in zip(parts[1:], ops, strict=True):
        text = f"{_wrap(text)} {op} {_wrap(part)}"
    return text


def _wrap(text: str) -> str:
    return f"({text})" if " " in text else text


def _split(parts: list[str], ops: list[str], at: str) -> list[tuple[list[str], list[str]]]:
    """Split a chain ``parts[0] ops[0] parts[1] ...`` at every ``at``."""
    groups: list[tuple[list[str], list[str]]] = [([parts[0]], [])]
    for part, op in zip(parts[1:], ops, strict=True):
        if op == at:
            groups.append(([part], []))
        else:
            groups[-1][0].append(part)
            groups[-1][1].append(op)
    return groups


def _ltlf2dfa_reading(ops: list[str]) -> str | None:
    """How ltlf2dfa (and flloat) group a chain of these operators, or ``None`` if they cannot read it."""
    parts = [f"f{i + 1}" for i in range(len(ops) + 1)]
    if set(ops) <= {"->", "<->"}:
        segments = [_fold_left(p, o) for p, o in _split(parts, ops, "<->")]
        if len(segments) == 1:
            return segments[0]
        if len(segments) == 2:
            return f"{_wrap(segments[0])} <-> {_wrap(segments[1])}"
        return "all of " + ", ".join(_wrap(s) for s in segments) + " equal"
    if set(ops) <= {"U", "R"}:
        segments = [_fold_right(p, o) for p, o in _split(parts, ops, "U")]
        return _fold_right(segments, ["U"] * (len(segments) - 1))
    return None


def _grouping_message(kinds: list[str]) -> str | None:
    """The warning for an unparenthesised chain that Spot (and smc) and ltlf2dfa group differently."""
    ops = [_SPELLING[k] for k in kinds]
    parts = [f"f{i + 1}" for i in range(len(ops) + 1)]
    spot = _fold_right(parts, ops)
    theirs = _ltlf2dfa_reading(ops)
    if theirs is None or theirs == spot:
        return None
    chain = " ".join(p + (f" {o}" if i < len(ops) else "") for i, (p, o) in enumerate(zip(parts, ops + [""])))
    if len(ops) > 5:
        return (f"this chain of {len(ops) + 1} operands joined by {' and '.join(sorted(set(ops)))} groups "
                "differently in Spot and ltlf2dfa; add parentheses")
    return (f"'{chain}' groups differently in other tools: Spot (and smc's default syntax) reads {spot}, "
            f"ltlf2dfa and flloat read {theirs}; add parentheses")


# -- the parsers, and what their errors mean -----------------------------------------------------------------------


def _cache_file(syntax: Syntax, grammar: str) -> str | bool:
    """Where Lark keeps the LALR tables of ``grammar``: the user's cache directory, else Lark's temporary one.

    Lark checks the file against the grammar and its options before using
    it, so a stale or foreign file is rebuilt, never trusted; the name only
    keeps versions of smc from overwriting each other's.
    """
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    digest = hashlib.sha256(f"{grammar}\0{lark.__version__}".encode()).hexdigest()[:16]
    folder = os.path.join(base, "smc")
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        return True
    if not os.access(folder, os.W_OK):
        return True
    return os.path.join(folder, f"lark-{syntax.name}-{digest}.cache")


class _Reader:
    """One syntax's Lark parser, its callbacks, and the analysis of its errors."""

    def __init__(self, syntax: Syntax) -> None:
        self.syntax = syntax
        self.builder = _Builder(syntax)
        grammar = grammar_text(syntax.name)
        self.starts: tuple[_Start, ...] = ("formula", "label") if syntax.name == "smc" else ("formula",)
        self.lark = Lark(
            grammar, parser="lalr", lexer=_SpotLexer if syntax.operand_after_constant else _Lexer,
            start=list(self.starts), transformer=self.builder, maybe_placeholders=False,
            cache=_cache_file(syntax, grammar),
        )
        self.lexer: _Lexer = self.lark.parser.lexer
        self.lock = threading.Lock()

    def read(self, text: str, start: _Start) -> tuple[Any, list[tuple[int, str]]]:
        """The formula (or label) of ``text`` and its warnings as (offset, message).

        Raises:
            _Failure: ``text`` does not parse.
        """
        with self.lock:
            self.builder.start()
            # Nodes form no cycles, so the cyclic garbage collector has nothing
            # to find during a parse, but would walk every young node again and
            # again (a third of the time of a big formula of distinct parts).
            collecting = gc.isenabled()
            gc.disable()
            try:
                value: Any = self.lark.parse(text, start=start)
                if start == "formula":
                    value = self.builder.built(value)
            except UnexpectedInput as error:
                raise self.failure(text, start, error) from None
            finally:
                if collecting:
                    gc.enable()
            return value, self.builder.notes

    # errors

    @functools.cached_property
    def sides(self) -> dict[_Start, tuple[re.Pattern[str], re.Pattern[str]]]:
        """Per start symbol, the tokens that may start an operand and those that may follow one."""
        table = self.lark.parser.parser._parse_table  # noqa: SLF001 - the LALR tables Lark built
        rules: dict[str, list[Any]] = {}
        for rule in self.lark.rules:
            rules.setdefault(rule.origin.name, []).append(rule)
        sides = {}
        for start in self.starts:
            operand = {name for name in table.states[table.start_states[start]] if name.isupper()}
            terminals: set[str] = set()
            seen, todo = {start}, [start]
            while todo:
                for rule in rules.get(todo.pop(), ()):
                    for symbol in rule.expansion:
                        if symbol.is_term:
                            terminals.add(symbol.name)
                        elif symbol.name not in seen:
                            seen.add(symbol.name)
                            todo.append(symbol.name)
            sides[start] = (self.lexer.scanner(operand), self.lexer.scanner(terminals - operand))
        return sides

    def token_at(self, start: _Start, text: str, offset: int, operand: bool) -> tuple[str, str] | None:
        """The token (kind, text) of the operand side or the operator side found at ``offset``, if any."""
        match = self.sides[start][0 if operand else 1].match(text, offset)
        if match is None or match.lastgroup == "_END":
            return None
        kind: str = match.lastgroup  # type: ignore[assignment]
        return kind, match.group(kind)

    def failure(self, text: str, start: _Start, error: UnexpectedInput) -> _Failure:
        """What a Lark error means for a formula (or label), and where."""
        noun = "formula" if start == "formula" else "label"
        if isinstance(error, UnexpectedCharacters):
            operand = "LPAR" in (error.allowed or ())
            offset = cast(int, error.pos_in_stream)  # Lark types it loosely; its lexer error sets it
            return self.bad_operand(text, start, offset) if operand else self.bad_operator(text, start, offset)
        assert isinstance(error, (UnexpectedToken, UnexpectedEOF))
        operand = "LPAR" in error.expected
        token = error.token
        if isinstance(error, UnexpectedEOF) or token.type == "$END":
            if not _COMMENT.sub("", text).strip():
                return _Failure(0, f"empty {noun}: expected a formula")
            if operand:
                return _Failure(_end_offset(text), f"unexpected end of {noun}: expected an operand",
                                hint="an operator is missing its right operand")
            return _Failure(_end_offset(text), "unbalanced parentheses: missing ')'")
        offset = _offset(token)
        if token.type == "RPAR" and not operand:
            return _Failure(offset, "unbalanced parentheses: unexpected ')'")
        return self.bad_operand(text, start, offset) if operand else self.bad_operator(text, start, offset)

    def bad_operand(self, text: str, start: _Start, offset: int) -> _Failure:
        """Why no operand can start at ``offset``."""
        operator = self.token_at(start, text, offset, operand=False)
        if operator is not None:
            word = operator[1]
            if word.isalpha() and not _UPPER_WORD.match(text, offset + len(word)).group():  # type: ignore[union-attr]
                return _Failure(offset, f"'{word}' is an operator and cannot stand here as a proposition",
                                hint=f'to use a proposition called {word}, quote it: "{word}"')
            return _Failure(offset, f"missing operand before '{word}'")
        return _unexpected_text(text, offset, self.syntax)

    def bad_operator(self, text: str, start: _Start, offset: int) -> _Failure:
        """Why nothing that may follow an operand starts at ``offset``."""
        operand = self.token_at(start, text, offset, operand=True)
        if start == "label":
            shown = re.match(r"[^ \t\f\r\n]*", text[offset:]).group() or text[offset : offset + 1]  # type: ignore[union-attr]
            if operand is not None or re.match(r"[A-Z]", shown):
                return _Failure(offset, f"unexpected '{shown}' in a label",
                                hint="labels use only ! & | ( ) true false, names and @p")
        elif operand is not None:
            return _Failure(offset, f"unexpected '{operand[1]}' after a complete formula",
                            hint="a task holds one formula: join its parts with an operator such as '&'")
        return _unexpected_text(text, offset, self.syntax)


def _unexpected_text(text: str, offset: int, syntax: Syntax) -> _Failure:
    """An error for text that is no token at all: a capitalised word, a bad character, an open quote."""
    char = text[offset : offset + 1]
    if re.match(r"[XFG][ \t\f\r\n]*\[", text[offset : offset + 40]):
        return _Failure(offset, "bounded operators (X[n], F[n..m], G[n..m]) are not supported",
                        hint="write the X operators out: X[2] a is X X a")
    if char.isalpha() and char.isascii() or char == "_":
        start = offset
        while start > 0 and text[start - 1] in "FGX":  # glued operator letters belong to the word
            start -= 1
        word = text[start:offset] + _UPPER_WORD.match(text, offset).group()  # type: ignore[union-attr]
        hint = (
            f'proposition names start with a lower-case letter; quote any other name ("{word}")'
            if syntax.name == "smc" else f'quote a name that {syntax.name} does not read as one ("{word}")'
        )
        if re.fullmatch(r"[FGX][0-9].*", word):
            hint = (f"Spot reads {word} as a proposition, smc could read {word[0]} {word[1:]}: write "
                    f"{word[0]} ({word[1:]}) or quote the name (\"{word}\")")
        return _Failure(start, f"'{word}' is neither an operator nor a proposition", hint=hint)
    if char == '"':
        return _Failure(offset, "unterminated or empty quoted proposition")
    if not char:
        return _Failure(offset, "unexpected end of formula")
    return _Failure(offset, f"unexpected character {char!r}")


@functools.cache
def _reader(syntax: SyntaxName) -> _Reader:
    return _Reader(SYNTAXES[syntax])


# -- entry points ---------------------------------------------------------------------------------------------------


def _error(text: str, file: str, failure: _Failure) -> ParseError:
    line, column = _position(text, failure.offset)
    return ParseError(failure.message, file=file, line=line, column=column,
                      source_line=_line_text(text, failure.offset), hint=failure.hint)


def parse(text: str, file: str = "<string>", *, syntax: SyntaxName = "smc") -> Parsed:
    """Parse one LTL formula written in ``syntax``, with the warnings its text deserves.

    Args:
        text: the formula; may span lines and carry ``#`` comments.
        file: the name used in errors and warnings.
        syntax: ``smc`` (the default), ``spot`` or ``ltlf2dfa``; see
            :mod:`smc.logic.syntaxes`.

    Raises:
        ParseError: with file, line, column and a caret-ready source line.
        InputError: an unknown syntax.

    Example:
        >>> parse("a -> b -> c").warnings[0].message.startswith("'f1 -> f2 -> f3' groups differently")
        True
    """
    if syntax not in SYNTAXES:
        raise InputError(f"unknown syntax {syntax!r}; expected one of {', '.join(SYNTAXES)}", file=file)
    try:
        formula, notes = _reader(syntax).read(text, "formula")
    except _Failure as failure:
        raise _error(text, file, failure) from None
    warnings = tuple(ParseWarning(message, file, *_position(text, offset)) for offset, message in sorted(notes))
    return Parsed(formula, warnings)


def parse_formula(text: str, file: str = "<string>", *, syntax: SyntaxName = "smc") -> Formula:
    """Parse one LTL formula (see :func:`parse`, whose warnings this drops).

    Example:
        >>> str(parse_formula("F (coffee & X F office) & G !decoration"))
        'F (coffee & X F office) & G !decoration'
        >>> str(parse_formula("GFa"))
        'G F a'
    """
    return parse(text, file, syntax=syntax).formula


def parse_label(text: str, file: str = "<string>") -> BoolExpr:
    """Parse a propositional label or skill expression (``@p`` is a constraint primitive)."""
    try:
        label, _ = _reader("smc").read(text, "label")
    except _Failure as failure:
        raise _error(text, file, failure) from None
    return label
