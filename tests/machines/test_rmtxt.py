"""The reward-machines text format: export, import, round trips and located errors.

Both directions are checked against :mod:`reference_rm`, a model of how the
reward-machines code (the format's origin) loads and steps a file: an
exported machine must mean the same there, and an imported file must mean
here what it means there, except where smc deliberately reads it more
sanely (uncovered letters, replaced lines), which it then says.
"""

from __future__ import annotations

import itertools
import time
from collections import deque
from pathlib import Path

import pytest
from automata.strategies import assert_partitions, formulas, letters
from hypothesis import given, settings
from hypothesis import strategies as st

from smc.automata import translate
from smc.errors import FormatError
from smc.limits import MAX_NUMBER_LENGTH
from smc.logic import boolexpr as bx
from smc.logic.parser import parse_formula
from smc.logic.taskfile import read_task
from smc.machines import reward_machine
from smc.machines.reward import RewardMachine, RMEdge
from smc.machines.rmtxt import MAX_OVERLAP_WARNINGS, MAX_PROPOSITIONS, read_rm_txt, write_rm_txt

from .reference_rm import TERMINAL, ReferenceMachine, evaluate_dnf, parse_edge, parse_literal

TASKS = sorted((Path(__file__).resolve().parents[2] / "tasks").rglob("*.ltl"))

# Shaped like the office task 1 of the reward-machines code: f = coffee, g = office, n = decoration.
OFFICE_T1 = """0 # initial state
[2] # terminal state
(0,0,'!f&!n',ConstantRewardFunction(0))
(0,1,'f&!n',ConstantRewardFunction(0))
(1,1,'!g&!n',ConstantRewardFunction(0))
(1,2,'g&!n',ConstantRewardFunction(1))"""

# Shaped like its craft tasks 5 to 10: from state 0, 'a & f' matches two lines.
CRAFT_T5 = """0 # initial state
[1] # terminal state
(0,0,'!a&!f',ConstantRewardFunction(0))
(0,2,'f',ConstantRewardFunction(0))
(0,3,'a',ConstantRewardFunction(0))
(2,2,'!a',ConstantRewardFunction(0))
(2,4,'a',ConstantRewardFunction(0))
(3,3,'!f',ConstantRewardFunction(0))
(3,4,'f',ConstantRewardFunction(0))
(4,1,'e',ConstantRewardFunction(1))
(4,4,'!e',ConstantRewardFunction(0))"""

# Shaped like its water tasks: the initial state is not 0, 'True' labels, no failure sink.
WATER = """1 # initial state
[2] # terminal state
(0,0,'!b',ConstantRewardFunction(0))
(0,2,'b',ConstantRewardFunction(1))
(1,1,'!a',ConstantRewardFunction(0))
(1,0,'a',ConstantRewardFunction(0))
(2,2,'True',ConstantRewardFunction(0))"""


def assert_reference_reads(machine: RewardMachine, text: str) -> None:
    """The reference loader's reading of ``text`` behaves as ``machine`` on every trace.

    Rewards agree step by step; where ``machine`` accepts the reference is
    done; where it fails, the reference sits in a state that loops on every
    letter without reward (its episode then runs on, earning nothing).
    """
    reference = ReferenceMachine(text)
    all_letters = letters(machine.propositions)
    absorbing: dict[int, bool] = {}  # reference state -> loops on every letter without reward
    seen = {(machine.initial, reference.initial)}
    queue = deque(seen)
    while queue:
        ours, theirs = queue.popleft()
        for letter in all_letters:
            target, reward = machine.step(ours, letter)
            their_target, their_reward, done = reference.step(theirs, letter)
            assert reward == their_reward, (ours, theirs, sorted(letter))
            assert done == (target in machine.accepting_states), (ours, theirs, sorted(letter))
            if target in machine.failure_states:
                if their_target not in absorbing:
                    absorbing[their_target] = all(
                        reference.step(their_target, x) == (their_target, 0.0, False) for x in all_letters
                    )
                assert absorbing[their_target], (ours, theirs, sorted(letter))
            elif not done and (target, their_target) not in seen:
                seen.add((target, their_target))
                queue.append((target, their_target))


