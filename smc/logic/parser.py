"""Reading LTL tasks and propositional labels, with errors that point at the problem.

The grammar (``grammars/ltl.lark``, shipped inside the package) is parsed with
Lark's LALR parser and an inline transformer, so formulas are built while
parsing, without recursion: thousands of nested parentheses cost nothing.
Formulas nested more than :data:`MAX_DEPTH` operators deep are refused with a
clean error, because every later stage walks the syntax tree.
"""

from __future__ import annotations

import functools
import re
from importlib import resources
from pathlib import Path

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from smc.errors import ParseError
from smc.logic import boolexpr as bx
from smc.logic import formula as fm
from smc.logic.boolexpr import BoolExpr
from smc.logic.formula import Formula

__all__ = ["parse_formula", "parse_label", "grammar_text", "MAX_DEPTH"]

#: Deepest operator nesting accepted (parentheses alone do not count).
MAX_DEPTH = 1000

_OPERATOR_WORDS = {
    "UNTIL": "U", "RELEASE": "R", "WEAK_UNTIL": "W", "STRONG_RELEASE": "M",
    "NEXT": "X", "WEAK_NEXT": "WX", "EVENTUALLY": "F", "ALWAYS": "G",
}
_DESCRIPTIONS = {
    "AND": "'&'", "OR": "'|'", "XOR": "'xor'", "IMPLIES": "'->'", "EQUIV": "'<->'",
    "NOT": "'!'", "UNTIL": "'U'", "RELEASE": "'R'", "WEAK_UNTIL": "'W'",
    "STRONG_RELEASE": "'M'", "NEXT": "'X'", "WEAK_NEXT": "'WX'", "EVENTUALLY": "'F'",
    "ALWAYS": "'G'", "TRUE": "'true'", "FALSE": "'false'", "NAME": "a proposition",
    "QUOTED": "a quoted proposition", "CONSTRAINT": "a constraint primitive",
    "LPAR": "'('", "RPAR": "')'", "$END": "end of input",
}
_UPPER_WORD = re.compile(r"[A-Z][A-Za-z0-9_]*")
# A comment, or a quoted name (which may contain '#') to step over.
_COMMENT = re.compile(r'"(?:[^"\\\n]|\\["\\])+"|#.*')


def grammar_text() -> str:
    """The grammar source, from the installed package or the source checkout."""
    packaged = resources.files("smc").joinpath("grammars/ltl.lark")
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    checkout = Path(__file__).resolve().parents[2] / "grammars" / "ltl.lark"
    return checkout.read_text(encoding="utf-8")


def _unquote(text: str) -> str:
    return re.sub(r"\\([\"\\])", r"\1", text[1:-1])


class _TooDeep(Exception):
    def __init__(self, token: Token) -> None:
        self.token = token


def _checked(node: Formula, token: Token) -> Formula:
    if node.depth - 1 > MAX_DEPTH:  # depth counts the proposition too
        raise _TooDeep(token)
    return node


class _Chain:
    """An ``&`` or ``|`` chain the parser has read but not built yet.

    Formulas flatten ``&`` and ``|``, so building ``a | b | c | ...`` or
    ``a & (b & (c & ...))`` one binary step at a time would copy the growing
    operand tuple at every step: quadratic, hours for a 1 MB formula. The
    transformer instead links same-operator steps (also through parentheses)
    and builds the node once, when an enclosing operator or the end of the
    input needs it. Invariant: ``parts`` holds built nodes and chains of the
    same operator.
    """

    __slots__ = ("op", "parts", "token")

    def __init__(self, op: str, left: object, token: Token, right: object) -> None:
        self.op = op
        self.token = token
        self.parts = tuple(x if isinstance(x, _Chain) and x.op == op else _built(x) for x in (left, right))


def _built(value):
    """The node for a transformer value: itself, or a pending chain built now."""
    if not isinstance(value, _Chain):
        return value
    operands: list = []
    stack: list = [value]
    while stack:  # iterative: left-recursive chains nest as deep as they are long
        item = stack.pop()
        if isinstance(item, _Chain):
            stack.extend(reversed(item.parts))
        else:
            operands.append(item)
    if isinstance(operands[0], Formula):
        return _checked(fm.And(*operands) if value.op == "&" else fm.Or(*operands), value.token)
    flat = [part for e in operands for part in (e.args if e.op == value.op else (e,))]
    return bx.BoolExpr(value.op, tuple(flat))


