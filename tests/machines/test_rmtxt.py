"""The reward-machines text format: export, import, round trips and located errors."""

from __future__ import annotations

import itertools

import pytest
from hypothesis import given, settings

from automata.strategies import assert_partitions, formulas, letters
from smc.automata import translate
from smc.errors import FormatError
from smc.logic import boolexpr as bx
from smc.logic.parser import parse_formula
from smc.machines import reward_machine
from smc.machines.rmtxt import read_rm_txt, write_rm_txt

# The office task 1 file of the public reward-machines code: f = coffee, g = office, n = decoration.
PUBLIC_T1 = """0 # initial state
[2] # terminal state
(0,0,'!f&!n',ConstantRewardFunction(0))
(0,1,'f&!n',ConstantRewardFunction(0))
(1,1,'!g&!n',ConstantRewardFunction(0))
(1,2,'g&!n',ConstantRewardFunction(1))"""


def test_export_of_the_office_task():
    machine = reward_machine(translate(parse_formula("F (coffee & X F office) & G !decoration")))
    assert write_rm_txt(machine) == (
        "0 # initial state\n"
        "[2, 3] # terminal states\n"
        "(0,0,'!coffee&!decoration',ConstantRewardFunction(0))\n"
        "(0,1,'coffee&!decoration',ConstantRewardFunction(0))\n"
        "(0,3,'decoration',ConstantRewardFunction(0))\n"
        "(1,1,'!office&!decoration',ConstantRewardFunction(0))\n"
        "(1,2,'office&!decoration',ConstantRewardFunction(1))\n"
        "(1,3,'decoration',ConstantRewardFunction(0))\n"
    )


def _same_behaviour(a, b, props) -> None:
    for state in range(a.states):
        for letter in letters(props):
            assert a.step(state, letter) == b.step(state, letter), (state, letter)


@settings(max_examples=80, deadline=None)
@given(formulas())
def test_round_trip(f):
    for repeat in (False, True):
        machine = reward_machine(translate(f), repeat=repeat)
        back, warnings = read_rm_txt(write_rm_txt(machine), "t.txt")
        assert warnings == ()
        assert (back.states, back.initial) == (machine.states, machine.initial)
        assert (back.terminal_states, back.accepting_states) == (machine.terminal_states, machine.accepting_states)
        assert set(back.propositions) <= set(machine.propositions)
        _same_behaviour(back, machine, machine.propositions)


def test_import_of_the_public_file_completes_it():
    machine, warnings = read_rm_txt(PUBLIC_T1, "t1.txt")
    assert machine.propositions == ("f", "n", "g")
    assert warnings == (
        "t1.txt: state 0 has no edge for 'n'; added an edge to a failure state (reward 0)",
        "t1.txt: state 1 has no edge for 'n'; added an edge to a failure state (reward 0)",
    )
    assert machine.states == 4 and machine.terminal_states == {2, 3} and machine.accepting_states == {2}
    assert machine.step(1, {"g", "n"}) == (3, 0.0)  # not the task's reward
    assert machine.step(1, {"g"}) == (2, 1.0)
    assert_partitions(machine)


def test_lenient_spelling():
    text = (
        "# comments and blank lines are fine\n\n"
        "  3   # initial\n"
        "[ 7, ]\n"
        '( 3 , 7 , " a & ! b | c " , ConstantRewardFunction( 0.5 ) )  # a comment with a # inside\n'
        "(3,3,'!a&!c|b&!c',ConstantRewardFunction(-1))\n"
        "(3,3,'b&!c',ConstantRewardFunction(-1))\n"  # repeats part of an edge with the same target and reward
        "(7,3,'True',ConstantRewardFunction(5))\n"
    )
    machine, warnings = read_rm_txt(text, "x.txt")
    assert warnings == ("x.txt:8: edge out of terminal state 7 ignored",)
    assert machine.initial == 0 and machine.terminal_states == {1} and machine.accepting_states == {1}
    assert machine.step(0, {"a"}) == (1, 0.5)
    assert machine.step(0, {"b"}) == (0, -1.0)
    assert [bx.to_string(e.label) for e in machine.edges] == ["!a & !c | b & !c", "a & !b | c", "true"]


@pytest.mark.parametrize(
    "text, line, column, message",
    [
        ("", 1, None, "needs an initial-state line and a terminal-states line"),
        ("x\n[]", 1, 1, "expected the initial state"),
        ("0\n2", 2, 1, "expected the terminal states as a list"),
        ("0\n[1]\n(0,1,'a',RewardControl())", 3, 1, "expected an edge"),
        ("0\n[1]\n(0,1,'a&(b)',ConstantRewardFunction(1))", 3, 9, "expected a proposition, True or False"),
        ("0\n[1]\n(0,1,'a|',ConstantRewardFunction(1))", 3, 9, "found 'nothing'"),
        ("0\n[1]\n(0,1,'a',ConstantRewardFunction(1))\n(0,0,'a&b',ConstantRewardFunction(0))", 4, None,
         "edges on lines 3 and 4 both leave state 0 on 'a & b'"),
        ("0\n[1]\n(0,1,'a',ConstantRewardFunction(1))\n(0,1,'a',ConstantRewardFunction(2))", 4, None,
         "disagree on target or reward"),
    ],
)
def test_errors_name_file_and_line(text, line, column, message):
    with pytest.raises(FormatError, match=message.replace("(", r"\(")) as caught:
        read_rm_txt(text, "bad.txt")
    error = caught.value
    assert (error.file, error.line, error.column) == ("bad.txt", line, column)
    if column is not None:
        assert error.context().splitlines()[0].strip() == text.splitlines()[line - 1].strip()


def test_export_refuses_names_the_format_cannot_spell():
    machine = reward_machine(translate(parse_formula('F "door open"')))
    with pytest.raises(FormatError, match="cannot be written in the rm-txt format"):
        write_rm_txt(machine)


def test_unsatisfiable_label_is_ignored_with_a_warning():
    text = "0\n[1]\n(0,1,'a&!a',ConstantRewardFunction(1))\n(0,0,'True',ConstantRewardFunction(0))"
    machine, warnings = read_rm_txt(text)
    assert warnings == ("<string>:3: label 'a & !a' matches no letter; edge ignored",)
    assert all(machine.step(0, set(s)) == (0, 0.0) for s in itertools.chain([()], [("a",)]))
