"""smc.dfa/1 and smc.reward-machine/1 files: round trips, fixed bytes, and every kind of bad field."""

from __future__ import annotations

import json

import pytest
import yaml

from smc._version import __version__
from smc.automata import translate
from smc.documents import Source
from smc.errors import FormatError, InputError
from smc.logic.parser import parse_formula
from smc.machines import reward_machine
from smc.machines.formats import (
    dfa_document,
    dump_dfa,
    dump_reward_machine,
    load_dfa,
    load_reward_machine,
    parse_dfa,
    parse_reward_machine,
    reward_machine_document,
)
from smc.machines.load import load_machine

TASK = "F (coffee & X F office) & G !decoration"


@pytest.fixture
def dfa():
    return translate(parse_formula(TASK))


@pytest.fixture
def machine(dfa):
    return reward_machine(dfa)


def test_dfa_document_layout(dfa):
    source = Source(TASK + "\n", "coffee.ltl")
    document = dfa_document(dfa, source)
    assert list(document) == [
        "schema", "smc_version", "source", "formula", "propositions", "initial", "accepting",
        "rejecting_sink", "states", "edges",
    ]
    assert document["schema"] == "smc.dfa/1" and document["smc_version"] == __version__
    assert document["source"] == {"file": "coffee.ltl", "sha256": source.sha256, "text": TASK + "\n"}
    assert document["edges"][0] == {"from": 0, "to": 0, "label": "!coffee & !decoration"}
    text = dump_dfa(dfa, source=source)
    assert text.endswith("}\n") and text == dump_dfa(dfa, source=source)


def test_reward_machine_document_layout(machine):
    document = reward_machine_document(machine)
    assert list(document) == [
        "schema", "smc_version", "formula", "repeat", "propositions", "initial", "states", "terminal",
        "accepting", "edges",
    ]
    assert document["terminal"] == [2, 3] and document["accepting"] == [2]
    assert document["edges"][4] == {"from": 1, "to": 2, "label": "office & !decoration", "reward": 1.0}


@pytest.mark.parametrize("fmt, parse", [("json", json.loads), ("yaml", yaml.safe_load)])
def test_round_trips(dfa, machine, fmt, parse):
    assert parse_dfa(parse(dump_dfa(dfa, fmt))) == dfa
    assert parse_reward_machine(parse(dump_reward_machine(machine, fmt))) == machine
    repeating = reward_machine(dfa, repeat=True)
    assert parse_reward_machine(parse(dump_reward_machine(repeating, fmt))) == repeating


def test_load_by_schema(tmp_path, dfa, machine):
    (tmp_path / "t.dfa.json").write_text(dump_dfa(dfa))
    (tmp_path / "t.rm.yaml").write_text(dump_reward_machine(machine, "yaml"))
    assert load_machine(tmp_path / "t.dfa.json") == dfa == load_dfa(tmp_path / "t.dfa.json")
    assert load_machine(tmp_path / "t.rm.yaml") == machine == load_reward_machine(tmp_path / "t.rm.yaml")
    with pytest.raises(FormatError, match="schema: expected smc.dfa/1"):
        load_dfa(tmp_path / "t.rm.yaml")
    with pytest.raises(InputError, match="no such file"):
        load_machine(tmp_path / "missing.json")


def _broken(document: dict, path: str, value) -> dict:
    target = document
    *parents, last = path.split(".")
    for key in parents:
        target = target[int(key)] if key.isdigit() else target[key]
    if value is KeyError:
        del target[int(last) if last.isdigit() else last]
    else:
        target[int(last) if last.isdigit() else last] = value
    return document


DFA_CASES = [
    ("schema", "smc.dfa/9", "newer than this smc"),
    ("schema", "smc.rm/1", "schema: expected smc.dfa/1"),
    ("smc_version", KeyError, "smc_version: missing"),
    ("formula", "F (", "formula:"),
    ("propositions", ["a", "a"], "propositions: lists a name twice"),
    ("states", 0, "states: a machine has at least one state"),
    ("states", True, "states: expected an integer, got a Boolean"),
    ("initial", 9, "initial: state 9 is out of range"),
    ("accepting", [7], "accepting: entry 0"),
    ("accepting", [2, 2], "lists state 2 twice"),
    ("rejecting_sink", 0, "rejecting_sink: says 0, but the edges make it 3"),
    ("edges.0.label", "coffee", "edges[1].label: overlaps edges[0]"),
    ("edges.0.label", "@coffee", "constraint primitive @coffee"),
    ("edges.0.label", "tea", "'tea', which is not a declared proposition"),
    ("edges.0.label", "coffee &", "edges[0].label:"),
    ("edges.0.to", 99, "edges[0].to: state 99 is out of range"),
    ("edges.0", KeyError, "edges: state 0 has no edge for '!coffee & !decoration'"),
    ("edges.1.to", 0, "edges[1].to: repeats the target of edges[0]"),
    ("edges", "none", "edges: expected a list"),
]


@pytest.mark.parametrize("path, value, message", DFA_CASES)
def test_dfa_field_errors(dfa, path, value, message):
    document = _broken(json.loads(dump_dfa(dfa)), path, value)
    with pytest.raises(FormatError, match=message.replace("[", r"\[").replace("(", r"\(")) as caught:
        parse_dfa(document, "t.json")
    assert caught.value.file == "t.json"


RM_CASES = [
    ("repeat", "no", "repeat: expected a Boolean"),
    ("terminal", [3], "accepting: every accepting state must also be terminal"),
    ("edges.0.reward", "1", "edges[0].reward: expected a number"),
    ("edges.0.reward", float("inf"), "edges[0].reward: expected a finite number"),
    ("edges.1.label", "!decoration", "edges[1].label: overlaps edges[0]"),
]


@pytest.mark.parametrize("path, value, message", RM_CASES)
def test_reward_machine_field_errors(machine, path, value, message):
    document = _broken(json.loads(dump_reward_machine(machine)), path, value)
    with pytest.raises(FormatError, match=message.replace("[", r"\[")):
        parse_reward_machine(document, "t.json")


def test_source_hash_is_checked(dfa):
    document = json.loads(dump_dfa(dfa, source=Source("F a\n", "t.ltl")))
    document["source"]["text"] = "F b\n"
    with pytest.raises(FormatError, match="source.sha256: does not match"):
        parse_dfa(document)


def test_malformed_json_is_located(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text('{\n  "schema": "smc.dfa/1",\n  oops\n}\n')
    with pytest.raises(FormatError, match="invalid JSON") as caught:
        load_machine(path)
    assert caught.value.line == 3
