"""Reading LTL tasks and propositional labels, with errors that point at the problem.

One operator-precedence (shunting-yard) loop reads every syntax of
:mod:`smc.logic.syntaxes`: a regular expression per position (where an
operand may start, after a complete operand) gives the next token, and two
explicit stacks hold operands and pending operators, so neither deep
parentheses nor long chains cost Python recursion, and the work is one step
per token. ``&`` and ``|`` chains are built once, when complete, not one
copy per operand. Default-syntax text with nothing to warn about or refuse,
which is what big generated formulas are, first takes a faster road with no
positions (:func:`_fast_formula`: words cut at C speed, one loop, nodes
made once per parse); anything else on that road hands the text to the
general loop, so every message comes from one place.

The grammar of the default syntax is also written down in
``grammars/ltl.lark`` (shipped inside the package), which the tests hold
this parser to. Formulas nested more than :data:`MAX_DEPTH` operators deep
are refused with a clean error, because every later stage walks the syntax
tree.

Besides the formula, a parse reports *warnings*: text that other LTLf tools
read differently (an unparenthesised ``a -> b -> c``, a proposition spelt
like a keyword), so that a formula moved between tools never silently
changes meaning.
"""

from __future__ import annotations

import gc
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from smc.errors import InputError, ParseError
from smc.logic import boolexpr as bx
from smc.logic import formula as fm
from smc.logic.boolexpr import BoolExpr
from smc.logic.formula import Formula
from smc.logic.syntaxes import LEVEL_PREFIX, SYNTAXES, Syntax, SyntaxName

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

_UPPER_WORD = re.compile(r"[A-Za-z0-9_]*")
# A comment, or a quoted name (which may contain '#') to step over.
_COMMENT = re.compile(r'"(?:[^"\\\n]|\\["\\])+"|#.*')
_DESCRIPTIONS = {
    "AND": "'&'", "OR": "'|'", "XOR": "'xor'", "IMPLIES": "'->'", "EQUIV": "'<->'", "NOT": "'!'",
    "UNTIL": "'U'", "RELEASE": "'R'", "WEAK_UNTIL": "'W'", "STRONG_RELEASE": "'M'", "NEXT": "'X'",
    "STRONG_NEXT": "'X[!]'", "WEAK_NEXT": "'WX'", "EVENTUALLY": "'F'", "ALWAYS": "'G'", "RPAR": "')'",
}
_OPERATOR_LETTERS = {"UNTIL", "RELEASE", "WEAK_UNTIL", "STRONG_RELEASE"}
_IMPLICATION = {"IMPLIES", "EQUIV"}
_TEMPORAL = {"UNTIL", "RELEASE", "WEAK_UNTIL", "STRONG_RELEASE"}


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


def grammar_text() -> str:
    """The grammar of the default syntax (Lark EBNF), from the installed package or the source checkout."""
    packaged = resources.files("smc").joinpath("grammars/ltl.lark")
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    checkout = Path(__file__).resolve().parents[2] / "grammars" / "ltl.lark"
    return checkout.read_text(encoding="utf-8")


# -- positions and messages ---------------------------------------------------------------------------------------


def _lines(text: str) -> list[str]:
    # Only "\n" ends a line (str.splitlines would also split at form feeds,
    # lone "\r", U+2028, ..., and the caret would then sit under the wrong text).
    return [line.removesuffix("\r") for line in text.split("\n")]


def displayable(line: str) -> str:
    """``line`` with control and other unprintable characters shown as U+FFFD.

    One character for one, so a column still points at the same place; the
    error context of a binary file must not send raw control bytes to a
    terminal.
    """
    return "".join(ch if ch.isprintable() or ch == "\t" else "\ufffd" for ch in line)


def _position(text: str, offset: int) -> tuple[int, int]:
    """1-based line and column (in characters) of ``offset``."""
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


