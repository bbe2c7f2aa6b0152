"""smc's parser reads each syntax exactly as its tool does, and warns where the tools disagree.

* ``smc``: every string its grammar (``grammars/ltl.lark``) derives, and
  random glued text lexed exactly as Lark's own contextual lexer lexes it;
* ``spot``: as Spot's own parser, compared through ``spot.from_ltlf`` (which
  is where Spot's ``X`` becomes the weak next);
* ``ltlf2dfa``: as ltlf2dfa's own parser, its tree read by its documented
  n-ary meaning, and that meaning checked against MONA on the chains where
  the tools differ.
"""

from __future__ import annotations

import functools
import warnings

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from lark import Lark
from lark.exceptions import LarkError

from smc.automata import translate
from smc.automata.peer_syntax import to_spot
from smc.errors import InputError, ParseError
from smc.logic import formula as fm
from smc.logic import parser
from smc.logic.formula import Formula
from smc.logic.parser import grammar_text, parse, parse_formula

from .peer_readings import from_ltlf2dfa, same_meaning
from .strategies import SETTINGS, grammar_strings

a, b, c, d = (fm.prop(x) for x in "abcd")


def _spot():
    spot = pytest.importorskip("spot")
    warnings.simplefilter("ignore", DeprecationWarning)
    return spot


# -- the default syntax against its grammar ---------------------------------------------------------------------


def _tree(text: str, lexer: object, syntax: str = "smc") -> object:
    """The parse tree Lark makes of ``text`` with the syntax's grammar and ``lexer``, or ``None`` where it refuses it."""
    return _lark(lexer, syntax)(text)


@functools.cache
def _lark(lexer: object, syntax: str):
    grammar = Lark(grammar_text(syntax), parser="lalr", lexer=lexer, start="formula")  # type: ignore[arg-type]

    def tree(text: str) -> object:
        try:
            return grammar.parse(text)
        except LarkError:
            return None

    return tree


@SETTINGS
@given(grammar_strings())
def test_what_the_grammar_derives_parses_and_prints_back(text: str) -> None:
    f = parse_formula(text)
    assert parse_formula(fm.to_string(f)) is f


_SMC_ATOMS = ["a", "b", "p0", "true", "false", "True", "FALSE", "1", "0", "last", '"Q r"', "aUb", "Fa", "xor1"]
_SMC_PREFIX = ["!", "~", "X", "WX", "F", "G", "X[!]", "X [!]", "()", "<>", "[]", "○", "¬", "◇", "□"]
_SMC_BINARY = ["&", "&&", "|", "||", "->", "=>", "<->", "<=>", "xor", "^", "U", "R", "V", "W", "M", "/\\", "\\/",
               "∧", "∨", "→", "↔"]


@st.composite
def _glued(draw, atoms: list[str], prefixes: list[str], binaries: list[str], depth: int = 3) -> str:
    """A random formula as tokens, joined with or without spaces (so letters glue as they may in real text)."""

    def tokens(level: int) -> list[str]:
        choice = draw(st.integers(0, 3 if level > 0 else 0))
        if choice == 0:
            return [draw(st.sampled_from(atoms))]
        if choice == 1:
            return [draw(st.sampled_from(prefixes)), *tokens(level - 1)]
        if choice == 2:
            return ["(", *tokens(level - 1), ")"]
        return [*tokens(level - 1), draw(st.sampled_from(binaries)), *tokens(level - 1)]

    parts = tokens(depth)
    if draw(st.integers(0, 9)) == 0:  # now and then, a token too many or too few
        index = draw(st.integers(0, len(parts)))
        parts = parts[:index] + [draw(st.sampled_from(atoms + prefixes + binaries + [")"]))] + parts[index:]
    glue = draw(st.lists(st.sampled_from(["", " ", " ", "\n"]), min_size=len(parts), max_size=len(parts)))
    return "".join(token + space for token, space in zip(parts, glue))


@settings(max_examples=250, deadline=None)
@given(_glued(_SMC_ATOMS, _SMC_PREFIX, _SMC_BINARY))
def test_glued_text_lexes_as_larks_contextual_lexer(text: str) -> None:
    """smc's lexer reads the grammar's terminals exactly as Lark's own contextual lexer does, errors included."""
    expected = _tree(text, "contextual")
    assert _tree(text, parser._Lexer) == expected
    if expected is None:
        with pytest.raises(ParseError):
            parse_formula(text)
    else:
        f = parse_formula(text)
        assert parse_formula(fm.to_string(f)) is f