def assert_same_machine(a: RewardMachine, b: RewardMachine) -> None:
    """``a`` and ``b`` pay the same rewards and end the same way on every trace."""
    props = sorted(set(a.propositions) | set(b.propositions))
    seen = {(a.initial, b.initial)}
    queue = deque(seen)
    while queue:
        x, y = queue.popleft()
        assert (x in a.accepting_states, x in a.terminal_states) == (y in b.accepting_states, y in b.terminal_states)
        if x in a.terminal_states:
            continue
        for letter in letters(props):
            (x2, r), (y2, s) = a.step(x, letter), b.step(y, letter)
            assert r == s, (x, y, sorted(letter))
            if (x2, y2) not in seen:
                seen.add((x2, y2))
                queue.append((x2, y2))


def assert_agrees_with_reference(text: str, machine: RewardMachine) -> None:
    """smc's reading of ``text`` steps like the reference's, except on letters no line covers.

    smc numbers the file's states ``0 ..`` in increasing order; on a letter
    no line of a state covers, smc enters its added failure state.
    """
    reference = ReferenceMachine(text)
    lines = text.strip().split("\n")
    named = {parse_literal(lines[0]), *parse_literal(lines[1])}
    for line in lines[2:]:
        named.update(parse_edge(line)[:2])
    number = {state: i for i, state in enumerate(sorted(named))}
    for state, targets in reference.delta_u.items():
        for letter in letters(machine.propositions):
            ours, our_reward = machine.step(number[state], letter)
            if not any(evaluate_dnf(dnf, letter) for dnf in targets.values()):
                assert ours in machine.failure_states and our_reward == 0.0, (state, sorted(letter))
                continue
            target, reward, done = reference.step(state, letter)
            assert our_reward == reward, (state, sorted(letter))
            assert (ours in machine.accepting_states) == done, (state, sorted(letter))
            assert done or ours == number[target], (state, sorted(letter))


# --- export -----------------------------------------------------------------------------------------------------


def test_export_of_the_office_task():
    machine = reward_machine(translate(parse_formula("F (coffee & X F office) & G !decoration")))
    assert write_rm_txt(machine) == (
        "0 # initial state\n"
        "[2] # terminal states\n"
        "(0,0,'!coffee&!decoration',ConstantRewardFunction(0))\n"
        "(0,1,'coffee&!decoration',ConstantRewardFunction(0))\n"
        "(0,3,'decoration',ConstantRewardFunction(0))\n"
        "(1,1,'!office&!decoration',ConstantRewardFunction(0))\n"
        "(1,2,'office&!decoration',ConstantRewardFunction(1))\n"
        "(1,3,'decoration',ConstantRewardFunction(0))\n"
        "(3,3,'True',ConstantRewardFunction(0))\n"
    )


def test_the_old_export_meant_another_machine_to_the_reference():
    # Listing both terminal states made the loader overwrite the accepting edge
    # (1,2) by the failure edge (1,3): coffee then office paid 0 there.
    old = (
        "0\n[2, 3]\n(0,0,'!coffee&!decoration',ConstantRewardFunction(0))\n"
        "(0,1,'coffee&!decoration',ConstantRewardFunction(0))\n(0,3,'decoration',ConstantRewardFunction(0))\n"
        "(1,1,'!office&!decoration',ConstantRewardFunction(0))\n(1,2,'office&!decoration',ConstantRewardFunction(1))\n"
        "(1,3,'decoration',ConstantRewardFunction(0))"
    )
    reference = ReferenceMachine(old)
    state, _, _ = reference.step(0, {"coffee"})
    assert reference.step(state, {"office"}) == (TERMINAL, 0.0, True)
    machine = reward_machine(translate(parse_formula("F (coffee & X F office) & G !decoration")))
    new = ReferenceMachine(write_rm_txt(machine))
    state, _, _ = new.step(0, {"coffee"})
    assert new.step(state, {"office"}) == (TERMINAL, 1.0, True)