class _Failure(Exception):
    """A parse error at an offset, turned into a :class:`ParseError` with line and caret by :func:`parse`."""

    def __init__(self, offset: int, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.offset = offset
        self.message = message
        self.hint = hint


def _unquote(text: str) -> str:
    return re.sub(r"\\(.)", r"\1", text[1:-1], flags=re.DOTALL)


# -- pending chains -------------------------------------------------------------------------------------------------


class _Chain:
    """An ``&``/``|`` (or "all equal") chain read but not built yet.

    Formulas flatten ``&`` and ``|``, so building ``a | b | c | ...`` or
    ``a & (b & (c & ...))`` one binary step at a time would copy the growing
    operand tuple at every step: quadratic, hours for a 1 MB formula. Steps
    of one operator are linked instead (also through parentheses, except
    for "all equal", whose meaning grouping changes) and the node is built
    once, when an enclosing operator or the end of the input needs it.
    """

    __slots__ = ("op", "parts", "offset")

    def __init__(self, op: str, left: Any, right: Any, offset: int) -> None:
        self.op = op
        self.offset = offset
        self.parts: tuple[Any, Any] = (left, right)


def _flatten(chain: _Chain) -> list[Any]:
    """The operands of a chain: its parts, and their parts where they are chains of the same operator."""
    operands: list = []
    stack: list = [chain]
    while stack:  # iterative: left-nested chains nest as deep as they are long
        item = stack.pop()
        if isinstance(item, _Chain) and item.op == chain.op:
            stack.extend(reversed(item.parts))
        else:
            operands.append(item)
    return operands


# -- the formula parser ---------------------------------------------------------------------------------------------


class _Tokens:
    """A formula's tokens: their kinds and texts, ending with ``EOF``, and where each starts."""

    __slots__ = ("kinds", "words", "starts")

    def __init__(self, kinds: list[str], words: list[str], starts: list[int]) -> None:
        self.kinds = kinds
        self.words = words
        self.starts = starts

    def start(self, index: int) -> int:
        """The offset of token ``index`` in the text."""
        return self.starts[index]


# -- the fast path: the default syntax, read with no positions ----------------------------------------------------

# The default syntax's tokens wherever they stand: no two of them compete for
# the same text except as the position-aware lexer resolves it, so where a
# token cannot stand where it is found, the fast path gives up and the text
# is read by position (below).
_FAST_TOKEN = re.compile(
    r"(?:true|false|last|end|xor)(?![A-Za-z0-9_])|[a-z_][a-zA-Z0-9_]*|\"(?:[^\"\\\n]|\\[\"\\])+\""
    r"|(?:T(?i:rue)|F(?i:alse)|L(?i:ast)|E(?i:nd))(?![A-Za-z0-9_])|X[ \t\f\r\n]*\[!\]|WX(?![a-z0-9_])"
    r"|F(?![0-9])(?!(?i:alse))(?![ \t\f\r\n]*\[(?!\]))|[GX](?![0-9])(?![ \t\f\r\n]*\[(?!\]))|[URVWM](?![0-9])"
    r"|<->|<=>|->|=>|&&|\|\||/\\|\\/|\(\)|<>|\[\]|[01](?![A-Za-z0-9_])|[&|!~¬()^∧∨→↔○◇□⊤⊥]"
)
_FAST_KINDS = {
    "true": "TRUE", "1": "TRUE", "⊤": "TRUE", "false": "FALSE", "0": "FALSE", "⊥": "FALSE",
    "xor": "XOR", "^": "XOR", "!": "NOT", "~": "NOT", "¬": "NOT", "X": "NEXT", "()": "NEXT",
    "○": "NEXT", "WX": "WEAK_NEXT", "F": "EVENTUALLY", "<>": "EVENTUALLY", "◇": "EVENTUALLY", "G": "ALWAYS",
    "[]": "ALWAYS", "□": "ALWAYS", "&": "AND", "&&": "AND", "/\\": "AND", "∧": "AND",
    "|": "OR", "||": "OR", "\\/": "OR", "∨": "OR", "->": "IMPLIES", "=>": "IMPLIES", "→": "IMPLIES",
    "<->": "EQUIV", "<=>": "EQUIV", "↔": "EQUIV", "U": "UNTIL", "R": "RELEASE", "V": "RELEASE",
    "W": "WEAK_UNTIL", "M": "STRONG_RELEASE",
}
_SMC = SYNTAXES["smc"]
# word -> what it is where an operand may start, and after one.
_FAST_PREFIX = {w: _SMC.prefix[k](fm.TRUE).op for w, k in _FAST_KINDS.items() if k in _SMC.prefix}
_FAST_CONSTANTS = {w: _SMC.constants[k] for w, k in _FAST_KINDS.items() if k in ("TRUE", "FALSE")}
_FAST_BINARY = {w: _SMC.binary[k][::2] for w, k in _FAST_KINDS.items() if k in _SMC.binary}
# The levels of the default syntax's binary operators: & and | (chains),
# xor (folds to the left), and the right-folding -> <-> and U R W M, whose
# unparenthesised chains may deserve a warning.
_AND_LEVEL, _OR_LEVEL, _XOR_LEVEL = _SMC.binary["AND"][0], _SMC.binary["OR"][0], _SMC.binary["XOR"][0]
_IMPLICATION_LEVEL = _SMC.binary["IMPLIES"][0]
#: Parentheses nested deeper than this send the text to the general path,
#: whose pending chains keep ``a & (b & (c & ...))`` linear.
_FAST_NESTING = 64
_BLANK_CHARS = " \t\f\r\n"
# Tokens made of symbols, which never glue to a name inside a token: the
# several-character ones in the order the token pattern tries them, then the
# one-character ones. Spacing them out leaves blanks between all tokens but
# glued letters (GFa, Xb): str.split finds the words at C speed.
_SYMBOLS = ("<->", "<=>", "->", "=>", "&&", "||", "/\\", "\\/", "()", "<>")
_LONE_SYMBOLS = "&|()^∧∨→↔⊤⊥"
_PLACEHOLDERS = tuple(chr(0xE000 + i) for i in range(len(_SYMBOLS)))  # private-use characters
# What no token holds: the placeholders, and the white space str.split would
# take for a blank that smc's syntax does not.
_NOT_TEXT = re.compile("[\ue000-\ue0ff\x0b\x1c-\x1f\x85\xa0\u1680\u2000-\u200a\u2028\u2029\u202f\u205f\u3000]")
_OPEN = object()  # an open parenthesis on the fast path's stack


def _blanks(text: str) -> int:
    return sum(text.count(c) for c in _BLANK_CHARS)


def _fast_words(text: str) -> list[str] | None:
    """The words of default-syntax text, each one token or glued prefix operators and an atom; ``None`` if some text is no token.

    Text with quoted names (which may hold blanks, ``#`` and symbols) or
    ``[`` (where ``F``, ``G`` and ``X`` look past blanks for a bounded
    operator) is cut by the token pattern itself, slower.
    """
    if '"' in text or "[" in text:
        if "#" in text:
            text = _COMMENT.sub(lambda m: m.group() if m.group().startswith('"') else " " * len(m.group()), text)
        words = _FAST_TOKEN.findall(text)
        # Every character is a blank or inside a token, else something is no token at all.
        if len(text) - _blanks(text) != len(joined := "".join(words)) - _blanks(joined):
            return None
        return words
    if _NOT_TEXT.search(text):
        return None
    if "#" in text:
        text = re.sub(r"#[^\n]*", "", text)
    present = [(symbol, placeholder) for symbol, placeholder in zip(_SYMBOLS, _PLACEHOLDERS) if symbol in text]
    for symbol, placeholder in present:
        text = text.replace(symbol, placeholder)
    for symbol in _LONE_SYMBOLS:
        if symbol in text:
            text = text.replace(symbol, f" {symbol} ")
    for symbol, placeholder in present:
        text = text.replace(placeholder, f" {symbol} ")
    return text.split()


def _fast_operand(word: str) -> Formula | tuple[str, ...] | None:
    """What a word stands for where an operand may start: an atom (its prefix operators applied) or prefix operators.

    ``None`` for anything else, and for what deserves a warning (``last``,
    ``end``, a name spelt like a keyword of another tool) or an error: the
    general path says so.
    """
    if _PLAIN_NAME.fullmatch(word) and word.lower() not in _KEYWORDS and word not in _FAST_BINARY:
        return Formula("ap", (), word)  # the common case: a proposition, with nothing glued to it
    tokens = _FAST_TOKEN.findall(word)
    if "".join(tokens) != word:
        return None
    ops: list[str] = []
    for token in tokens[:-1]:
        op = _fast_prefix(token)
        if op is None:
            return None
        ops.append(op)
    last = tokens[-1]
    op = _fast_prefix(last)
    if op is not None:
        return (*ops, op)
    first, lowered = last[0], last.lower()
    if first == '"':
        atom = fm.prop(_unquote(last))  # the token admits neither an empty name nor a line break
    elif last in _FAST_CONSTANTS:
        atom = _FAST_CONSTANTS[last]
    elif first in _NAME_START:
        if lowered in _KEYWORDS or last in _FAST_BINARY:
            return None
        atom = fm.prop(last)
    elif first in "TF" and lowered in ("true", "false"):
        atom = fm.TRUE if lowered == "true" else fm.FALSE
    else:
        return None
    for op in reversed(ops):
        atom = Formula(op, (atom,))
    return atom


def _fast_prefix(token: str) -> str | None:
    """The prefix operator a token is (``X [!]`` included), else ``None``."""
    op = _FAST_PREFIX.get(token)
    if op is None and token[0] == "X" and token.endswith("[!]"):
        return "X"
    return op


_NAME_START = frozenset("abcdefghijklmnopqrstuvwxyz_")
_PLAIN_NAME = re.compile(r"[a-z_][a-zA-Z0-9_]*")
_KEYWORDS = frozenset({"true", "false", "last", "end"})


def _fast_formula(text: str) -> Formula | None:
    """The formula of default-syntax text that needs neither a warning nor an error, else ``None``.

    Most big formulas are of this kind, and reading them needs no
    positions: the words are found at C speed (:func:`_fast_words`), and one
    loop reduces them by precedence, with prefix operators applied as soon
    as their operand is complete, ``&``/``|`` chains gathered into one list
    each, and every node made once per parse (a dictionary look-up after
    that, where hash-consing would cost a Python call). Whatever would need
    a position (an error, a warning, a token the position-aware lexer would
    read differently, a formula nested too deep) returns ``None``, and
    :class:`_FormulaReader` reads the text again by position, so that every
    message is the general path's.
    """
    words = _fast_words(text)
    if words is None:
        return None
    # Nodes and the parse's own lists form no cycles, so the cyclic garbage
    # collector has nothing to find here, but would walk every young node
    # again and again (a third of the time of a big formula of distinct parts).
    collecting = gc.isenabled()
    gc.disable()
    try:
        return _fast_reduce(words)
    finally:
        if collecting:
            gc.enable()


def _fast_reduce(words: list[str]) -> Formula | None:
    """:func:`_fast_formula`'s loop over the words."""
    # word -> what it is where an operand may start: an atom (a Formula), a
    # prefix operator (str), glued prefix operators (tuple) or "(" (_OPEN).
    operands: dict[str, object] = {**_FAST_PREFIX, **_FAST_CONSTANTS, "(": _OPEN}
    operand_of, binary_of = operands.get, _FAST_BINARY.get
    made: dict[tuple, Formula] = {}  # (op, operand) and (op, left, right) -> node
    made_get = made.get

    def made2(op: str, left: Formula, right: Formula) -> Formula:
        key = (op, left, right)
        node = made_get(key)
        if node is None:
            node = made[key] = Formula(op, (left, right))
        return node

    def reduced(entry: list, right: Formula) -> Formula:
        """The node of a binary entry ``[level, op, left operands...]`` closed by its right operand."""
        op = entry[1]
        if op == "&" or op == "|":
            if len(entry) == 3 and entry[2].op != op and right.op != op:
                return made2(op, entry[2], right)
            return fm.And(*entry[2:], right) if op == "&" else fm.Or(*entry[2:], right)
        return made2(op, entry[2], right)

    # Open parentheses (_OPEN), pending prefix operators (their op, a str) and
    # binary operators waiting for their right operand, [level, op, left operands...].
    stack: list = []
    push, pop = stack.append, stack.pop
    value: Formula = fm.TRUE
    nesting = 0
    expect_operand = True
    for word in words:
        if expect_operand:
            found = operand_of(word)
            if found is None:
                found = operands[word] = _fast_operand(word)
                if found is None:
                    return None
            if found.__class__ is Formula:
                value = found
                expect_operand = False
            elif found.__class__ is str:
                push(found)
                continue
            elif found is _OPEN:
                nesting += 1
                if nesting > _FAST_NESTING:
                    return None
                push(_OPEN)
                continue
            else:
                stack.extend(found)  # type: ignore[arg-type]
                continue
        else:
            binary = binary_of(word)
            if binary is not None:
                level, op = binary
                expect_operand = True
                while stack:
                    top = stack[-1]
                    if top is _OPEN or top[0] < level:
                        push([level, op, value])
                        break
                    if top[0] == level:
                        if level == _AND_LEVEL or level == _OR_LEVEL:  # the chain goes on
                            top.append(value)
                            break
                        if level != _XOR_LEVEL:  # right-folding: a chain another tool may group differently
                            if level == _IMPLICATION_LEVEL or top[1] != op:
                                return None
                            push([level, op, value])
                            break
                    value = reduced(pop(), value)
                else:
                    push([level, op, value])
                continue
            if word != ")":
                return None
            while stack:
                top = pop()
                if top is _OPEN:
                    break
                value = reduced(top, value)
            else:
                return None  # unbalanced
            nesting -= 1
        # An operand is complete: the prefix operators before it apply now.
        while stack and stack[-1].__class__ is str:
            key = (pop(), value)
            node = made_get(key)
            if node is None:
                node = made[key] = Formula(key[0], (value,))
            value = node
    if expect_operand:
        return None
    while stack:
        top = pop()
        if top is _OPEN:
            return None
        value = reduced(top, value)
    return value if value.depth <= MAX_DEPTH + 1 else None


def _position_tokens(text: str, syntax: Syntax) -> _Tokens:
    """The tokens of ``text`` read by position, as Spot's and Lark's contextual lexers do.

    Where an operand may start only operand tokens are tried, after a
    complete operand only operators: so ``Ub`` is ``U b`` after an operand,
    and the errors name what was expected where.

    Raises:
        _Failure: text that is no token where it stands.
    """
    operand_match, operator_match, skip = syntax.operand.match, syntax.operator.match, syntax.skip.match
    kinds: list[str] = []
    words: list[str] = []
    starts: list[int] = []
    position, expect_operand, after_constant = 0, True, False
    while True:
        start = skip(text, position).end()  # type: ignore[union-attr]
        if expect_operand:
            if syntax.names is not None:
                kind, word, position = _spot_operand(text, syntax, start)
            else:
                match = operand_match(text, position)
                if match is None:
                    raise _bad_operand(text, syntax, start)
                kind = match.lastgroup  # type: ignore[assignment]
                word, position = match.group(kind), match.end()
            after_constant = kind in syntax.constants
            if kind == "NAME" or kind == "QUOTED" or after_constant:
                expect_operand = False
        else:
            if after_constant and syntax.names is not None:
                _spot_after_constant(text, syntax, start)
            after_constant = False  # after "(true)" Spot's lexer is past the constant: "(true)Ua" is "true U a"
            match = operator_match(text, position)
            if match is None:
                raise _bad_operator(text, syntax, start)
            kind = match.lastgroup  # type: ignore[assignment]
            word, position = match.group(kind), match.end()
            expect_operand = kind != "RPAR"
        kinds.append(kind)
        words.append(word)
        starts.append(start)
        if kind == "EOF":
            return _Tokens(kinds, words, starts=starts)


def _spot_operand(text: str, syntax: Syntax, start: int) -> tuple[str, str, int]:
    """Spot's operand token at ``start``: the longest of a name and another token (a tie goes to the token)."""
    token = syntax.operand.match(text, start)
    name = syntax.names.match(text, start)  # type: ignore[union-attr]
    token_end = token.end() if token is not None and token.lastgroup != "EOF" else start
    if name is not None and name.end() > token_end:
        word = name.group()
        if word in syntax.operator_words:
            raise _Failure(start, f"'{word}' is an operator and cannot stand here as a proposition",
                           hint=f'to use a proposition called {word}, quote it: "{word}"')
        return "NAME", word, name.end()
    if token is None or token.lastgroup == "BOUNDED":
        raise _bad_operand(text, syntax, start)
    kind: str = token.lastgroup  # type: ignore[assignment]
    return kind, token.group(kind), token.end()


def _spot_after_constant(text: str, syntax: Syntax, start: int) -> None:
    """Refuse what Spot's lexer refuses after a constant.

    After ``true`` or ``false`` Spot's lexer is still where an operand may
    start, so ``true Ub`` is the constant and a name ``Ub`` there (an error),
    not ``true U b``.
    """
    name = syntax.names.match(text, start)  # type: ignore[union-attr]
    operator = syntax.operator.match(text, start)
    if name is not None and (operator is None or name.end() > operator.end()):
        raise _Failure(start, f"unexpected '{name.group()}' after a complete formula",
                       hint="a task holds one formula: join its parts with an operator such as '&'")


def _bad_operand(text: str, syntax: Syntax, offset: int) -> _Failure:
    """Why no operand can start at ``offset``."""
    operator = syntax.operator.match(text, offset)
    if operator is not None and operator.lastgroup not in (None, "EOF"):
        kind = operator.lastgroup
        word = operator.group(kind)
        if kind in _OPERATOR_LETTERS and not _UPPER_WORD.match(text, offset + 1).group():  # type: ignore[union-attr]
            return _Failure(offset, f"'{word}' is an operator and cannot stand here as a proposition",
                            hint=f'to use a proposition called {word}, quote it: "{word}"')
        if kind == "RPAR" or kind in syntax.binary:
            return _Failure(offset, f"missing operand before '{word}'")
    return _unexpected_text(text, offset, syntax)


def _bad_operator(text: str, syntax: Syntax, offset: int) -> _Failure:
    """Why nothing that may follow an operand starts at ``offset``."""
    operand = syntax.operand.match(text, offset)
    shown = None
    if operand is not None and operand.lastgroup not in (None, "EOF", "BOUNDED"):
        shown = operand.group(operand.lastgroup)
    elif syntax.names is not None and syntax.names.match(text, offset):
        shown = syntax.names.match(text, offset).group()  # type: ignore[union-attr]
    if shown is not None:
        return _Failure(offset, f"unexpected '{shown}' after a complete formula",
                        hint="a task holds one formula: join its parts with an operator such as '&'")
    return _unexpected_text(text, offset, syntax)


class _FormulaReader:
    """One parse of formula text in one syntax: the tokens, the two stacks, the warnings."""

    def __init__(self, text: str, syntax: Syntax, file: str) -> None:
        self.text = text
        self.syntax = syntax
        self.file = file
        self.notes: list[tuple[int, str]] = []  # (token index, message)
        self.tokens = _Tokens([], [], [])

    def read(self) -> tuple[Formula, list[tuple[int, str]]]:
        """The formula and the warnings, as (offset, message).

        Default-syntax text is first read by :func:`_fast_formula`, with no
        positions; should that give up (anything to warn about or wrong at
        all, or a token where the position-aware lexer reads something
        else), the text is read again by position, which also makes every
        error message the same, whichever way it was found.
        """
        if self.syntax.name == "smc":
            formula = _fast_formula(self.text)
            if formula is not None:
                return formula, []
        return self.parse(_position_tokens(self.text, self.syntax))

    # building nodes

    def built(self, value: object) -> Formula:
        """The node for a stack value: itself, or a pending chain built now."""
        if value.__class__ is not _Chain:
            return value  # type: ignore[return-value]
        chain: _Chain = value
        left, right = chain.parts
        if left.__class__ is not _Chain and right.__class__ is not _Chain and chain.op in ("&", "|"):
            operands: list[Formula] = [left, right]  # the common two-operand chain, without the walk
        else:
            operands = _flatten(chain)  # a chain links only chains of its own operator
        if chain.op == "&":
            node = fm.And(*operands)
        elif chain.op == "|":
            node = fm.Or(*operands)
        elif len(operands) == 2:  # "all equal" of two is plain equivalence
            node = fm.Equiv(*operands)
        else:
            node = fm.Or(fm.And(*operands), fm.And(*(fm.Not(x) for x in operands)))
        return self.checked(node, chain.offset)

    def checked(self, node: Formula, index: int) -> Formula:
        if node.depth > MAX_DEPTH + 1:  # depth counts the proposition too
            raise _Failure(self.tokens.start(index), f"formula nested more than {MAX_DEPTH} operators deep (the subformula marked is)")
        return node

    # the loop

    def parse(self, tokens: _Tokens) -> tuple[Formula, list[tuple[int, str]]]:
        """Reduce the tokens as precedence says (the hot loop, hence inlined)."""
        self.tokens = tokens
        kinds, words = tokens.kinds, tokens.words
        syntax = self.syntax
        prefix = {kind: _prefix_op(build) for kind, build in syntax.prefix.items()}
        # kind -> (level, associativity, operator, 1 for U R W M, 2 for -> <->, else 0)
        binary = {
            kind: (level, associativity, op, 1 if kind in _TEMPORAL else 2 if kind in _IMPLICATION else 0)
            for kind, (level, associativity, op) in syntax.binary.items()
        }
        constants = syntax.constants
        too_deep = MAX_DEPTH + 1
        built = self.built
        names: dict[str, Formula] = {}
        operands: list = []
        # (kind, level, associativity, operator, token index); an open
        # parenthesis is ("LPAR", -1, "", "", index).
        operators: list = []
        # One pair of lists per open parenthesis: the ->/<-> and the U/R/W/M
        # operators of the chain read at that level (for the grouping warnings).
        chains: list[tuple[list, list]] = [([], [])]
        implications, temporal = chains[0]
        index = 0
        while True:
            # Where an operand may start: prefix operators, parentheses, then one atom.
            while True:
                kind = kinds[index]
                if kind == "NAME":
                    word = words[index]
                    node = names.get(word)
                    if node is None:
                        node = names[word] = self.proposition("NAME", word, index)
                    operands.append(node)
                    break
                op = prefix.get(kind)
                if op is not None:
                    operators.append((kind, LEVEL_PREFIX, "right", op, index))
                elif kind == "LPAR":
                    operators.append(("LPAR", -1, "", "", index))
                    implications, temporal = [], []
                    chains.append((implications, temporal))
                elif kind in constants:
                    if kind == "LAST" or kind == "END":
                        self.keyword_seen(kind, words[index], index)
                    operands.append(constants[kind])
                    break
                elif kind == "QUOTED":
                    operands.append(self.proposition("QUOTED", words[index], index))
                    break
                else:  # the end: position-aware tokens put nothing else here
                    raise self.missing_operand_at_end(operands, operators)
                index += 1
            index += 1
            # After a complete operand: a binary operator, a closing parenthesis, or the end.
            while True:
                kind = kinds[index]
                found = binary.get(kind)
                # Reduce what binds tighter than this operator; a ')' or the
                # end (level 0) reduces everything down to an open parenthesis.
                level, associativity, op, group = found if found is not None else (0, "left", "", 0)
                while operators:
                    _, top_level, top_associativity, top_op, top_index = operators[-1]
                    if top_level < level or (top_level == level and associativity == "right"):
                        break
                    operators.pop()
                    right = operands.pop()
                    if right.__class__ is _Chain and (top_associativity != "chain" or right.op != top_op):
                        right = built(right)
                    if top_level == LEVEL_PREFIX:
                        node = Formula(top_op, (right,))
                    else:
                        left = operands.pop()
                        if top_associativity == "chain" or top_associativity == "equal":
                            # & and | link through parentheses (flattening them changes
                            # nothing); "all equal" does not, see the ')' below.
                            if left.__class__ is _Chain and left.op != top_op:
                                left = built(left)
                            operands.append(_Chain(top_op, left, right, top_index))
                            continue
                        if left.__class__ is _Chain:
                            left = built(left)
                        node = Formula(top_op, (left, right))
                    if node.depth > too_deep:
                        self.checked(node, top_index)
                    operands.append(node)
                if found is not None:
                    operators.append((kind, level, associativity, op, index))
                    if group == 1:
                        temporal.append((kind, index))
                    else:
                        if temporal:
                            if len(temporal) > 1:
                                self.close_chain(temporal)
                            temporal.clear()
                        if group == 2:
                            implications.append((kind, index))
                    index += 1
                    break
                if kind == "RPAR":
                    if not operators:
                        raise _Failure(tokens.start(index), "unbalanced parentheses: unexpected ')'")
                    operators.pop()
                    top = operands[-1]
                    if top.__class__ is _Chain and top.op not in ("&", "|"):
                        operands[-1] = built(top)  # "(a <-> b) <-> c" is not one chain
                    if len(implications) > 1:
                        self.close_chain(implications)
                    if len(temporal) > 1:
                        self.close_chain(temporal)
                    chains.pop()
                    implications, temporal = chains[-1]
                    index += 1
                    continue
                # the end of the text
                if operators:
                    raise _Failure(_end_offset(self.text), "unbalanced parentheses: missing ')'")
                self.close_chain(implications)
                self.close_chain(temporal)
                formula = built(operands[0])
                return formula, [(tokens.start(i), message) for i, message in self.notes]

    def proposition(self, kind: str, word: str, index: int) -> Formula:
        name = word if kind == "NAME" else _unquote(word)
        if not name:
            raise _Failure(self.tokens.start(index), "empty quoted proposition")
        if "\n" in name:
            raise _Failure(self.tokens.start(index), "a proposition name cannot contain a line break")
        if kind == "NAME":
            self.name_seen(name, index)
        return fm.prop(name)

    # warnings

    def close_chain(self, operators: list[tuple[str, int]]) -> None:
        """Warn about a complete chain whose grouping differs between tools."""
        if len(operators) >= 2:
            message = _grouping_message([kind for kind, _ in operators])
            if message is not None:
                self.notes.append((operators[1][1], message))

    def keyword_seen(self, kind: str, word: str, index: int) -> None:
        """Warn where a keyword means something else in another tool."""
        if kind == "LAST":
            message = (f"'{word}' is read as the last step (WX false), as ltlf2dfa and flloat read it; "
                       f"Spot reads a proposition called {word} (quote it, \"{word}\", for one)")
        else:
            message = (f"'{word}' is flloat's keyword for the end of the trace, false at every step of a "
                       f"non-empty trace; write 'last' for the last step, or quote it (\"{word}\") for a proposition")
        self.notes.append((index, message))

    def name_seen(self, name: str, index: int) -> None:
        """Warn where a proposition name is a keyword, ignoring case, in another tool."""
        lowered = name.lower()
        if lowered in ("true", "false") and self.syntax.name == "smc":
            self.notes.append((index, f"'{name}' is a proposition here, but Spot and ltlf2dfa read it as the constant "
                                      f"{lowered}: write {lowered}, or quote it (\"{name}\") to keep the proposition"))
        elif lowered == "last":
            self.notes.append((index, f"'{name}' is a proposition here, but ltlf2dfa and flloat read it as the last "
                                      f"step: quote it (\"{name}\") to keep the proposition, or write WX false"))
        elif lowered == "end":
            self.notes.append((index, f"'{name}' is a proposition here, but flloat reads it as the end of the trace: "
                                      f"quote it (\"{name}\") to keep the proposition"))

    # errors

    def missing_operand_at_end(self, operands: list, operators: list) -> _Failure:
        text = self.text
        if not operands and not operators and not _COMMENT.sub("", text).strip():
            return _Failure(0, "empty formula: expected a formula")
        return _Failure(_end_offset(text), "unexpected end of formula: expected an operand",
                        hint="an operator is missing its right operand")


def _prefix_op(build: object) -> str:
    """The operator a prefix constructor builds (``fm.Next`` -> ``"X"``)."""
    return build(fm.TRUE).op  # type: ignore[operator]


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


# -- grouping of chains in other tools ------------------------------------------------------------------------------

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


# -- labels ---------------------------------------------------------------------------------------------------------

_LABEL_OPERAND = re.compile(
    r"[ \t\f\r\n]*(?:(?P<TRUE>(?:true|1)(?![A-Za-z0-9_])|⊤)|(?P<FALSE>(?:false|0)(?![A-Za-z0-9_])|⊥)"
    r"|(?P<NAME>(?!xor(?![A-Za-z0-9_]))[a-z_][a-zA-Z0-9_]*)|(?P<QUOTED>\"(?:[^\"\\\n]|\\[\"\\])+\")"
    r"|(?P<CONSTRAINT>@(?:[a-z_][a-zA-Z0-9_]*|\"(?:[^\"\\\n]|\\[\"\\])+\"))|(?P<NOT>[!~¬])|(?P<LPAR>\()"
    r"|(?P<EOF>\Z))"
)
_LABEL_OPERATOR = re.compile(
    r"[ \t\f\r\n]*(?:(?P<AND>&&|&|/\\|∧)|(?P<OR>\|\||\||\\/|∨)|(?P<RPAR>\))|(?P<EOF>\Z))"
)


def _read_label(text: str) -> BoolExpr:
    """A label or skill expression: ``! & | ( ) true false``, names and ``@p``, with ``|`` loosest."""
    operands: list = []  # BoolExpr or pending _Chain
    operators: list[tuple[str, int]] = []  # ("!" | "&" | "|" | "(", offset)
    binding = {"!": 3, "&": 2, "|": 1, "(": 0}
    position, expect_operand = 0, True

    def built(value: object) -> BoolExpr:
        if not isinstance(value, _Chain):
            return value  # type: ignore[return-value]
        flat = [part for e in _flatten(value) for part in (e.args if e.op == value.op else (e,))]
        return bx.BoolExpr(value.op, tuple(flat))

    def linkable(op: str, value: object) -> object:
        return value if isinstance(value, _Chain) and value.op == op else built(value)

    def reduce() -> None:
        op, offset = operators.pop()
        if op == "!":
            operands.append(bx.BoolExpr("!", (built(operands.pop()),)))
            return
        right, left = operands.pop(), operands.pop()
        operands.append(_Chain(op, linkable(op, left), linkable(op, right), offset))

    while True:
        if expect_operand:
            match = _LABEL_OPERAND.match(text, position)
            if match is None:
                start = re.match(r"[ \t\f\r\n]*", text[position:]).end() + position  # type: ignore[union-attr]
                operator = _LABEL_OPERATOR.match(text, start)
                if operator is not None and operator.lastgroup not in (None, "EOF"):
                    raise _Failure(start, f"missing operand before '{operator.group(operator.lastgroup)}'")
                raise _unexpected_text(text, start, SYNTAXES["smc"])
            kind = match.lastgroup
            start, position = match.start(kind), match.end()  # type: ignore[arg-type]
            word = match.group(kind)  # type: ignore[arg-type]
            if kind == "EOF":
                if not operands and not operators:
                    raise _Failure(0, "empty label: expected a formula")
                raise _Failure(_end_offset(text), "unexpected end of label: expected an operand",
                               hint="an operator is missing its right operand")
            if kind == "NOT":
                operators.append(("!", start))
            elif kind == "LPAR":
                operators.append(("(", start))
            else:
                if kind == "TRUE":
                    value = bx.B_TRUE
                elif kind == "FALSE":
                    value = bx.B_FALSE
                elif kind == "NAME":
                    value = bx.var(word)
                elif kind == "QUOTED":
                    value = bx.var(_unquote(word))
                else:
                    name = word[1:]
                    value = bx.constraint(_unquote(name) if name.startswith('"') else name)
                operands.append(value)
                expect_operand = False
            continue
        match = _LABEL_OPERATOR.match(text, position)
        if match is None:
            start = re.match(r"[ \t\f\r\n]*", text[position:]).end() + position  # type: ignore[union-attr]
            word = re.match(r"[^ \t\f\r\n]+", text[start:])
            shown = word.group() if word else text[start : start + 1]
            if _LABEL_OPERAND.match(text, start) is not None or re.match(r"[A-Z]", shown):
                raise _Failure(start, f"unexpected '{shown}' in a label",
                               hint="labels use only ! & | ( ) true false, names and @p")
            raise _unexpected_text(text, start, SYNTAXES["smc"])
        kind = match.lastgroup
        start, position = match.start(kind), match.end()  # type: ignore[arg-type]
        if kind in ("AND", "OR"):
            op = "&" if kind == "AND" else "|"
            while operators and binding[operators[-1][0]] >= binding[op]:
                reduce()
            operators.append((op, start))
            expect_operand = True
        elif kind == "RPAR":
            while operators and operators[-1][0] != "(":
                reduce()
            if not operators:
                raise _Failure(start, "unbalanced parentheses: unexpected ')'")
            operators.pop()
        else:
            while operators and operators[-1][0] != "(":
                reduce()
            if operators:
                raise _Failure(_end_offset(text), "unbalanced parentheses: missing ')'")
            return built(operands[0])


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
    reader = _FormulaReader(text, SYNTAXES[syntax], file)
    try:
        formula, notes = reader.read()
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
        return _read_label(text)
    except _Failure as failure:
        raise _error(text, file, failure) from None