def test_deep_parentheses_comments_and_strong_next() -> None:
    assert parse_formula("(" * 100 + "a" + ")" * 100) is a
    assert parse_formula("a U b U c & (a -> b) # note") is fm.And(fm.Until(a, fm.Until(b, c)), fm.Implies(a, b))
    assert parse_formula("X[!] a & X [!]b") is fm.And(fm.Next(a), fm.Next(b))
    names = [fm.prop(f"p{i}") for i in range(5001)]
    deep = "".join(f"p{i} & (" for i in range(5000)) + "p5000" + ")" * 5000  # linked through parentheses, built once
    assert parse_formula(deep) is fm.And(*names)


# -- Spot -----------------------------------------------------------------------------------------------------------

_SPOT_ATOMS = ["a", "b", "p0", "Office", "Ua", "F1", "_x", "a.b", "true", "TRUE", "faLse", "1", "0", '"q r"', "WX",
               "last"]
_SPOT_PREFIX = ["!", "~", "X", "F", "G", "X[!]", "X [!]", "Ⓧ", "()", "<>", "[]", "◇", "□", "○", "¬", "◯"]
_SPOT_BINARY = ["&", "&&", "|", "||", "->", "-->", "=>", "<->", "<=>", "xor", "^", "U", "R", "V", "W", "M", "*", "+",
                "⊕", "→", "↔", "∧", "∨", "/\\", "\\/"]


def _spot_reading(spot, text: str):
    """Spot's LTLf reading of ``text``, or ``None`` where its parser refuses it."""
    result = spot.parse_infix_psl(text)
    if result.errors:
        return None
    return result.f


@settings(max_examples=250, deadline=None)
@given(_glued(_SPOT_ATOMS, _SPOT_PREFIX, _SPOT_BINARY))
def test_spot_syntax_reads_as_spot(text: str) -> None:
    spot = _spot()
    theirs = _spot_reading(spot, text)
    if theirs is None:
        with pytest.raises(ParseError):
            parse_formula(text, syntax="spot")
        return
    assert theirs.is_ltl_formula(), text
    ours = parse_formula(text, syntax="spot")
    # Through from_ltlf, where X is weak and X[!] strong: equal meaning on finite traces.
    assert spot.are_equivalent(spot.from_ltlf(theirs), spot.from_ltlf(spot.formula(to_spot(ours)))), text


@pytest.mark.parametrize(
    ("text", "reading"),
    [
        ("X a", fm.WeakNext(a)), ("X[!] a", fm.Next(a)), ("Ⓧa", fm.Next(a)), ("GFa", fm.Always(fm.Eventually(a))),
        ("a Ub", fm.Until(a, b)), ("Office", fm.prop("Office")), ("F1", fm.prop("F1")), ("a * b", fm.And(a, b)),
        ("a + b", fm.Or(a, b)), ("faLse", fm.FALSE), ("a --> b", fm.Implies(a, b)), ("last", fm.prop("last")),
    ],
)
def test_spot_syntax_examples(text: str, reading: Formula) -> None:
    assert parse_formula(text, syntax="spot") is reading


def test_spot_syntax_splits_operator_words_after_a_parenthesised_constant() -> None:
    """After ``(true)`` the lexer is past the constant, so ``Ua`` is ``U a`` (Spot reads it so); bare ``true Ua`` is not."""
    assert parse_formula("(true)Ua", syntax="spot") is parse_formula("true U a", syntax="spot")
    with pytest.raises(ParseError, match="unexpected 'Ua'"):
        parse_formula("true Ua", syntax="spot")


# -- ltlf2dfa -------------------------------------------------------------------------------------------------------

_LTLF2DFA_ATOMS = ["a", "b", "p0", "true", "TRUE", "faLse", "last", "Last", "mail_left", "end", "x1"]
_LTLF2DFA_PREFIX = ["!", "~", "X", "WX", "F", "G"]
_LTLF2DFA_BINARY = ["&", "&&", "|", "||", "->", "=>", "<->", "<=>", "U", "R"]


def _ltlf2dfa_parser():
    module = pytest.importorskip("ltlf2dfa.parser.ltlf")
    return module.LTLfParser()


@settings(max_examples=250, deadline=None)
@given(_glued(_LTLF2DFA_ATOMS, _LTLF2DFA_PREFIX, _LTLF2DFA_BINARY))
def test_ltlf2dfa_syntax_reads_as_ltlf2dfa(text: str) -> None:
    assert _tree(text, parser._Lexer, "ltlf2dfa") == _tree(text, "contextual", "ltlf2dfa")
    tool = _ltlf2dfa_parser()
    try:
        theirs = tool(text)
    except Exception:  # noqa: BLE001 - Lark's exceptions, as ltlf2dfa raises them
        with pytest.raises(ParseError):
            parse_formula(text, syntax="ltlf2dfa")
        return
    assert parse_formula(text, syntax="ltlf2dfa") is from_ltlf2dfa(theirs)


