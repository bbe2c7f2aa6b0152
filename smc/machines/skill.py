"""Skill machines (Definition 9.2): a reward machine plus a skill per state.

A :class:`SkillMachine` keeps the reward machine's states and transitions and
maps every non-terminal state to a Boolean expression over skill primitives
(from :func:`~smc.machines.plan.plan_machine`). It is what ``smc compile``
writes by default and what the runtime executes. The file format
(``smc.skill-machine/1``, JSON or YAML) is documented in ``man/smc-formats.5``;
:func:`load_skill_machine` validates every field before trusting any.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from smc.automata.dfa import collector_paused
from smc.discount import DEFAULT_GAMMA, is_discount
from smc.documents import Fields, Source, TextFormat, name_list, read_document, render_table_document, row_block
from smc.logic.boolexpr import BoolExpr, to_string, variables
from smc.logic.formula import Formula
from smc.machines.formats import document_header, header_fields, label_field, label_spelling, parse_edges
from smc.machines.plan import DEFAULT_TOLERANCE, Plan, StatePlan, plan_machine
from smc.machines.reward import RewardMachine, RMEdge

__all__ = [
    "SCHEMA",
    "SkillMachine",
    "skill_machine",
    "skill_machine_document",
    "dump_skill_machine",
    "load_skill_machine",
    "parse_skill_machine",
]

SCHEMA = "smc.skill-machine/1"


@dataclass(frozen=True)
class SkillMachine:
    """A reward machine whose non-terminal states each carry a skill expression.

    Attributes:
        reward_machine: states, transitions, rewards and terminal states.
        plan: values and per-state skills from planning over the machine.
        source: the task text it was compiled from.
        formula: the task's formula, if it came from LTL.
    """

    reward_machine: RewardMachine
    plan: Plan
    source: Source
    formula: Formula | None = None

    @property
    def propositions(self) -> tuple[str, ...]:
        return self.reward_machine.propositions

    @property
    def constraints(self) -> tuple[str, ...]:
        return self.plan.constraints

    @property
    def gamma(self) -> float:
        return self.plan.gamma

    @property
    def initial(self) -> int:
        return self.reward_machine.initial

    @property
    def states(self) -> int:
        return self.reward_machine.states

    @property
    def terminal_states(self) -> frozenset[int]:
        return self.reward_machine.terminal_states

    @property
    def accepting_states(self) -> frozenset[int]:
        return self.reward_machine.accepting_states

    def step(self, state: int, labels: Iterable[str]) -> tuple[int, float]:
        """``(next state, reward)`` after a step whose entered state shows ``labels``."""
        return self.reward_machine.step(state, labels)

    def state_plan(self, state: int) -> StatePlan:
        """The plan of a non-terminal state (``KeyError`` for terminal ones)."""
        found = self.plan.state_plans[state]
        if found is None:
            raise KeyError(f"state {state} is terminal and has no skill")
        return found

    def skill(self, state: int) -> BoolExpr:
        """The skill expression (negation normal form) of a non-terminal state."""
        return self.state_plan(state).skill

    def terminal_kind(self, state: int) -> Literal["accept", "reject"] | None:
        """``"accept"``, ``"reject"``, or ``None`` for a non-terminal state."""
        if state in self.reward_machine.accepting_states:
            return "accept"
        return "reject" if state in self.reward_machine.terminal_states else None


def skill_machine(
    reward_machine: RewardMachine,
    *,
    source: Source,
    gamma: float = DEFAULT_GAMMA,
    constraints: Iterable[str] = (),
    alphabet: Iterable[Iterable[str]] | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
) -> SkillMachine:
    """Plan over ``reward_machine`` and wrap the result as a :class:`SkillMachine`."""
    plan = plan_machine(
        reward_machine, gamma=gamma, constraints=constraints, alphabet=alphabet, tolerance=tolerance
    )
    return SkillMachine(reward_machine, plan, source, reward_machine.formula)


#: The keys of an edge in a skill-machine file, in order.
_EDGE = ("from", "to", "label", "reward", "value")


def _head(sm: SkillMachine) -> dict[str, Any]:
    """The ``smc.skill-machine/1`` document of ``sm`` up to its edges."""
    rm, plan = sm.reward_machine, sm.plan
    return {
        **document_header(SCHEMA, sm.formula, sm.source),
        "propositions": list(rm.propositions),
        "constraints": list(plan.constraints),
        "gamma": plan.gamma,
        "tolerance": plan.tolerance,
        "iterations": plan.iterations,
        "repeat": rm.repeat,
        "alphabet": None if plan.alphabet is None else [sorted(letter) for letter in plan.alphabet],
        "states": rm.states,
        "initial": rm.initial,
        "terminal": [{"state": s, "kind": sm.terminal_kind(s)} for s in sorted(rm.terminal_states)],
    }


def _rows(sm: SkillMachine) -> Iterator[tuple[int, int, str, float, float | None]]:
    """Each edge as its values under :data:`_EDGE`, labels written from guards where kept."""
    spelling = label_spelling()
    return (
        (e.source, e.target, e.label_text(spelling), e.reward, value)
        for e, value in zip(sm.reward_machine.edges, sm.plan.edge_values)
    )


def _tail(sm: SkillMachine) -> dict[str, Any]:
    """The keys after the edges: each non-terminal state's plan."""
    return {
        "plans": [
            {
                "state": p.state,
                "sigma_p": to_string(p.sigma_p),
                "sigma_c": to_string(p.sigma_c),
                "skill": to_string(p.skill),
                "value": p.value,
                "achievable": p.achievable,
                "best_edge": p.best_edge,
            }
            for p in sm.plan.state_plans
            if p is not None
        ],
    }