@v_args(inline=True)
class _BuildFormula(Transformer):
    """Builds :class:`Formula` nodes during the LALR parse."""

    def true(self, _token: Token) -> Formula:
        return fm.TRUE

    def false(self, _token: Token) -> Formula:
        return fm.FALSE

    def proposition(self, token: Token) -> Formula:
        return fm.prop(str(token))

    def quoted_proposition(self, token: Token) -> Formula:
        return fm.prop(_unquote(str(token)))

    def not_(self, token: Token, f: Formula) -> Formula:
        return _checked(fm.Not(_built(f)), token)

    def next(self, token: Token, f: Formula) -> Formula:
        return _checked(fm.Next(_built(f)), token)

    def weak_next(self, token: Token, f: Formula) -> Formula:
        return _checked(fm.WeakNext(_built(f)), token)

    def eventually(self, token: Token, f: Formula) -> Formula:
        return _checked(fm.Eventually(_built(f)), token)

    def always(self, token: Token, f: Formula) -> Formula:
        return _checked(fm.Always(_built(f)), token)

    def and_(self, f: Formula, token: Token, g: Formula) -> _Chain:
        return _Chain("&", f, token, g)

    def or_(self, f: Formula, token: Token, g: Formula) -> _Chain:
        return _Chain("|", f, token, g)

    def xor(self, f: Formula, token: Token, g: Formula) -> Formula:
        return _checked(fm.Xor(_built(f), _built(g)), token)

    def implies(self, f: Formula, token: Token, g: Formula) -> Formula:
        return _checked(fm.Implies(_built(f), _built(g)), token)

    def equiv(self, f: Formula, token: Token, g: Formula) -> Formula:
        return _checked(fm.Equiv(_built(f), _built(g)), token)

    def until(self, f: Formula, token: Token, g: Formula) -> Formula:
        return _checked(fm.Until(_built(f), _built(g)), token)

    def release(self, f: Formula, token: Token, g: Formula) -> Formula:
        return _checked(fm.Release(_built(f), _built(g)), token)

    def weak_until(self, f: Formula, token: Token, g: Formula) -> Formula:
        return _checked(fm.WeakUntil(_built(f), _built(g)), token)

    def strong_release(self, f: Formula, token: Token, g: Formula) -> Formula:
        return _checked(fm.StrongRelease(_built(f), _built(g)), token)


@v_args(inline=True)
class _BuildLabel(Transformer):
    """Builds :class:`BoolExpr` nodes during the LALR parse of a label."""

    def true(self, _token: Token) -> BoolExpr:
        return bx.B_TRUE

    def false(self, _token: Token) -> BoolExpr:
        return bx.B_FALSE

    def proposition(self, token: Token) -> BoolExpr:
        return bx.var(str(token))

    def quoted_proposition(self, token: Token) -> BoolExpr:
        return bx.var(_unquote(str(token)))

    def constraint(self, token: Token) -> BoolExpr:
        name = str(token)[1:]
        return bx.constraint(_unquote(name) if name.startswith('"') else name)

    def not_(self, _token: Token, e: BoolExpr) -> BoolExpr:
        return bx.BoolExpr("!", (_built(e),))

    def and_(self, e: BoolExpr, token: Token, f: BoolExpr) -> _Chain:
        return _Chain("&", e, token, f)

    def or_(self, e: BoolExpr, token: Token, f: BoolExpr) -> _Chain:
        return _Chain("|", e, token, f)


@functools.cache
def _parser(start: str) -> Lark:
    transformer = _BuildFormula() if start == "formula" else _BuildLabel()
    return Lark(
        grammar_text(),
        parser="lalr",
        start=start,
        propagate_positions=True,
        transformer=transformer,
        maybe_placeholders=False,
    )


def _lines(text: str) -> list[str]:
    # Lines as Lark counts them: only "\n" ends a line (str.splitlines would
    # also split at form feeds, lone "\r", U+2028, ..., and the caret would
    # then sit under the wrong text).
    return [line.removesuffix("\r") for line in text.split("\n")]


def _displayable(line: str) -> str:
    """``line`` with control and other unprintable characters shown as U+FFFD.

    One character for one, so a column still points at the same place; the
    error context of a binary file must not send raw control bytes to a
    terminal.
    """
    return "".join(ch if ch.isprintable() or ch == "\t" else "\ufffd" for ch in line)


def _line_of(text: str, line: int) -> str:
    lines = _lines(text)
    return _displayable(lines[min(max(line, 1), len(lines)) - 1])


def _end_position(text: str) -> tuple[int, int]:
    """Line and column just past the last non-blank, non-comment character."""
    lines = _lines(text)
    for number in range(len(lines), 0, -1):
        content = _COMMENT.sub(lambda m: m.group() if m.group().startswith('"') else "", lines[number - 1]).rstrip()
        if content:
            return number, len(content) + 1
    return 1, 1


def _error(text: str, file: str, line: int, column: int, message: str, hint: str | None = None) -> ParseError:
    return ParseError(message, file=file, line=line, column=column, source_line=_line_of(text, line), hint=hint)


def _describe(token_type: str) -> str:
    return _DESCRIPTIONS.get(token_type, token_type.lower())


