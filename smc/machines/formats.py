"""JSON and YAML files for DFAs (``smc.dfa/1``) and reward machines (``smc.reward-machine/1``).

Both formats write the same document, with a fixed key order, so output is
byte-for-byte reproducible. Labels are text in smc's label syntax (only
``! & | ( ) true false`` and proposition names). Loaders trust nothing: every
field is checked (type, range, uniqueness) and so are the labels of every
state (pairwise disjoint, covering every letter); a problem is a
:class:`~smc.errors.FormatError` that names the field, such as
``edges[3].label``. The documents are described in ``man smc-compile``.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from smc._version import __version__
from smc.automata.bdd import Alphabet, Spelling
from smc.automata.dfa import DFA, Edge, collector_paused
from smc.documents import (
    Fields,
    RowBlock,
    Source,
    TextFormat,
    block_rows,
    check_schema,
    read_document,
    render_table_document,
    row_block,
)
from smc.errors import FormatError
from smc.logic.boolexpr import BoolExpr, to_string
from smc.logic.formula import Formula
from smc.logic.formula import to_string as formula_text
from smc.logic.parser import parse_formula, parse_label
from smc.machines.reward import RewardMachine, RMEdge

__all__ = [
    "DFA_SCHEMA",
    "RM_SCHEMA",
    "document_header",
    "dfa_document",
    "reward_machine_document",
    "dump_dfa",
    "dump_reward_machine",
    "header_fields",
    "label_field",
    "label_spelling",
    "parse_edges",
    "parse_dfa",
    "parse_reward_machine",
    "load_dfa",
    "load_reward_machine",
]

DFA_SCHEMA = "smc.dfa/1"
RM_SCHEMA = "smc.reward-machine/1"


def document_header(schema: str, formula: Formula | None, source: Source | None) -> dict[str, Any]:
    """The keys every machine file starts with: schema, smc version, source block, formula."""
    document: dict[str, Any] = {"schema": schema, "smc_version": __version__}
    if source is not None:  # the same provenance block as skill-machine files
        document["source"] = {"file": source.file, "sha256": source.sha256, "text": source.text}
    document["formula"] = formula_text(formula) if formula is not None else None
    return document


#: The keys of an edge in a DFA file and in a reward-machine file, in order.
_DFA_EDGE = ("from", "to", "label")
_RM_EDGE = ("from", "to", "label", "reward")


def _dfa_head(dfa: DFA, source: Source | None) -> dict[str, Any]:
    """The ``smc.dfa/1`` document of ``dfa`` up to its edges, which come last."""
    document = document_header(DFA_SCHEMA, dfa.formula, source)
    document.update(
        propositions=list(dfa.propositions),
        initial=dfa.initial,
        accepting=sorted(dfa.accepting),
        rejecting_sink=dfa.rejecting_sink,
        states=dfa.states,
    )
    return document


def _dfa_blocks(dfa: DFA) -> Iterator[RowBlock]:
    """Each state's edges as a block of their values under :data:`_DFA_EDGE` (the source fixed), labels written
    from guards where deferred."""
    spelling = label_spelling()
    for state in range(dfa.states):
        pairs = dfa.label_texts(state, spelling)
        if pairs:
            targets, texts = zip(*pairs)
            yield (state,), (targets, texts)


def _reward_machine_head(machine: RewardMachine, source: Source | None) -> dict[str, Any]:
    """The ``smc.reward-machine/1`` document of ``machine`` up to its edges, which come last."""
    document = document_header(RM_SCHEMA, machine.formula, source)
    document.update(
        repeat=machine.repeat,
        propositions=list(machine.propositions),
        initial=machine.initial,
        states=machine.states,
        terminal=sorted(machine.terminal_states),
        accepting=sorted(machine.accepting_states),
    )
    return document


def _reward_machine_rows(machine: RewardMachine) -> Iterator[tuple[int, int, str, float]]:
    """Each edge of ``machine`` as its values under :data:`_RM_EDGE`, labels written from guards where kept."""
    spelling = label_spelling()
    return ((e.source, e.target, e.label_text(spelling), e.reward) for e in machine.edges)


def label_spelling() -> Spelling:
    """How machine files write labels (:func:`smc.logic.boolexpr.to_string`), for writing them from guards.

    A fresh one per file: it remembers the text of the nodes of the guards and labels it met.
    """
    texts: dict[BoolExpr, str] = {}
    return Spelling(lambda label: to_string(label, texts), " & ")


def dfa_document(dfa: DFA, source: Source | None = None) -> dict[str, Any]:
    """The ``smc.dfa/1`` document of ``dfa``, keys in their documented order."""
    rows = block_rows(_dfa_blocks(dfa))
    return {**_dfa_head(dfa, source), "edges": [dict(zip(_DFA_EDGE, row, strict=True)) for row in rows]}


def reward_machine_document(machine: RewardMachine, source: Source | None = None) -> dict[str, Any]:
    """The ``smc.reward-machine/1`` document of ``machine``, keys in their documented order."""
    rows = _reward_machine_rows(machine)
    return {**_reward_machine_head(machine, source), "edges": [dict(zip(_RM_EDGE, row, strict=True)) for row in rows]}


@collector_paused
def dump_dfa(dfa: DFA, format: TextFormat = "json", source: Source | None = None) -> str:
    """``dfa`` as an ``smc.dfa/1`` JSON or YAML file: :func:`dfa_document`, its edges written as they are read."""
    return render_table_document(_dfa_head(dfa, source), "edges", _DFA_EDGE, _dfa_blocks(dfa), format)


@collector_paused
def dump_reward_machine(machine: RewardMachine, format: TextFormat = "json", source: Source | None = None) -> str:
    """``machine`` as an ``smc.reward-machine/1`` JSON or YAML file (:func:`reward_machine_document`)."""
    head = _reward_machine_head(machine, source)
    blocks = [row_block(_reward_machine_rows(machine), len(_RM_EDGE))]
    return render_table_document(head, "edges", _RM_EDGE, blocks, format)


# ---------------------------------------------------------------- loading


def label_field(value: Any) -> BoolExpr:
    """Label text parsed as a :class:`BoolExpr` (for ``Fields.convert``)."""
    if not isinstance(value, str):
        raise ValueError("expected label text")
    return parse_label(value)


def _formula(value: Any) -> Formula:
    if not isinstance(value, str):
        raise ValueError("expected the task's formula as text")
    return parse_formula(value)


def _state_set(fields: Fields, key: str, states: int) -> frozenset[int]:
    found: set[int] = set()
    for index, value, _ in fields.items(key):
        if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value < states:
            raise fields.fail(key, f"entry {index}: expected a state number in 0..{states - 1}")
        if value in found:
            raise fields.fail(key, f"lists state {value} twice")
        found.add(value)
    return frozenset(found)


def header_fields(fields: Fields, schema: str) -> tuple[Source | None, Formula | None, tuple[str, ...], int, int]:
    """Check the shared header; return source, formula, propositions, number of states, initial state."""
    family, version = schema.split("/")
    check_schema(fields, family, int(version))
    fields.get("smc_version", str)
    source = None
    block_data = fields.get("source", dict, optional=True)
    if block_data is not None:
        block = Fields(block_data, fields.file, "source")
        source = Source(block.get("text", str), block.get("file", str, optional=True))
        if block.get("sha256", str) != source.sha256:
            raise block.fail("sha256", "does not match source.text (the file was edited)")
    formula = fields.convert("formula", _formula, optional=True)
    propositions = fields.names("propositions")
    states = fields.get("states", int)
    if states < 1:
        raise fields.fail("states", "a machine has at least one state")
    edges = fields.get("edges", list)
    if states > len(edges):  # checked before anything is allocated per state
        raise fields.fail("states", f"{states:,} states, but {len(edges):,} edges: every state needs an edge leaving it")
    return source, formula, propositions, states, fields.state("initial", states)


def parse_edges(
    fields: Fields, propositions: tuple[str, ...], states: int, *, rewards: bool
) -> list[tuple[int, int, BoolExpr, float]]:
    """Parse the edges, in file order, and check that each state's labels partition the letters."""
    alphabet = Alphabet(propositions)
    parsed: list[tuple[int, int, BoolExpr, float]] = []
    seen: dict[tuple[int, int, float], int] = {}
    covered = [alphabet.false] * states
    guards: list[list[tuple[Any, int]]] = [[] for _ in range(states)]
    for index, _, entry in fields.items("edges"):
        if entry is None:
            raise fields.fail("edges", f"entry {index}: expected an object")
        source, target = entry.state("from", states), entry.state("to", states)
        label = entry.convert("label", label_field)
        try:
            guard = alphabet.from_expr(label)
        except FormatError as error:  # a name that is not a proposition, or a constraint primitive
            raise entry.fail("label", error.message) from None
        reward = 0.0
        if rewards:
            reward = entry.get("reward", float)
            if not math.isfinite(reward):
                raise entry.fail("reward", "expected a finite number")
        key = (source, target, reward)
        if key in seen:
            what = "target and reward" if rewards else "target"
            raise entry.fail("to", f"repeats the {what} of edges[{seen[key]}]; join their labels with '|'")
        seen[key] = index
        overlap = covered[source] & guard
        if overlap != alphabet.false:
            other = next(j for g, j in guards[source] if (g & overlap) != alphabet.false)
            raise entry.fail(
                "label", f"overlaps edges[{other}]: both leave state {source} on '{alphabet.letters_text(overlap)}'"
            )
        covered[source] = covered[source] | guard
        guards[source].append((guard, index))
        parsed.append((source, target, label, reward))
    for state in range(states):
        if covered[state] != alphabet.true:
            raise fields.fail("edges", f"state {state} has no edge for '{alphabet.letters_text(~covered[state])}'")
    return parsed