@pytest.mark.parametrize("path", TASKS, ids=lambda p: f"{p.parent.name}/{p.name}")
@pytest.mark.parametrize("repeat", [False, True])
def test_every_shipped_task_means_the_same_to_the_reference(path: Path, repeat: bool):
    machine = reward_machine(translate(read_task(path).formula), repeat=repeat)
    text = write_rm_txt(machine)
    assert "\n\n" not in text  # the reference loader cannot read blank lines
    assert_reference_reads(machine, text)
    back, warnings = read_rm_txt(text, "t.txt")
    assert warnings == ()
    assert_same_machine(back, machine)


@settings(max_examples=60, deadline=None)
@given(formulas(), st.booleans())
def test_export_means_the_same_to_the_reference(f, repeat):
    machine = reward_machine(translate(f), repeat=repeat)
    text = write_rm_txt(machine)
    assert_reference_reads(machine, text)
    back, warnings = read_rm_txt(text, "t.txt")
    assert warnings == ()
    assert_same_machine(back, machine)
    assert_partitions(back)


def test_repeating_task_reaches_a_copy_of_the_start_with_the_reward():
    machine = reward_machine(translate(parse_formula("F a")), repeat=True)
    assert write_rm_txt(machine) == (
        "0 # initial state\n"
        "[] # terminal states\n"
        "(0,0,'!a',ConstantRewardFunction(0))\n"
        "(0,1,'a',ConstantRewardFunction(1))\n"
        "(1,0,'!a',ConstantRewardFunction(0))\n"
        "(1,1,'a',ConstantRewardFunction(1))\n"
    )


def test_export_refuses_names_the_format_cannot_spell():
    machine = reward_machine(translate(parse_formula('F "door open"')))
    with pytest.raises(FormatError, match="cannot be written in the rm-txt format"):
        write_rm_txt(machine)


def test_export_refuses_two_rewards_into_terminal_states():
    machine = RewardMachine(
        propositions=("a",), initial=0, states=3, terminal_states=frozenset({1, 2}),
        accepting_states=frozenset({1, 2}),
        edges=(RMEdge(0, 1, bx.var("a"), 1.0), RMEdge(0, 2, bx.neg(bx.var("a")), 2.0),
               RMEdge(1, 1, bx.B_TRUE, 0.0), RMEdge(2, 2, bx.B_TRUE, 0.0)),
    )
    with pytest.raises(FormatError, match="state 0 enters accepting states with different rewards"):
        write_rm_txt(machine)


# --- import -----------------------------------------------------------------------------------------------------


def test_import_of_an_office_file_completes_it_and_says_what_the_reference_does():
    machine, warnings = read_rm_txt(OFFICE_T1, "t1.txt")
    assert machine.propositions == ("f", "n", "g")
    assert warnings == (
        "t1.txt: state 0 has no edge for 'n'; added an edge to a failure state (reward 0)",
        "t1.txt: state 1 has no edge for 'n'; added an edge to a failure state (reward 0); the reward-machines "
        "code ends the episode on those letters paying 1 (the reward of line 6)",
    )
    assert machine.states == 4 and machine.terminal_states == {2, 3} and machine.accepting_states == {2}
    assert machine.step(1, {"g", "n"}) == (3, 0.0)
    assert machine.step(1, {"g"}) == (2, 1.0)
    assert_partitions(machine)
    # The difference, on the reference: coffee, then a decoration, pays the task's reward.
    reference = ReferenceMachine(OFFICE_T1)
    assert reference.step(1, {"n"}) == (TERMINAL, 1.0, True)
    assert_agrees_with_reference(OFFICE_T1, machine)


def test_overlapping_lines_are_read_first_match_with_a_warning():
    machine, warnings = read_rm_txt(CRAFT_T5, "t5.txt")
    assert warnings == (
        "t5.txt:5: lines 4 and 5 both leave state 0 on 'a & f'; line 4 takes those letters "
        "(the first matching line wins, as in the reward-machines code)",
    )
    assert machine.step(0, {"a", "f"}) == (2, 0.0)  # state 2 of the file, the target of line 4
    assert_agrees_with_reference(CRAFT_T5, machine)
    assert_partitions(machine)