def _expected_list(expected: set[str] | frozenset[str]) -> str:
    names = sorted({_describe(t) for t in expected if not t.startswith("__")})
    operands = {"a proposition", "a quoted proposition", "'true'", "'false'", "'('"}
    if operands <= set(names):
        names = ["an operand"] + [n for n in names if n not in operands and n not in {
            "'!'", "'X'", "'WX'", "'F'", "'G'", "a constraint primitive"}]
    return ", ".join(names[:6])


def _translate(exc: UnexpectedInput, text: str, file: str, what: str) -> ParseError:
    """Turn a Lark exception into one precise, friendly :class:`ParseError`."""
    if isinstance(exc, UnexpectedCharacters):
        line, column = exc.line, exc.column
        rest = text[exc.pos_in_stream:] if exc.pos_in_stream is not None else ""
        word = _UPPER_WORD.match(rest)
        if word:
            w = word.group(0)
            return _error(
                text, file, line, column,
                f"'{w}' is neither an operator nor a proposition",
                hint=(
                    "operators are separate words (write 'F a', 'G F a'); proposition names start "
                    f'with a lower-case letter; quote any other name ("{w}")'
                ),
            )
        char = rest[:1] or "?"
        if char == '"':
            return _error(text, file, line, column, "unterminated or empty quoted proposition")
        return _error(text, file, line, column, f"unexpected character {char!r}")
    if isinstance(exc, UnexpectedToken):
        token = exc.token
        expected = exc.expected or set()
        if token.type == "$END":
            line, column = _end_position(text)
            if expected == {"RPAR"}:
                return _error(text, file, line, column, "unbalanced parentheses: missing ')'")
            if not text.split("#")[0].strip() and not any(
                line.split("#", 1)[0].strip() for line in text.splitlines()
            ):
                return _error(text, file, 1, 1, f"empty {what}: expected a formula")
            return _error(
                text, file, line, column,
                f"unexpected end of {what}: expected {_expected_list(expected)}",
                hint="an operator is missing its right operand" if "NAME" in expected else None,
            )
        line, column = token.line, token.column
        if token.type == "RPAR":
            if "RPAR" not in expected and "NAME" not in expected:
                return _error(text, file, line, column, "unbalanced parentheses: unexpected ')'")
            return _error(text, file, line, column, "missing operand before ')'")
        if token.type in _OPERATOR_WORDS and "NAME" in expected:
            operator = _OPERATOR_WORDS[token.type]
            return _error(
                text, file, line, column,
                f"'{token}' is an operator and cannot stand here as a proposition",
                hint=f'to use a proposition called {operator}, quote it: "{operator}"',
            )
        if token.type in {"AND", "OR", "XOR", "IMPLIES", "EQUIV", "UNTIL", "RELEASE",
                          "WEAK_UNTIL", "STRONG_RELEASE"} and "NAME" in expected:
            return _error(text, file, line, column, f"missing operand before '{token}'")
        if "NAME" not in expected and token.type in {"NAME", "QUOTED", "TRUE", "FALSE", "LPAR", "NOT",
                                                   "NEXT", "WEAK_NEXT", "EVENTUALLY", "ALWAYS"}:
            return _error(
                text, file, line, column,
                f"unexpected '{token}' after a complete {what}",
                hint="a task holds one formula: join its parts with an operator such as '&'",
            )
        return _error(
            text, file, line, column,
            f"unexpected {_describe(token.type)} '{token}': expected {_expected_list(expected)}",
        )
    if isinstance(exc, UnexpectedEOF):  # pragma: no cover - LALR reports $END tokens instead
        line, column = _end_position(text)
        return _error(text, file, line, column, f"unexpected end of {what}")
    line = getattr(exc, "line", 1) or 1
    column = getattr(exc, "column", 1) or 1
    return _error(text, file, line, column, str(exc).splitlines()[0])


def _parse(text: str, start: str, file: str, what: str):
    try:
        return _built(_parser(start).parse(text))
    except UnexpectedInput as exc:
        raise _translate(exc, text, file, what) from None
    except _TooDeep as deep:
        raise _error(
            text, file, deep.token.line or 1, deep.token.column or 1,
            f"formula nested more than {MAX_DEPTH} operators deep",
        ) from None


def parse_formula(text: str, file: str = "<string>") -> Formula:
    """Parse one LTL formula.

    Args:
        text: the formula; may span lines and carry ``#`` comments.
        file: the name used in error messages.

    Raises:
        ParseError: with file, line, column and a caret-ready source line.

    Example:
        >>> str(parse_formula("F (coffee & X F office) & G !decoration"))
        'F (coffee & X F office) & G !decoration'
    """
    return _parse(text, "formula", file, "formula")


def parse_label(text: str, file: str = "<string>") -> BoolExpr:
    """Parse a propositional label or skill expression (``@p`` is a constraint primitive)."""
    return _parse(text, "label", file, "label")