def parse_dfa(data: Any, file: str = "<string>") -> DFA:
    """Check a parsed ``smc.dfa/1`` document and build its :class:`DFA`."""
    fields = Fields(data, file)
    _, formula, propositions, states, initial = header_fields(fields, DFA_SCHEMA)
    accepting = _state_set(fields, "accepting", states)
    edges = sorted(parse_edges(fields, propositions, states, rewards=False), key=lambda e: (e[0], e[1]))
    dfa = DFA(propositions, initial, accepting, states, tuple(Edge(s, t, label) for s, t, label, _ in edges), formula)
    sink = fields.get("rejecting_sink", int, optional=True)
    if sink != dfa.rejecting_sink:
        raise fields.fail("rejecting_sink", f"says {sink}, but the edges make it {dfa.rejecting_sink}")
    return dfa
def parse_reward_machine(data: Any, file: str = "<string>") -> RewardMachine:
    """Check a parsed ``smc.reward-machine/1`` document and build its :class:`RewardMachine`."""
    fields = Fields(data, file)
    _, formula, propositions, states, initial = header_fields(fields, RM_SCHEMA)
    repeat = fields.get("repeat", bool)
    terminal = _state_set(fields, "terminal", states)
    accepting = _state_set(fields, "accepting", states)
    if not accepting <= terminal:
        raise fields.fail("accepting", "every accepting state must also be terminal")
    edges = sorted(parse_edges(fields, propositions, states, rewards=True), key=lambda e: (e[0], e[1], e[3]))
    return RewardMachine(
        propositions=propositions,
        initial=initial,
        states=states,
        terminal_states=terminal,
        accepting_states=accepting,
        edges=tuple(RMEdge(*e) for e in edges),
        formula=formula,
        repeat=repeat,
    )


def load_dfa(path: str | Path) -> DFA:
    """Read an ``smc.dfa/1`` file (JSON, or YAML by suffix)."""
    return parse_dfa(read_document(path), str(path))


def load_reward_machine(path: str | Path) -> RewardMachine:
    """Read an ``smc.reward-machine/1`` file (JSON, or YAML by suffix)."""
    return parse_reward_machine(read_document(path), str(path))
