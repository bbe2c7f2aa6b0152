"""Formula objects: propositions, hash-consing, immutability, hashing and pickling, size limits."""

from __future__ import annotations

import copy
import pickle
import subprocess
import sys
import time

import pytest
from hypothesis import given

from smc.errors import ParseError
from smc.logic import formula as fm
from smc.logic.formula import to_string
from smc.logic.parser import MAX_DEPTH
from smc.logic.parser import parse_formula as parse

from .strategies import SETTINGS, formulas, names


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("c & (b U a) & c & X b", ("c", "b", "a")),
        ("F (coffee & X F office) & G !decoration", ("coffee", "office", "decoration")),
        ('"room A" U (b | "room A")', ("room A", "b")),
        ("true U false", ()),
        ("a", ("a",)),
        ("!(z -> y) <-> x xor z", ("z", "y", "x")),
    ],
)
def test_propositions_in_order_of_first_appearance(text: str, expected: tuple[str, ...]) -> None:
    assert fm.propositions(parse(text)) == expected


@SETTINGS
@given(formulas(name_strategy=names()))
def test_propositions_follow_the_printed_text(f: fm.Formula) -> None:
    # First appearance in the tree is first appearance in the canonical text.
    leaves = [n for n in fm.subformulas(f) if n.op == "ap"]
    assert set(fm.propositions(f)) == {n.name for n in leaves}
    assert len(fm.propositions(f)) == len(set(fm.propositions(f)))
    assert fm.propositions(parse(to_string(f))) == fm.propositions(f)


def test_structurally_equal_formulas_are_one_object() -> None:
    assert parse("a & b") is parse("a&b")
    assert parse("a && b") is parse("a ∧ b") is fm.And(fm.prop("a"), fm.prop("b"))
    assert parse("F (coffee & X F office)") is parse("<> (coffee /\\ () <> office)")
    assert fm.prop("a") is parse("a") is parse('"a"')
    assert fm.And(fm.And(fm.prop("a"), fm.prop("b")), fm.prop("c")) is fm.And(fm.prop("a"), fm.prop("b"), fm.prop("c"))
    # structure, not meaning: operand order and spelling of the tree matter
    assert parse("a & b") is not parse("b & a")
    assert parse("a R b") is not parse("!(!a U !b)")


def test_nodes_no_formula_uses_are_freed_and_parsing_restores_the_collector() -> None:
    import gc
    import weakref

    text = " & ".join(f"G (fresh{i} -> F other{i})" for i in range(2000))
    assert gc.isenabled()
    f = parse(text)
    assert gc.isenabled()  # the parser pauses the collector and puts it back
    probe = weakref.ref(f.args[-1])
    del f
    gc.collect()
    assert probe() is None
    # a node built again after its formula went is a new, working node
    assert parse("G (fresh1999 -> F other1999)").args[0].args[0].name == "fresh1999"


def test_constructor_edge_cases() -> None:
    assert fm.And() is fm.TRUE and fm.Or() is fm.FALSE
    assert fm.And(fm.prop("a")) is fm.prop("a")
    with pytest.raises(ValueError):
        fm.prop("")


@pytest.mark.parametrize("attribute", ["op", "args", "name", "depth", "size", "anything"])
def test_formulas_are_immutable(attribute: str) -> None:
    f = parse("a U b")
    with pytest.raises(AttributeError):
        setattr(f, attribute, None)
    with pytest.raises(AttributeError):
        delattr(f, attribute)
    assert f is parse("a U b") and f.op == "U" and f.args == (fm.prop("a"), fm.prop("b"))


def test_hashing() -> None:
    table = {parse("a U b"): "until", parse("G !decoration"): "safety"}
    assert table[parse("a  U\nb")] == "until"
    assert table[parse("[] ~decoration")] == "safety"
    assert hash(parse("F a")) == hash(fm.Eventually(fm.prop("a")))


@SETTINGS
@given(formulas(name_strategy=names()))
def test_pickling_and_copying_give_back_the_same_object(f: fm.Formula) -> None:
    assert pickle.loads(pickle.dumps(f)) is f
    assert copy.copy(f) is f
    assert copy.deepcopy(f) is f


def test_pickles_cross_processes() -> None:
    f = parse('F ("room A" & X F office) & G !decoration')
    code = (
        "import pickle, sys; from smc.logic.formula import to_string; "
        "print(to_string(pickle.loads(sys.stdin.buffer.read())))"
    )
    out = subprocess.run([sys.executable, "-c", code], input=pickle.dumps(f), capture_output=True, check=True)
    assert out.stdout.decode().strip() == to_string(f)


def test_depth_and_size() -> None:
    assert fm.prop("a").depth == 1 and fm.prop("a").size == 1
    f = parse("X (a & b & c)")
    assert f.depth == 3 and f.size == 5
    assert parse("((((a))))").depth == 1


def test_operator_depth_limit() -> None:
    """Up to MAX_DEPTH nested operators are accepted; parentheses do not count."""
    deepest = parse("X " * MAX_DEPTH + "a")
    assert deepest.depth == MAX_DEPTH + 1
    with pytest.raises(ParseError, match=f"more than {MAX_DEPTH} operators deep"):
        parse("X " * (MAX_DEPTH + 1) + "a")
    with pytest.raises(ParseError, match="operators deep"):
        parse("!" * 10_000 + "a")
    assert parse("(" * 10_000 + "a" + ")" * 10_000) is fm.prop("a")
    assert parse("(" * 10_000 + "a & b" + ")" * 10_000) is parse("a & b")


def test_depth_error_points_into_the_input() -> None:
    text = "G " + "(a U " * 1_200 + "b" + ")" * 1_200
    with pytest.raises(ParseError) as caught:
        parse(text)
    error = caught.value
    assert error.line == 1 and text[error.column - 1] == "U"


@pytest.mark.parametrize(
    "make",
    [
        pytest.param(lambda n: " | ".join(f"p{i}" for i in range(n)), id="flat-or"),
        pytest.param(lambda n: " & ".join(f"p{i}" for i in range(n)), id="flat-and"),
        pytest.param(lambda n: "".join(f"(p{i} & " for i in range(n)) + "q" + ")" * n, id="right-nested-and"),
        pytest.param(lambda n: "(" * n + "p" + "".join(f" | p{i})" for i in range(n)), id="left-nested-or"),
    ],
)
def test_long_chains_parse_in_linear_time(make) -> None:
    """Chains of & and | are built once: 30,000 operands take well under a second, not minutes."""
    n = 30_000
    text = make(n)
    start = time.perf_counter()
    f = parse(text)
    elapsed = time.perf_counter() - start
    assert f.op in ("&", "|") and len(f.args) >= n and f.depth == 2
    assert elapsed < 15, f"{elapsed:.1f} s for {len(text)} characters"