def test_a_line_hidden_by_earlier_ones_is_never_taken():
    text = "0\n[1]\n(0,1,'a',ConstantRewardFunction(1))\n(0,2,'a&b',ConstantRewardFunction(0))\n" \
           "(0,0,'!a',ConstantRewardFunction(0))\n(2,2,'True',ConstantRewardFunction(0))"
    machine, warnings = read_rm_txt(text, "x.txt")
    assert warnings == ("x.txt:4: lines 3 and 4 both leave state 0 on 'a & b'; line 4 is never taken "
                        "(the first matching line wins, as in the reward-machines code)",)
    assert machine.step(0, {"a", "b"}) == (1, 1.0)
    assert_agrees_with_reference(text, machine)


def test_water_shaped_file_reads_as_the_reference_does():
    machine, warnings = read_rm_txt(WATER, "t1.txt")
    assert warnings == ("t1.txt:7: edge out of terminal state 2 ignored",)
    assert machine.initial == 1 and machine.accepting_states == {2}
    assert_agrees_with_reference(WATER, machine)


def test_lines_the_reference_would_replace_are_read_and_warned():
    text = "0\n[1]\n(0,0,'a',ConstantRewardFunction(0))\n(0,0,'b',ConstantRewardFunction(0))\n" \
           "(0,1,'!a&!b',ConstantRewardFunction(1))"
    machine, warnings = read_rm_txt(text, "x.txt")
    assert warnings == (
        "x.txt:4: lines 3 and 4 both lead from state 0 to state 0; the reward-machines code keeps only line 4 "
        "(its label and reward), smc reads every line",
    )
    assert machine.step(0, {"a"}) == (0, 0.0)
    assert ReferenceMachine(text).step(0, {"a"}) == (TERMINAL, 1.0, True)  # what the replacement does there


def test_edges_into_two_terminal_states_are_one_edge_to_the_reference():
    text = "0\n[1, 2]\n(0,1,'a',ConstantRewardFunction(1))\n(0,2,'!a',ConstantRewardFunction(0))"
    machine, warnings = read_rm_txt(text, "x.txt")
    assert warnings == (
        "x.txt:4: lines 3 and 4 both enter a terminal state from state 0 (states 1, 2, one state to the "
        "reward-machines code); the reward-machines code keeps only line 4 (its label and reward), smc reads "
        "every line",
    )
    assert machine.step(0, {"a"}) == (1, 1.0) and machine.accepting_states == {1}


def test_an_absorbing_state_without_reward_is_a_failure_state():
    text = "0\n[1]\n(0,1,'a',ConstantRewardFunction(1))\n(0,2,'!a',ConstantRewardFunction(0))\n" \
           "(2,2,'True',ConstantRewardFunction(0))"
    machine, warnings = read_rm_txt(text)
    assert warnings == ()
    assert machine.failure_states == {2} and machine.accepting_states == {1}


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
    assert warnings == (
        "x.txt:8: edge out of terminal state 7 ignored",
        "x.txt:7: lines 6 and 7 both lead from state 3 to state 3; the reward-machines code keeps only line 7 "
        "(its label and reward), smc reads every line",
    )
    assert machine.initial == 0 and machine.terminal_states == {1} and machine.accepting_states == {1}
    assert machine.step(0, {"a"}) == (1, 0.5)
    assert machine.step(0, {"b"}) == (0, -1.0)
    assert [bx.to_string(e.label) for e in machine.edges] == ["!a & !c | b & !c", "a & !b | c", "true"]


_LETTERS = ("a", "b", "c")


