"""Plain-language descriptions of skill machines, for ``smc compile --explain``.

The words mirror the expressions exactly (no paraphrase that could drift from
the semantics): ``&`` reads "and", ``|`` "or", ``!`` "not", and the constraint
primitive ``@p`` reads "p changed" (the agent entered or left a ``p`` state
during the current stage, e.g. broke a decoration).
"""

from __future__ import annotations

from dataclasses import dataclass

from smc.logic.boolexpr import BoolExpr, replace_constraints, to_string
from smc.machines.skill import SkillMachine

__all__ = ["StateExplanation", "explain", "in_words"]


def in_words(expr: BoolExpr) -> str:
    """``expr`` in words: ``coffee & !@decoration`` -> ``coffee and not decoration changed``."""

    def say(node: BoolExpr, parent: str | None) -> str:
        op = node.op
        if op == "var":
            return f"{node.name} changed" if node.is_constraint else str(node.name)
        if op in ("true", "false"):
            return "anything" if op == "true" else "nothing"
        if op == "!":
            inner = node.args[0]
            text = say(inner, "!")
            return f"not {text}" if inner.op == "var" else f"not ({text})"
        word = " and " if op == "&" else " or "
        text = word.join(say(a, op) for a in node.args)
        return f"({text})" if parent in ("&", "!") and op == "|" else text

    return say(expr, None)


@dataclass(frozen=True)
class StateExplanation:
    """One row of the explanation table."""

    state: int
    kind: str
    achieve: str
    avoid: str
    skill: str
    value: float | None
    note: str


def explain(sm: SkillMachine) -> list[StateExplanation]:
    """One row per state: what the agent tries to achieve and avoid there, and why."""
    rows = []
    for state in range(sm.states):
        kind = sm.terminal_kind(state)
        if kind is not None:
            note = "the task is achieved" if kind == "accept" else "the task has failed"
            rows.append(StateExplanation(state, kind, "-", "-", "-", None, note))
            continue
        plan = sm.state_plan(state)
        label = "initial" if state == sm.initial else "stage"
        note = "" if plan.achievable else "nothing rewarding can be reached from here"
        avoided = replace_constraints(plan.sigma_c, sm.constraints)  # hat(sigma_C)
        avoid = in_words(avoided) if avoided.op != "false" else "nothing"
        rows.append(
            StateExplanation(
                state=state,
                kind=label,
                achieve=in_words(plan.sigma_p),
                avoid=avoid,
                skill=to_string(plan.skill),
                value=plan.value,
                note=note,
            )
        )
    return rows