@pytest.mark.parametrize(
    "text",
    ["a -> b -> c", "a <-> b <-> c", "a -> b <-> c", "a R b U c", "a U b U c", "a R b R c", "F (a & last)",
     "(a <-> b) <-> c", "a <-> b <-> c <-> d"],
)
def test_ltlf2dfa_meanings_are_monas(text: str) -> None:
    """The n-ary readings above are what MONA makes of ltlf2dfa's formulas (non-empty traces)."""
    from automata.peers import counterexample, mona_automaton_of_text, mona_missing

    if mona_missing():
        pytest.skip(mona_missing())
    peer = mona_automaton_of_text(text)
    assert counterexample(translate(parse_formula(text, syntax="ltlf2dfa")), peer) is None, text


# -- warnings where the tools disagree ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "spot", "theirs"),
    [
        ("a -> b -> c", "f1 -> (f2 -> f3)", "(f1 -> f2) -> f3"),
        ("a <-> b <-> c", "f1 <-> (f2 <-> f3)", "all of f1, f2, f3 equal"),
        ("a -> b <-> c", "f1 -> (f2 <-> f3)", "(f1 -> f2) <-> f3"),
        ("a R b U c", "f1 R (f2 U f3)", "(f1 R f2) U f3"),
        ("x & (a -> b -> c) | d", "f1 -> (f2 -> f3)", "(f1 -> f2) -> f3"),
    ],
)
def test_chains_that_group_differently_are_warned(text: str, spot: str, theirs: str) -> None:
    parsed = parse(text, "t.ltl")
    assert len(parsed.warnings) == 1
    warning = parsed.warnings[0]
    assert f"Spot (and smc's default syntax) reads {spot}, ltlf2dfa and flloat read {theirs}" in warning.message
    assert str(warning).startswith("t.ltl:1:")
    # The same chain in ltlf2dfa's syntax, where its operators sit at two precedence levels, is one warning too.
    assert parse(text, "t.ltl", syntax="ltlf2dfa").warnings == parsed.warnings
    # and the readings do differ in meaning
    assert not same_meaning(parse_formula(text), parse_formula(text, syntax="ltlf2dfa"))


@pytest.mark.parametrize(
    "text",
    ["a -> (b -> c)", "(a -> b) -> c", "a U b U c", "a R b R c", "a U b R c", "a <-> b", "a & b -> c | d",
     "a U b & c R d", "a W b M c", "(a <-> b) <-> c", "a -> b"],
)
def test_chains_every_tool_groups_alike_are_not_warned(text: str) -> None:
    assert parse(text).warnings == ()


def test_the_warning_points_at_the_second_operator() -> None:
    warning = parse("x &\n  (a -> b ->\n c)").warnings[0]
    assert (warning.line, warning.column) == (2, 11)


def test_a_chain_of_many_operators_is_one_warning() -> None:
    text = " -> ".join(f"p{i}" for i in range(40))
    (warning,) = parse(text).warnings
    assert "this chain of 40 operands joined by -> groups differently in Spot and ltlf2dfa" in warning.message


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("X (G faLse)", "'faLse' is a proposition here, but Spot and ltlf2dfa read it as the constant false"),
        ("F tRUE", "'tRUE' is a proposition here, but Spot and ltlf2dfa read it as the constant true"),
        ("F (a & last)", "'last' is read as the last step (WX false), as ltlf2dfa and flloat read it; Spot reads"),
        ("F lAST", "'lAST' is a proposition here, but ltlf2dfa and flloat read it as the last step"),
        ("F end", "'end' is flloat's keyword for the end of the trace, false at every step"),
    ],
)
def test_keywords_in_another_tool_are_warned(text: str, message: str) -> None:
    (warning,) = parse(text).warnings
    assert message in warning.message


def test_quoted_names_are_never_keywords_and_never_warned() -> None:
    parsed = parse('X (G "faLse") & F "last" & "end"')
    assert parsed.warnings == ()
    assert fm.propositions(parsed.formula) == ("faLse", "last", "end")


def test_last_and_end_mean_the_last_step_and_false() -> None:
    assert parse_formula("last") is fm.WeakNext(fm.FALSE)
    assert parse_formula("F (a & last)") is fm.Eventually(fm.And(a, fm.WeakNext(fm.FALSE)))
    assert parse_formula("End") is fm.FALSE and parse_formula("LAST") is fm.WeakNext(fm.FALSE)


def test_names_like_keywords_are_printed_quoted() -> None:
    for name in ("last", "end", "faLse", "True", "xor"):
        f = fm.Eventually(fm.prop(name))
        assert parse(fm.to_string(f)) == parse(fm.to_string(f)) and parse_formula(fm.to_string(f)) is f
        assert parse(fm.to_string(f)).warnings == ()


def test_an_unknown_syntax_is_refused() -> None:
    with pytest.raises(InputError, match="unknown syntax 'lydia'"):
        parse("a", syntax="lydia")  # type: ignore[arg-type]
