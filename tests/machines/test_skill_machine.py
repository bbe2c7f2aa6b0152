"""The smc.skill-machine/1 file: round trip, determinism, and a loader that trusts nothing."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml

from smc.automata import translate
from smc.errors import FormatError
from smc.logic.parser import parse_label
from smc.logic.taskfile import read_task
from smc.machines.explain import explain, in_words
from smc.machines.reward import reward_machine
from smc.machines.skill import (
    Source,
    dump_skill_machine,
    load_skill_machine,
    parse_skill_machine,
    skill_machine,
)

TASKS = sorted(Path(__file__).resolve().parents[2].glob("tasks/*/*.ltl"))
ALPHABET = [[], ["coffee"], ["office"], ["mail"], ["decoration"], ["a"], ["b"], ["c"], ["d"]]


def compiled(path: Path, **options):
    task = read_task(path)
    rm = reward_machine(translate(task.formula), repeat=options.pop("repeat", False))
    return skill_machine(rm, source=Source(task.text, str(path)), constraints=task.constraints, **options)


@pytest.mark.parametrize("path", TASKS, ids=lambda p: f"{p.parent.name}/{p.name}")
@pytest.mark.parametrize("fmt", ["json", "yaml"])
def test_round_trip(path, fmt, tmp_path):
    sm = compiled(path)
    target = tmp_path / f"task.sm.{fmt}"
    target.write_text(dump_skill_machine(sm, fmt), encoding="utf-8")
    assert load_skill_machine(target) == sm


def test_round_trip_with_alphabet_and_repeat(tmp_path):
    sm = compiled(TASKS[0].parent.parent / "office" / "coffee-mail.ltl", alphabet=ALPHABET)
    assert parse_skill_machine(json.loads(dump_skill_machine(sm))) == sm
    looping = compiled(TASKS[0].parent.parent / "moving-targets" / "any.ltl", repeat=True)
    again = parse_skill_machine(json.loads(dump_skill_machine(looping)))
    assert again == looping and again.reward_machine.repeat and not again.accepting_states


def test_output_is_deterministic():
    path = TASKS[0].parent.parent / "office" / "patrol.ltl"
    assert dump_skill_machine(compiled(path)) == dump_skill_machine(compiled(path))


def test_document_fields():
    sm = compiled(TASKS[0].parent.parent / "office" / "coffee.ltl")
    doc = json.loads(dump_skill_machine(sm))
    assert doc["schema"] == "smc.skill-machine/1"
    assert doc["formula"] == "F (coffee & X F office) & G !decoration"
    assert doc["constraints"] == ["decoration"]
    assert {t["kind"] for t in doc["terminal"]} == {"accept", "reject"}
    assert doc["plans"][0]["skill"] == "coffee & !decoration & !@decoration"
    assert len(doc["source"]["sha256"]) == 64


def good_document() -> dict:
    sm = compiled(TASKS[0].parent.parent / "office" / "coffee.ltl")
    return json.loads(dump_skill_machine(sm))


def broken(edit) -> dict:
    doc = copy.deepcopy(good_document())
    edit(doc)
    return doc


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.update(schema="smc.skill-machine/2"), "schema: smc.skill-machine/2 is newer"),
        (lambda d: d.update(schema="smc.dfa/1"), "schema: expected smc.skill-machine/1"),
        (lambda d: d.pop("gamma"), "gamma: missing"),
        (lambda d: d.update(gamma=1.5), "gamma: must be strictly between"),
        (lambda d: d.update(gamma="0.9"), "gamma: expected a number"),
        (lambda d: d.update(states=0), "states: a machine has at least one state"),
        (lambda d: d.update(initial=9), "initial: state 9 is out of range"),
        (lambda d: d["source"].update(text="F a"), "source.sha256: does not match"),
        (lambda d: d["edges"][1].update(label="coffee &"), "edges[1].label"),
        (lambda d: d["edges"][1].update(label="tea"), "edges[1].label: label uses 'tea', which is not a declared proposition"),
        # Shared with reward-machine files: a state's labels must partition the letters.
        (lambda d: d["edges"][1].update(label="coffee"), "edges[2].label: overlaps edges[1]"),
        (lambda d: d["edges"][1].update(label="coffee & office & !decoration"), "edges: state 0 has no edge for"),
        (lambda d: d["edges"][0].update(to=17), "edges[0].to: state 17 is out of range"),
        (lambda d: d["terminal"][0].update(kind="maybe"), "terminal[0].kind"),
        (lambda d: d["plans"][0].update(skill="coffee & !@office"), "plans[0].skill: @office is not a declared constraint"),
        (lambda d: d["plans"].pop(), "plans: non-terminal state 1 has no plan"),
        (lambda d: d["plans"][1].update(state=0), "plans[1].state: state 0 has two plans"),
        (lambda d: d.update(constraints=["tea"]), "constraints: 'tea' is not one of the propositions"),
        (lambda d: d.update(alphabet=[["coffee"], 3]), "alphabet"),
        # Regressions: these were accepted.
        (lambda d: d["terminal"].append({"state": 2, "kind": "reject"}), r"terminal[2].state: state 2 is listed twice"),
        (lambda d: d["plans"][0].update(sigma_p="tea"), "plans[0].sigma_p: tea is not a proposition"),
        (lambda d: d["plans"][0].update(sigma_c="@decoration"), "plans[0].sigma_c: @decoration is not a proposition"),
        (lambda d: d["plans"][0].update(best_edge=4), "plans[0].best_edge: edge 4 does not leave state 0"),
    ],
)
def test_loader_names_the_bad_field(edit, message):
    with pytest.raises(FormatError, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_skill_machine(broken(edit), "task.sm.json")


def test_loader_errors_carry_the_file(tmp_path):
    target = tmp_path / "bad.sm.json"
    target.write_text("{ not json", encoding="utf-8")
    with pytest.raises(FormatError) as caught:
        load_skill_machine(target)
    assert caught.value.file == str(target) and caught.value.line == 1
    target = tmp_path / "bad.sm.yaml"
    target.write_text(yaml.safe_dump([1, 2]), encoding="utf-8")
    with pytest.raises(FormatError, match="expected an object"):
        load_skill_machine(target)


def test_explanation_rows():
    sm = compiled(TASKS[0].parent.parent / "office" / "coffee.ltl")
    rows = explain(sm)
    assert [r.kind for r in rows] == ["initial", "stage", "accept", "reject"]
    assert rows[0].achieve == "coffee and not decoration"
    assert rows[0].avoid == "decoration changed"
    assert rows[1].skill == "office & !decoration & !@decoration"


def test_in_words():
    assert in_words(parse_label("(a | b) & !@c")) == "(a or b) and not c changed"
    assert in_words(parse_label("!(a & b)")) == "not (a and b)"
