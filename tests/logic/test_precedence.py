"""Precedence, associativity, alias spellings and proposition names (Spot's conventions)."""

from __future__ import annotations

import pytest
from hypothesis import given

from smc.errors import ParseError
from smc.logic import formula as fm
from smc.logic.formula import to_string
from smc.logic.parser import parse_formula as parse

from .strategies import SETTINGS, formulas

a, b, c = fm.prop("a"), fm.prop("b"), fm.prop("c")


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        # binary temporal operators: right-associative, one level for all four
        ("a U b U c", fm.Until(a, fm.Until(b, c))),
        ("a R b R c", fm.Release(a, fm.Release(b, c))),
        ("a W b M c", fm.WeakUntil(a, fm.StrongRelease(b, c))),
        ("a M b U c", fm.StrongRelease(a, fm.Until(b, c))),
        ("a U b R c", fm.Until(a, fm.Release(b, c))),
        # implication and equivalence: right-associative, one level
        ("a -> b -> c", fm.Implies(a, fm.Implies(b, c))),
        ("a <-> b <-> c", fm.Equiv(a, fm.Equiv(b, c))),
        ("a -> b <-> c", fm.Implies(a, fm.Equiv(b, c))),
        ("a <-> b -> c", fm.Equiv(a, fm.Implies(b, c))),
        # the Boolean cascade: -> < | < xor < &
        ("a | b & c", fm.Or(a, fm.And(b, c))),
        ("a & b | c", fm.Or(fm.And(a, b), c)),
        ("a xor b & c", fm.Xor(a, fm.And(b, c))),
        ("a & b xor c", fm.Xor(fm.And(a, b), c)),
        ("a | b xor c", fm.Or(a, fm.Xor(b, c))),
        ("a xor b | c", fm.Or(fm.Xor(a, b), c)),
        ("a xor b xor c", fm.Xor(fm.Xor(a, b), c)),  # left-associative
        ("a -> b | c", fm.Implies(a, fm.Or(b, c))),
        ("a | b -> c", fm.Implies(fm.Or(a, b), c)),
        # & binds looser than the binary temporal operators
        ("a U b & c", fm.And(fm.Until(a, b), c)),
        ("a & b U c", fm.And(a, fm.Until(b, c))),
        ("a U b | c", fm.Or(fm.Until(a, b), c)),
        # prefix operators bind tightest
        ("!a U b", fm.Until(fm.Not(a), b)),
        ("F a U b", fm.Until(fm.Eventually(a), b)),
        ("X a & b", fm.And(fm.Next(a), b)),
        ("G a -> F b", fm.Implies(fm.Always(a), fm.Eventually(b))),
        ("a U X b", fm.Until(a, fm.Next(b))),
        ("WX a U b", fm.Until(fm.WeakNext(a), b)),
        ("! F a", fm.Not(fm.Eventually(a))),
        ("G F a", fm.Always(fm.Eventually(a))),
        ("X !X a", fm.Next(fm.Not(fm.Next(a)))),
        ("!(a U b)", fm.Not(fm.Until(a, b))),
        ("F (a U b)", fm.Eventually(fm.Until(a, b))),
        # n-ary & and | are flattened, keeping the written order
        ("a & b & c", fm.And(a, b, c)),
        ("(a & b) & c", fm.And(a, b, c)),
        ("a & (b & c)", fm.And(a, b, c)),
        ("c | b | a", fm.Or(c, b, a)),
        ("((a))", a),
        ("(a)U(b)", fm.Until(a, b)),
    ],
)
def test_precedence_and_associativity(text: str, expected: fm.Formula) -> None:
    assert parse(text) is expected


#: Binary operators by binding strength, loosest first (Spot's table), with
#: whether each level groups to the right.
BINARY_LEVELS = [
    (("->", "<->"), True),
    (("|",), False),
    (("xor",), False),
    (("&",), False),
    (("U", "R", "W", "M"), True),
]


def _node(op: str, f: fm.Formula, g: fm.Formula) -> fm.Formula:
    return fm.Formula(op, (f, g)) if op not in ("&", "|") else (fm.And(f, g) if op == "&" else fm.Or(f, g))