def skill_machine_document(sm: SkillMachine) -> dict[str, Any]:
    """The ``smc.skill-machine/1`` document of ``sm``, keys in a fixed order."""
    edges = [dict(zip(_EDGE, row, strict=True)) for row in _rows(sm)]
    return {**_head(sm), "edges": edges, **_tail(sm)}


@collector_paused
def dump_skill_machine(sm: SkillMachine, fmt: TextFormat = "json") -> str:
    """The file text of ``sm`` (:func:`skill_machine_document`): byte-for-byte the same for the same machine and smc version."""
    return render_table_document(_head(sm), "edges", _EDGE, [row_block(_rows(sm), len(_EDGE))], fmt, _tail(sm))


def parse_skill_machine(data: Any, file: str = "<string>") -> SkillMachine:
    """Rebuild a :class:`SkillMachine` from a parsed document, validating every field.

    Raises:
        FormatError: naming the first field that is missing, mistyped,
            inconsistent, or of a schema newer than this smc.
    """
    top = Fields(data, file)
    source, formula, propositions, states, initial = header_fields(top, SCHEMA)
    if source is None:
        raise top.fail("source", "missing")
    constraints = top.names("constraints")
    for c in constraints:
        if c not in propositions:
            raise top.fail("constraints", f"{c!r} is not one of the propositions")
    gamma = top.get("gamma", float)
    if not is_discount(gamma):
        raise top.fail("gamma", f"must be strictly between 0 and 1, got {gamma}")
    tolerance = top.get("tolerance", float)
    iterations = top.get("iterations", int)
    repeat = top.get("repeat", bool)
    alphabet = top.convert("alphabet", lambda v: _alphabet(v, propositions), optional=True)
    accepting: set[int] = set()
    terminal: set[int] = set()
    for _, _, entry in top.items("terminal"):
        if entry is None:
            raise top.fail("terminal", "expected a list of objects")
        state = entry.state("state", states)
        kind = entry.get("kind", str)
        if kind not in ("accept", "reject"):
            raise entry.fail("kind", f"expected 'accept' or 'reject', got {kind!r}")
        if state in terminal:
            raise entry.fail("state", f"state {state} is listed twice")
        terminal.add(state)
        if kind == "accept":
            accepting.add(state)
    # The same checks as reward-machine files: known names, labels that
    # partition the letters of every state.
    edges = [RMEdge(*edge) for edge in parse_edges(top, propositions, states, rewards=True)]
    edge_values = [None if entry is None else entry.get("value", float, optional=True) for _, _, entry in top.items("edges")]
    try:
        rm = RewardMachine(
            propositions=propositions,
            initial=initial,
            states=states,
            terminal_states=frozenset(terminal),
            accepting_states=frozenset(accepting),
            edges=tuple(edges),
            formula=formula,
            repeat=repeat,
        )
    except ValueError as error:
        raise top.fail("edges", str(error)) from None
    state_plans: list[StatePlan | None] = [None] * states
    for _, _, entry in top.items("plans"):
        if entry is None:
            raise top.fail("plans", "expected a list of objects")
        state = entry.state("state", states)
        if state in terminal:
            raise entry.fail("state", f"state {state} is terminal and cannot have a plan")
        if state_plans[state] is not None:
            raise entry.fail("state", f"state {state} has two plans")
        skill = entry.convert("skill", label_field)
        for v in variables(skill):
            if v.name not in propositions or (v.is_constraint and v.name not in constraints):
                raise entry.fail("skill", f"{'@' if v.is_constraint else ''}{v.name} is not a declared "
                                 f"{'constraint' if v.is_constraint else 'proposition'}")
        best_edge = entry.get("best_edge", int)
        if not -1 <= best_edge < len(edges):
            raise entry.fail("best_edge", f"edge {best_edge} does not exist")
        if best_edge >= 0 and edges[best_edge].source != state:
            raise entry.fail("best_edge", f"edge {best_edge} does not leave state {state}")
        labels = {}
        for key in ("sigma_p", "sigma_c"):
            labels[key] = entry.convert(key, label_field)
            stray = [v for v in variables(labels[key]) if v.name not in propositions or v.is_constraint]
            if stray:
                raise entry.fail(key, f"{'@' if stray[0].is_constraint else ''}{stray[0].name} is not a proposition of the machine")
        state_plans[state] = StatePlan(
            state=state,
            sigma_p=labels["sigma_p"],
            sigma_c=labels["sigma_c"],
            skill=skill,
            value=entry.get("value", float),
            best_edge=best_edge,
            achievable=entry.get("achievable", bool),
        )
    missing = [u for u in range(states) if u not in terminal and state_plans[u] is None]
    if missing:
        raise top.fail("plans", f"non-terminal state {missing[0]} has no plan")
    plan = Plan(
        gamma=gamma,
        tolerance=tolerance,
        constraints=constraints,
        alphabet=alphabet,
        edge_values=tuple(edge_values),
        state_plans=tuple(state_plans),
        iterations=iterations,
    )
    return SkillMachine(rm, plan, source, formula)


def load_skill_machine(path: str | Path) -> SkillMachine:
    """Read and validate a skill-machine file (JSON, or YAML by suffix)."""
    return parse_skill_machine(read_document(path), str(path))


def _alphabet(value: Any, propositions: tuple[str, ...]) -> tuple[frozenset[str], ...]:
    """The ``alphabet`` field: label sets over the machine's own propositions."""
    if not isinstance(value, list):
        raise ValueError("expected a list of label sets")
    letters = []
    for index, entry in enumerate(value):
        letter = frozenset(name_list(entry))
        unknown = sorted(letter - set(propositions))
        if unknown:
            raise ValueError(f"entry {index} names {unknown[0]!r}, which is not one of the propositions")
        letters.append(letter)
    return tuple(letters)

