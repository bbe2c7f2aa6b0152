"""Parse errors are part of the interface: position, message, hint and caret for each mistake."""

from __future__ import annotations

import re

import pytest

from smc.errors import ParseError
from smc.logic.parser import parse_formula, parse_label


def _error(text: str) -> ParseError:
    with pytest.raises(ParseError) as caught:
        parse_formula(text, file="task.ltl")
    return caught.value


def _caret_column(error: ParseError) -> int:
    """The 1-based column the caret line points at (the context is indented by two)."""
    shown, caret = error.context().split("\n")
    assert caret.strip() == "^"
    return len(caret) - 2


@pytest.mark.parametrize(
    ("text", "line", "column", "message", "hint"),
    [
        ("(a & b", 1, 7, "unbalanced parentheses: missing ')'", None),
        ("((a U b) | c", 1, 13, "unbalanced parentheses: missing ')'", None),
        ("a & b)", 1, 6, "unbalanced parentheses: unexpected ')'", None),
        ("(a))", 1, 4, "unbalanced parentheses: unexpected ')'", None),
        ("a U", 1, 4, "unexpected end of formula", "an operator is missing its right operand"),
        ("F", 1, 2, "unexpected end of formula", "an operator is missing its right operand"),
        ("& b", 1, 1, "missing operand before '&'", None),
        ("a & | b", 1, 5, "missing operand before '|'", None),
        ("a &&& b", 1, 5, "missing operand before '&'", None),
        ("a & () ", 1, 7, "unexpected end of formula", None),  # () is X, which needs an operand
        ("(a & )", 1, 6, "missing operand before ')'", None),
        ("a $ b", 1, 3, "unexpected character '$'", None),
        ("a & b\n  & c @", 2, 7, "unexpected", None),
        ("a & U", 1, 5, "'U' is an operator and cannot stand here as a proposition", 'quote it: "U"'),
        ("G (X)", 1, 5, "missing operand before ')'", None),
        ("F & a", 1, 3, "missing operand before '&'", None),
        ("F1", 1, 1, "'F1' is neither an operator nor a proposition", "Spot reads F1 as a proposition"),
        ("a & FOO", 1, 5, "'FOO' is neither an operator nor a proposition", 'quote any other name ("FOO")'),
        ("X[3] a", 1, 1, "bounded operators (X[n], F[n..m], G[n..m]) are not supported", "X X a"),
        ("G Office", 1, 3, "'Office' is neither an operator nor a proposition", 'quote any other name ("Office")'),
        ("a b", 1, 3, "unexpected 'b' after a complete formula", "a task holds one formula"),
        ("F a\nG b", 2, 1, "unexpected 'G' after a complete formula", "a task holds one formula"),
        ("", 1, 1, "empty formula", None),
        ("  # just a comment\n", 1, 1, "empty formula", None),
        ('"room A', 1, 1, "unterminated or empty quoted proposition", None),
        ('a & ""', 1, 5, "unterminated or empty quoted proposition", None),
        ("a & \x01", 1, 5, "unexpected character '\\x01'", None),
    ],
)
def test_error(text: str, line: int, column: int, message: str, hint: str | None) -> None:
    error = _error(text)
    assert (error.file, error.line, error.column) == ("task.ltl", line, column), error.headline()
    assert message in error.message
    if hint is not None:
        assert error.hint is not None and hint in error.hint
    assert error.headline() == f"task.ltl:{line}:{column}: {error.message}"
    assert _caret_column(error) == column
    assert error.exit_status == 2


def test_caret_sits_under_the_problem() -> None:
    error = _error("F (coffee & X F office) & G !decoration & U")
    shown, caret = error.context().split("\n")
    assert shown == "  F (coffee & X F office) & G !decoration & U"
    assert shown[caret.index("^")] == "U"


def test_caret_follows_tabs() -> None:
    error = _error("\ta &\t)")
    shown, caret = error.context().split("\n")
    assert caret == "  \t   \t^" and shown[caret.index("^")] == ")"


def test_lines_are_counted_like_the_lexer_counts_them() -> None:
    # A form feed is whitespace, not a line break: the line shown is the whole line.
    error = _error("a &\x0c)")
    shown, caret = error.context().split("\n")
    assert (error.line, error.column) == (1, 5)
    assert shown == "  a &\ufffd)" and shown[caret.index("^")] == ")"
    error = _error("a &\r\nb )")
    assert (error.line, error.column) == (2, 3)
    assert error.context().split("\n")[0] == "  b )"


def test_hash_inside_a_quoted_name_is_not_a_comment() -> None:
    error = _error('"a#b" &  # and then?')
    assert error.column == len('"a#b" &') + 1


def test_control_characters_are_not_echoed() -> None:
    error = _error("a \x1b[31m b")
    assert "\x1b" not in error.context()
    assert _caret_column(error) == 3


def test_long_lines_are_cut_around_the_caret() -> None:
    text = " | ".join(f"p{i}" for i in range(30_000)) + " | )"
    error = _error(text)
    shown, caret = error.context().split("\n")
    assert len(shown) < 250 and shown[caret.index("^")] == ")"


def test_file_name_defaults_and_with_file() -> None:
    with pytest.raises(ParseError) as caught:
        parse_formula("a U")
    assert caught.value.file == "<string>"
    assert caught.value.with_file("x.ltl").headline().startswith("x.ltl:1:4: ")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a & ", "unexpected end of label"),
        ("(a | b", "')'"),
        ("a U b", "'U'"),
        ("@", "unexpected character '@'"),
    ],
)
def test_label_errors(text: str, message: str) -> None:
    with pytest.raises(ParseError, match=re.escape(message)):
        parse_label(text)