@pytest.mark.parametrize("loose", range(len(BINARY_LEVELS)))
@pytest.mark.parametrize("tight", range(len(BINARY_LEVELS)))
def test_every_pair_of_binary_operators(loose: int, tight: int) -> None:
    """Every pair of levels, every operator: the tighter one groups first."""
    for p in BINARY_LEVELS[loose][0]:
        for q in BINARY_LEVELS[tight][0]:
            if loose < tight:
                assert parse(f"a {p} b {q} c") is _node(p, a, _node(q, b, c)), (p, q)
                assert parse(f"a {q} b {p} c") is _node(p, _node(q, a, b), c), (p, q)
            elif loose == tight:
                right = BINARY_LEVELS[loose][1]
                expected = _node(p, a, _node(q, b, c)) if right else _node(q, _node(p, a, b), c)
                assert parse(f"a {p} b {q} c") is expected, (p, q)
    for p in BINARY_LEVELS[loose][0]:  # prefix operators bind tighter than any binary one
        for prefix in ("!", "X", "WX", "F", "G"):
            assert parse(f"{prefix} a {p} b") is _node(p, fm.Formula(prefix, (a,)), b), (prefix, p)


@pytest.mark.parametrize(
    ("alias", "canonical"),
    [
        ("~a", "!a"), ("¬a", "!a"), ("~ ~a", "!!a"),
        ("a && b", "a & b"), ("a /\\ b", "a & b"), ("a ∧ b", "a & b"), ("a/\\b", "a & b"),
        ("a || b", "a | b"), ("a \\/ b", "a | b"), ("a ∨ b", "a | b"), ("a\\/b", "a | b"),
        ("a => b", "a -> b"), ("a → b", "a -> b"), ("a=>b", "a -> b"),
        ("a <=> b", "a <-> b"), ("a ↔ b", "a <-> b"), ("a<=>b", "a <-> b"),
        ("a ^ b", "a xor b"), ("a^b", "a xor b"),
        ("() a", "X a"), ("()a", "X a"), ("○a", "X a"), ("○ a", "X a"), ("X(a)", "X a"),
        ("<> a", "F a"), ("<>a", "F a"), ("◇a", "F a"),
        ("[] a", "G a"), ("[]a", "G a"), ("□a", "G a"), ("[]<>a", "G F a"), ("□◇a", "G F a"),
        ("a V b", "a R b"),
        ("1", "true"), ("⊤", "true"), ("0", "false"), ("⊥", "false"), ("1 U 0", "true U false"),
        # aliases keep the precedence of what they stand for
        ("a ∨ b ∧ c", "a | (b & c)"), ("a || b && c", "a | (b & c)"), ("a ^ b && c", "a xor (b & c)"),
        ("a => b => c", "a -> (b -> c)"), ("~a V b", "(!a) R b"), ("<> a U b", "(F a) U b"),
        ("a&&b||c", "(a & b) | c"), ("a->b", "a -> b"), ("a<->b", "a <-> b"), ("!a&b", "(!a) & b"),
    ],
)
def test_alias_spellings(alias: str, canonical: str) -> None:
    assert parse(alias) is parse(canonical)


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ('"F"', "F"),
        ('"U"', "U"),
        ('"WX"', "WX"),
        ('"true"', "true"),
        ('"xor"', "xor"),
        ('"1"', "1"),
        ('"room A"', "room A"),
        ('"say \\"hi\\""', 'say "hi"'),
        ('"back\\\\slash"', "back\\slash"),
        ('"a#b"', "a#b"),  # not a comment inside quotes
        ('"a"', "a"),  # quoting an identifier changes nothing
        ("xor1", "xor1"),
        ("true_", "true_"),
        ("falsey", "falsey"),
        ("x", "x"),
        ("_a", "_a"),
        ("aB9", "aB9"),
        ("mail_left", "mail_left"),
        ("aUb", "aUb"),  # starts lower-case: one name, not `a U b`
        ("fG", "fG"),
    ],
)
def test_proposition_names(text: str, name: str) -> None:
    assert parse(text) is fm.prop(name)


def test_quoted_names_are_not_keywords() -> None:
    assert parse('"true"') is not fm.TRUE
    assert parse('F "F"') is fm.Eventually(fm.prop("F"))
    assert parse('"G" U "room A"') is fm.Until(fm.prop("G"), fm.prop("room A"))
    assert to_string(parse('"F" & "room A"')) == '"F" & "room A"'


