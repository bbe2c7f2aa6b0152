"""Written automata and machines: labels written from guards are the labels' own text, and files keep their bytes.

The writers spell cubes straight from the BDD guards and stream JSON edges
(:meth:`smc.automata.bdd.Alphabet.label_text`,
:func:`smc.documents.render_table_document`); these tests hold them to the
slow, obvious path (every label built, then printed; ``json.dumps`` of the
whole document) and pin the bytes of a few files as they were written before.
"""

from __future__ import annotations

import hashlib

import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from smc import __version__
from smc.automata import translate
from smc.automata.bdd import Spelling
from smc.automata.hoa import _label
from smc.cli.main import cli
from smc.documents import Source, render_document, render_table_document, row_block
from smc.logic.boolexpr import to_string
from smc.logic.formula import Formula
from smc.logic.parser import parse_formula
from smc.machines.formats import dump_reward_machine
from smc.machines.reward import RewardMachine, reward_machine
from smc.machines.skill import dump_skill_machine, skill_machine, skill_machine_document

from .strategies import formulas

OFFICE = "(F (coffee & X F (mail & X F office)) | F (mail & X F (coffee & X F office))) & G !decoration"
QUOTED = 'F "a b" & G !"x\\"y" & F (c | "é")'
F10 = " & ".join(f"F p{i}" for i in range(1, 11))  # kept factored: 1,024 states, 59,049 edges

#: ``smc compile -e TEXT --emit E --format F``: the first 16 hex digits of the output's sha256 (with
#: the smc version written as VERSION), as smc wrote them before labels were written from guards.
PINNED = {
    (OFFICE, "dfa", "json"): "1b47d777c6d7a2e9",
    (OFFICE, "dfa", "yaml"): "339406c7d5b37b09",
    (OFFICE, "dfa", "hoa"): "ede39054d6f472ff",
    (OFFICE, "rm", "json"): "f6797c6d9e4ad71c",
    (OFFICE, "rm", "rm-txt"): "b35766b697363776",
    (QUOTED, "dfa", "json"): "1c15d907337acfb5",
    (QUOTED, "dfa", "hoa"): "ffb5dd21bf3d6438",
    ("G (p1 -> F p2) & G (p2 -> F p3) & G (p3 -> F p4) & G (p4 -> F p5)", "dfa", "json"): "2cf6c6e47d0fdcc3",
    ("G p1 | G p2 | G p3 | G p4 | G p5 | G p6", "rm", "yaml"): "13c64c97e9d72a8d",
    (F10, "dfa", "json"): "d40ac51512442f19",
    (OFFICE, "sm", "json"): "befe24ca3c6e7b2e",
    ("F p1 & F p2 & F p3 & F p4 & F p5 & F p6", "sm", "json"): "b6c0dafc0f2e837a",
}


def test_files_keep_their_bytes():
    runner = CliRunner()
    for (text, emit, format_name), digest in PINNED.items():
        result = runner.invoke(cli, ["compile", "-e", text, "--emit", emit, "--format", format_name])
        assert result.exit_code == 0, result.output
        written = result.stdout.replace(__version__, "VERSION", 1).encode()
        assert hashlib.sha256(written).hexdigest()[:16] == digest, (text, emit, format_name)


def _both_ways(formula: Formula) -> None:
    """Label texts written from guards equal the labels built and printed, in smc's syntax and HOA's."""
    labelled = translate(formula)  # labels built: every state's edges
    written = translate(formula)  # labels written from guards (none built before)
    index = {name: i for i, name in enumerate(labelled.propositions)}
    for spelling, write in ((Spelling(to_string, " & "), to_string), (Spelling(lambda e: _label(e, index), "&"), None)):
        for state in range(labelled.states):
            expected = [(e.target, write(e.label) if write else _label(e.label, index)) for e in labelled.successors(state)]
            assert written.label_texts(state, spelling) == expected, (formula, state)
    assert written.edges == labelled.edges  # and writing them left nothing behind that reads differently


@settings(max_examples=60, deadline=None)
@given(formulas(max_leaves=8))
def test_label_texts_are_the_labels_text(formula):
    _both_ways(formula)


def test_label_texts_of_factored_products_and_of_long_cubes():
    # kept factored: merged guards (clauses), cubes, and cubes under common literals
    _both_ways(parse_formula(" & ".join(f"G F p{i}" for i in range(1, 9))))
    _both_ways(parse_formula(" & ".join(f"G F p{i}" for i in range(1, 8)) + " & F q1 & F q2 & F q3"))
    _both_ways(parse_formula(" | ".join(f"F G p{i}" for i in range(1, 8)) + " | G q1 | G q2"))
    _both_ways(parse_formula(" & ".join(f"G p{i}" for i in range(1, 90)) + " & F q"))  # a cube of 90 literals
    _both_ways(parse_formula(QUOTED))