@st.composite
def reference_style_files(draw) -> str:
    """Files as the reward-machines repository writes them: one-letter names, 'True', overlaps, no sink."""
    states = draw(st.integers(2, 4))
    terminal = states  # one terminal state, numbered last
    literals = st.sampled_from([*_LETTERS, *(f"!{x}" for x in _LETTERS)])
    term = st.lists(literals, min_size=1, max_size=2, unique=True).map("&".join)
    label = st.one_of(st.just("True"), st.lists(term, min_size=1, max_size=2).map("|".join))
    lines = [str(draw(st.integers(0, states - 1))), f"[{terminal}]"]
    for source in range(states):
        targets = draw(st.lists(st.integers(0, terminal), min_size=1, max_size=3, unique=True))
        for target in targets:  # one line per target: the reference keeps no other
            reward = 1 if target == terminal else 0
            lines.append(f"({source},{target},'{draw(label)}',ConstantRewardFunction({reward}))")
    return "\n".join(lines)


@settings(max_examples=150, deadline=None)
@given(reference_style_files())
def test_import_agrees_with_the_reference(text):
    machine, warnings = read_rm_txt(text, "r.txt")
    assert not any("keeps only line" in w for w in warnings)
    assert_agrees_with_reference(text, machine)
    assert_partitions(machine)


@pytest.mark.parametrize(
    "text, line, column, message",
    [
        ("", 1, None, "needs an initial-state line and a terminal-states line"),
        ("x\n[]", 1, 1, "expected the initial state"),
        ("0\n2", 2, 1, "expected the terminal states as a list"),
        ("0\n[1]\n(0,1,'a',RewardControl())", 3, 1, "expected an edge"),
        ("0\n[1]\n(0,1,'a&(b)',ConstantRewardFunction(1))", 3, 9, "expected a proposition, True or False"),
        ("0\n[1]\n(0,1,'a|',ConstantRewardFunction(1))", 3, 9, "found the end of the label"),
    ],
)
def test_errors_name_file_and_line(text, line, column, message):
    with pytest.raises(FormatError, match=message.replace("(", r"\(")) as caught:
        read_rm_txt(text, "bad.txt")
    error = caught.value
    assert (error.file, error.line, error.column) == ("bad.txt", line, column)
    if column is not None:
        assert error.context().splitlines()[0].strip() == text.splitlines()[line - 1].strip()


def test_unsatisfiable_label_is_ignored_with_a_warning():
    text = "0\n[1]\n(0,1,'a&!a',ConstantRewardFunction(1))\n(0,0,'True',ConstantRewardFunction(0))"
    machine, warnings = read_rm_txt(text)
    assert warnings == ("<string>:3: label 'a & !a' matches no letter; edge ignored",)
    assert all(machine.step(0, set(s)) == (0, 0.0) for s in itertools.chain([()], [("a",)]))


def test_overlap_warnings_are_capped():
    lines = ["0", "[1]"] + [f"(0,{1 if i % 2 else 0},'p{i}',ConstantRewardFunction({i % 2}))" for i in range(40)]
    _, warnings = read_rm_txt("\n".join(lines), "x.txt")
    replaced = [w for w in warnings if "keeps only line" in w]
    overlaps = [w for w in warnings if "first matching line wins" in w]
    assert replaced == [
        "x.txt:41: lines 3, 5, 7, ... and 41 (20 lines) all lead from state 0 to state 0; the reward-machines code "
        "keeps only line 41 (its label and reward), smc reads every line",
        "x.txt:42: lines 4, 6, 8, ... and 42 (20 lines) all lead from state 0 to state 1; the reward-machines code "
        "keeps only line 42 (its label and reward), smc reads every line",
    ]
    assert len(overlaps) == MAX_OVERLAP_WARNINGS
    assert warnings[-1] == "x.txt: 29 more lines overlap earlier ones"


# Thousands of propositions: each shape once (these took minutes when import was quadratic).
N = 12_000


def test_a_label_with_thousands_of_literals():
    label = "&".join(f"p{i}" for i in range(N))
    machine, warnings = read_rm_txt(f"0\n[1]\n(0,1,'{label}',ConstantRewardFunction(1))\n"
                                    f"(0,0,'!p0',ConstantRewardFunction(0))")
    assert len(machine.propositions) == N and len(warnings) == 1
    assert machine.step(0, {f"p{i}" for i in range(N)}) == (1, 1.0)
    assert machine.step(0, {"p0"})[0] == 2  # some literal false: the failure state


