"""The printers and the parser agree: ``parse(print(f)) == f``, in ASCII and Unicode."""

from __future__ import annotations

import re

import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from smc.errors import ParseError
from smc.logic import formula as fm
from smc.logic.formula import to_string, to_unicode
from smc.logic.parser import parse_formula

from .strategies import SETTINGS, formulas, grammar_strings, names

a, b, c = fm.prop("a"), fm.prop("b"), fm.prop("c")


@SETTINGS
@given(formulas(name_strategy=names()))
def test_ascii_printer_round_trips(f: fm.Formula) -> None:
    text = to_string(f)
    assert parse_formula(text) is f, text
    assert text.isascii() or '"' in text  # only quoted names may bring non-ASCII text


@SETTINGS
@given(formulas(name_strategy=names()))
def test_unicode_printer_round_trips(f: fm.Formula) -> None:
    assert parse_formula(to_unicode(f)) is f
    assert to_string(f, style="unicode") == to_unicode(f)


@SETTINGS
@given(formulas(name_strategy=names()))
def test_printing_is_canonical(f: fm.Formula) -> None:
    # Printing the reparsed formula gives the same text: one text per formula.
    assert to_string(parse_formula(to_string(f))) == to_string(f)
    assert to_unicode(parse_formula(to_unicode(f))) == to_unicode(f)


@SETTINGS
@given(grammar_strings())
@example(" F  a  U  b ")
@example(' ( "room A" ) ')
def test_grammar_strings_round_trip(text: str) -> None:
    parsed = parse_formula(text)  # every string the grammar derives must parse
    assert parse_formula(to_string(parsed)) is parsed
    assert parse_formula(to_unicode(parsed)) is parsed


def _paren_pairs(text: str) -> list[tuple[int, int]]:
    pairs, stack = [], []
    for i, ch in enumerate(text):
        if ch == "(":
            stack.append(i)
        elif ch == ")":
            pairs.append((stack.pop(), i))
    return pairs


@SETTINGS
@given(formulas(max_depth=4))
def test_printer_uses_no_needless_parentheses(f: fm.Formula) -> None:
    """Dropping any one pair of parentheses changes the meaning or breaks the text."""
    text = to_string(f)  # names are a, b, c: every parenthesis is structural
    for left, right in _paren_pairs(text):
        shorter = text[:left] + " " + text[left + 1 : right] + " " + text[right + 1 :]
        try:
            reparsed = parse_formula(shorter)
        except ParseError:
            continue
        assert reparsed is not f, f"{text!r}: the parentheses at {left} are not needed"


@pytest.mark.parametrize(
    ("formula", "ascii", "unicode"),
    [
        (fm.And(fm.Eventually(fm.And(fm.prop("coffee"), fm.Next(fm.Eventually(fm.prop("office"))))),
                fm.Always(fm.Not(fm.prop("decoration")))),
         "F (coffee & X F office) & G !decoration", "◇(coffee ∧ ○◇office) ∧ □¬decoration"),
        (fm.Until(a, fm.Until(b, c)), "a U b U c", "a U b U c"),
        (fm.Until(fm.Until(a, b), c), "(a U b) U c", "(a U b) U c"),
        (fm.Implies(fm.Implies(a, b), c), "(a -> b) -> c", "(a → b) → c"),
        (fm.Implies(a, fm.Equiv(b, c)), "a -> b <-> c", "a → b ↔ c"),
        (fm.Xor(a, fm.Xor(b, c)), "a xor (b xor c)", "a xor (b xor c)"),
        (fm.Xor(fm.Xor(a, b), c), "a xor b xor c", "a xor b xor c"),
        (fm.And(a, fm.Or(b, c)), "a & (b | c)", "a ∧ (b ∨ c)"),
        (fm.Not(fm.Until(a, b)), "!(a U b)", "¬(a U b)"),
        (fm.WeakNext(fm.Not(a)), "WX !a", "WX ¬a"),
        (fm.Release(fm.TRUE, fm.FALSE), "true R false", "⊤ R ⊥"),
        (fm.prop("F"), '"F"', '"F"'),
        (fm.prop("true"), '"true"', '"true"'),
        (fm.prop('say "hi"'), r'"say \"hi\""', r'"say \"hi\""'),
        (fm.prop("back\\slash"), r'"back\\slash"', r'"back\\slash"'),
    ],
)
def test_printed_text(formula: fm.Formula, ascii: str, unicode: str) -> None:
    assert to_string(formula) == ascii
    assert to_unicode(formula) == unicode


def test_names_with_line_breaks_are_refused() -> None:
    # The language cannot spell them, so such a formula could never round-trip.
    with pytest.raises(ValueError, match="line break"):
        fm.prop("two\nlines")


@SETTINGS
@given(st.text(st.characters(codec="utf-8", exclude_characters="\n"), min_size=1, max_size=12))
def test_any_name_without_line_breaks_round_trips(name: str) -> None:
    f = fm.prop(name)
    assert parse_formula(to_string(f)) is f
    printed = to_string(f)
    assert re.fullmatch(r'[a-z_][a-zA-Z0-9_]*|"([^"\\\n]|\\["\\])+"', printed)