def _labelled(machine: RewardMachine) -> RewardMachine:
    """``machine`` with every edge's label made (so written from the label, not the guard)."""
    for edge in machine.edges:
        assert edge.label is not None
    return machine


def _machines_both_ways(formula: Formula) -> None:
    """Reward and skill machines written from guards are the files written from their labels."""
    dfa = translate(formula)
    for repeat in (False, True):
        written, labelled = reward_machine(dfa, repeat=repeat), _labelled(reward_machine(dfa, repeat=repeat))
        assert dump_reward_machine(written) == dump_reward_machine(labelled), (formula, repeat)
        if dfa.is_empty:
            continue
        source = Source(str(formula))
        sm = skill_machine(reward_machine(dfa, repeat=repeat), source=source)
        labelled_sm = skill_machine(_labelled(reward_machine(dfa, repeat=repeat)), source=source)
        streamed = dump_skill_machine(sm)
        assert streamed == dump_skill_machine(labelled_sm) == render_document(skill_machine_document(sm), "json")


@settings(max_examples=40, deadline=None)
@given(formulas(max_leaves=8))
def test_machines_written_from_guards_are_their_labels_text(formula):
    _machines_both_ways(formula)


def test_machines_written_from_guards_of_factored_products():
    _machines_both_ways(parse_formula(" & ".join(f"G F p{i}" for i in range(1, 6)) + " & F q1 & F q2"))
    _machines_both_ways(parse_formula(OFFICE))
    _machines_both_ways(parse_formula(QUOTED))


_VALUES = st.one_of(
    st.integers(-(10**12), 10**12), st.floats(), st.text(max_size=8), st.none(), st.booleans(),
)


@settings(max_examples=150, deadline=None)
@given(
    st.dictionaries(st.text(max_size=4), st.one_of(_VALUES, st.lists(_VALUES, max_size=3)), max_size=3),
    st.lists(st.text(max_size=4), min_size=1, max_size=3, unique=True),
    st.data(),
)
def test_streamed_json_is_the_documents_json(head, columns, data):
    """Rows in blocks (each with some leading values fixed, some empty) write the document ``json.dumps`` writes."""
    key = data.draw(st.text(max_size=5).filter(lambda k: k not in head))
    width = len(columns)
    blocks, rows = [], []
    for fixed_count in data.draw(st.lists(st.integers(0, width - 1), max_size=4)):
        fixed = data.draw(st.tuples(*[_VALUES] * fixed_count))
        drawn = data.draw(st.lists(st.tuples(*[_VALUES] * (width - fixed_count)), max_size=3))
        rows += [fixed + row for row in drawn]
        blocks.append((fixed, tuple(zip(*drawn)) or ((),) * (width - fixed_count)))
    tail = data.draw(st.dictionaries(st.text(max_size=4).filter(lambda k: k not in head and k != key),
                                     st.one_of(_VALUES, st.lists(_VALUES, max_size=3)), max_size=2))
    table = [dict(zip(columns, row, strict=True)) for row in rows]
    for format_name in ("json", "yaml"):
        expected = render_document({**head, key: table, **tail}, format_name)
        assert render_table_document(head, key, columns, blocks, format_name, tail) == expected
        assert render_table_document(head, key, columns, [row_block(rows, width)], format_name, tail) == expected


def test_a_block_must_cover_the_columns():
    with pytest.raises(ValueError, match="1 fixed and 0 varying columns for 1"):
        render_table_document({}, "edges", ["a"], [((1,), ())], "json")
    with pytest.raises(ValueError, match="0 fixed and 1 varying columns for 2"):
        render_table_document({}, "edges", ["a", "b"], [((), ((1,),))], "json")


def test_percent_signs_in_keys_and_values_are_written_as_they_are():
    # The block templates are %-formatted twice: a key or a fixed value holding "%s" must stay text.
    columns = ["of %s", "100%"]
    rows = [("a%sb", "%d%%"), ("a%sb", "%s")]
    expected = render_document({"k%s": 1, "edges": [dict(zip(columns, row, strict=True)) for row in rows]}, "json")
    blocks = [(("a%sb",), (("%d%%", "%s"),))]
    assert render_table_document({"k%s": 1}, "edges", columns, blocks, "json") == expected