def test_thousands_of_lines_into_one_target():
    text = "0\n[1]\n" + "\n".join(f"(0,1,'p{i}',ConstantRewardFunction(1))" for i in range(N))
    machine, warnings = read_rm_txt(text)
    assert len(warnings) == 2 and f"({N} lines) all lead from state 0 to state 1" in warnings[0]
    assert "no edge for" in warnings[1]
    assert machine.step(0, {f"p{N - 1}"}) == (1, 1.0) and machine.step(0, set()) == (2, 0.0)


def test_more_propositions_than_the_bound_are_refused():
    text = "0\n[1]\n" + "\n".join(f"(0,1,'p{i}',ConstantRewardFunction(1))" for i in range(MAX_PROPOSITIONS + 1))
    with pytest.raises(FormatError, match=f"more than {MAX_PROPOSITIONS} propositions") as caught:
        read_rm_txt(text, "big.txt")
    assert caught.value.line == MAX_PROPOSITIONS + 3


def test_a_chain_of_thousands_of_states():
    lines = ["0", f"[{N}]"]
    for i in range(N):
        lines += [f"({i},{i + 1},'p{i}',ConstantRewardFunction({int(i == N - 1)}))",
                  f"({i},{i},'!p{i}',ConstantRewardFunction(0))"]
    machine, warnings = read_rm_txt("\n".join(lines))
    assert warnings == () and machine.states == N + 1


# -- numbers are bounded, and every pattern is linear in the line -------------------------

TOO_LONG = "1" * (MAX_NUMBER_LENGTH + 1)


@pytest.mark.parametrize(
    ("text", "what", "line", "column"),
    [
        (f"{TOO_LONG}\n[1]\n", "the initial state", 1, 1),
        (f"0\n[1, {TOO_LONG}]\n", "a terminal state", 2, 5),
        (f"0\n[1]\n({TOO_LONG},1,'a',ConstantRewardFunction(1))\n", "the source state", 3, 2),
        (f"0\n[1]\n(0, {TOO_LONG},'a',ConstantRewardFunction(1))\n", "the target state", 3, 5),
        (f"0\n[1]\n(0,1,'a',ConstantRewardFunction({TOO_LONG}))\n", "the reward", 3, 33),
        # Past Python's 4,300-digit limit on converting integers, which once escaped as a traceback.
        (f"0\n[1]\n({'7' * 5000},1,'a',ConstantRewardFunction(1))\n", "the source state", 3, 2),
    ],
)
def test_numbers_longer_than_the_limit_are_refused_where_they_start(text, what, line, column):
    with pytest.raises(FormatError, match=f"{what} is a number of .* at most {MAX_NUMBER_LENGTH}") as caught:
        read_rm_txt(text, "t.txt")
    assert (caught.value.line, caught.value.column) == (line, column)
    read_rm_txt(text.replace(TOO_LONG, TOO_LONG[1:]).replace("7" * 5000, "7" * MAX_NUMBER_LENGTH), "t.txt")


@pytest.mark.parametrize(
    "line",
    [
        "(0,1,'a',ConstantRewardFunction(" + "1" * 100_000 + "x))",
        "(0,1,'a',ConstantRewardFunction(" + "1" * 50_000 + "." + "1" * 50_000 + "e))",
    ],
)
def test_a_100_kb_line_fails_in_linear_time(line):
    # Quadratic patterns took 25 s for 20,000 digits and over 100 s for such lines; linear ones, milliseconds.
    started = time.perf_counter()
    with pytest.raises(FormatError, match="expected an edge"):
        read_rm_txt(f"0\n[1]\n{line}\n", "t.txt")
    assert time.perf_counter() - started < 2.0


def test_a_100_kb_terminal_line_fails_in_linear_time():
    # A run of spaces after the last state could be split between two patterns every way.
    started = time.perf_counter()
    with pytest.raises(FormatError, match="expected the terminal states"):
        read_rm_txt("0\n[1" + " " * 100_000 + "x]\n", "t.txt")
    assert time.perf_counter() - started < 2.0
