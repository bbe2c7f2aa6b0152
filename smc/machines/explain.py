"""Plain-language descriptions of skill machines, for ``smc compile --explain``.

The words mirror the expressions exactly (no paraphrase that could drift from
the semantics): ``&`` reads "and", ``|`` "or", ``!`` "not", and the constraint
primitive ``@p`` reads "p changed" (the agent entered or left a ``p`` state
during the current stage, e.g. broke a decoration).
"""

from __future__ import annotations

from dataclasses import dataclass

from smc.logic.boolexpr import BoolExpr, to_string
from smc.machines.plan import constraint_avoidance, unavoidable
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
    unavoidable: str = ""
    """Failures the skill cannot steer around (no constraint is true there), in words; empty if none."""


def explain(sm: SkillMachine) -> list[StateExplanation]:
    """One row per state: what the agent tries to achieve and avoid there, and why.

    "avoid" is what the skill avoids on the way (``hat(sigma_C)``, see
    :func:`~smc.machines.plan.constraint_avoidance`); failures it cannot see
    because no constraint is true there are in ``unavoidable``.
    """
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
        avoided = constraint_avoidance(plan.sigma_c, sm.propositions, sm.constraints, sm.plan.alphabet)
        avoid = in_words(avoided) if avoided.op != "false" else "nothing"
        blind = unavoidable(plan.sigma_c, sm.propositions, sm.constraints, sm.plan.alphabet)
        rows.append(
            StateExplanation(
                state=state,
                kind=label,
                achieve=in_words(plan.sigma_p),
                avoid=avoid,
                skill=to_string(plan.skill),
                value=plan.value,
                note=note,
                unavoidable="" if blind.op == "false" else in_words(blind),
            )
        )
    return rows