@pytest.mark.parametrize(
    ("text", "reading"),
    [
        # Operator letters glue to what follows, as Spot's lexer reads them.
        ("Fa", "F a"), ("GFa", "G F a"), ("Xa", "X a"), ("FGp0", "F G p0"), ("F_a", "F _a"),
        ("Fp0 -> (!p1 U p0)", "F p0 -> (!p1 U p0)"), ("GX a", "G X a"), ("XXXX b", "X X X X b"),
        ("GF(a)", "G F a"), ("Xor", "X or"), ("Fal", "F al"), ("G[]a", "G G a"), ("WXG a", "WX G a"),
        # ... and binary ones to what follows them, where an operator may stand.
        ("a Ub", "a U b"), ("(a)Ub", "a U b"), ("a WXb", "a W X b"), ("a Vb", "a R b"), ("a Mb", "a M b"),
        # A glued lower-case word is one name, as everywhere.
        ("aUb", '"aUb"'), ("fG", '"fG"'),
        # Capitalised constants, as in Spot and ltlf2dfa.
        ("True", "true"), ("FALSE", "false"), ("GFalse", "G false"),
    ],
)
def test_glued_operator_letters(text: str, reading: str) -> None:
    assert parse(text) is parse(reading.replace('"', ""))


@pytest.mark.parametrize("text", ["A", "Office", "G1", "F1", "X0", "WXa", "Falsey", "Ua", "FOO", "a U1", "X[2] a"])
def test_what_stays_ambiguous_is_an_error(text: str) -> None:
    """Capitalised names, an operator letter before a digit (Spot reads a name), F before "alse", Spot's X[n]."""
    with pytest.raises(ParseError):
        parse(text)


def test_line_breaks_and_comments_are_whitespace() -> None:
    assert parse("F (coffee  # first\n  & X F office)\n# done\n") is parse("F (coffee & X F office)")
    assert parse("a\r\n&\tb\x0c") is parse("a & b")


# Spot is the reference for these conventions; where it is installed (the
# `peers` extra), check our reading of random formulas against its parser.
def _spot_text(f: fm.Formula) -> str:
    """``f`` fully parenthesised in Spot's syntax, so that precedence cannot matter."""
    if f.op == "ap":
        return f'"{f.name}"'
    if f.op in ("true", "false"):
        return "1" if f.op == "true" else "0"
    if len(f.args) == 1:
        return f"{f.op}({_spot_text(f.args[0])})"
    return "(" + f" {f.op} ".join(f"({_spot_text(x)})" for x in f.args) + ")"


_SPOT_BINARY = ("&", "|", "->", "<->", "xor", "U", "R", "W", "M")


@SETTINGS
@given(formulas(max_depth=4, unary=("!", "X", "F", "G"), binary=_SPOT_BINARY))
def test_spot_reads_our_text_as_we_do(f: fm.Formula) -> None:
    spot = pytest.importorskip("spot")  # WX has no Spot spelling, so it is left out
    ours = spot.formula(to_string(f))
    assert spot.are_equivalent(ours, spot.formula(_spot_text(f))), to_string(f)


@pytest.mark.parametrize(
    "text",
    ["a U b U c", "a -> b -> c", "a | b & c", "a xor b & c", "a | b xor c", "!a U b", "F a U b", "X a & b",
     "a -> b <-> c", "a <-> b -> c", "a U b & c", "a & b U c", "a M b W c", "G a -> F b"],
)
def test_spot_agrees_on_the_table(text: str) -> None:
    spot = pytest.importorskip("spot")
    assert spot.are_equivalent(spot.formula(text), spot.formula(_spot_text(parse(text))))


@pytest.mark.parametrize(
    "text",
    ["a ~ b", "a ¬ b", "a = b", "a == b", "a - b", "a > b", "a <- b", "a <= b", "a ! b", "a X b", "a F b",
     "a G b", "a -> -> b", "a U U b", "(a) (b)", "a xor", "xor a", "a ^^ b", "a >< b", "a <> b"],
)
def test_only_the_documented_spellings_are_operators(text: str) -> None:
    with pytest.raises(ParseError):
        parse(text)
