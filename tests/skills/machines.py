"""Hand-made skill machines for the skills and runtime tests (no compiler involved)."""

from __future__ import annotations

from dataclasses import dataclass

from smc.logic.boolexpr import BoolExpr
from smc.logic.parser import parse_label


@dataclass(frozen=True)
class SequenceMachine:
    """Reach ``stages[0]``, then ``stages[1]``, ... while never entering ``avoid``.

    States ``0 .. n-1`` are the stages, ``n`` accepts and ``n + 1`` is the
    failure sink (entered on any step that shows ``avoid``). Each stage's
    skill is ``stage & !avoid & !@avoid``, what planning gives the office
    tasks with constraint ``avoid``.
    """

    stages: tuple[str, ...]
    avoid: str | None = "decoration"
    propositions: tuple[str, ...] = ("a", "b", "c", "d", "coffee", "mail", "office", "decoration")
    gamma: float = 0.9
    initial: int = 0

    @property
    def constraints(self) -> tuple[str, ...]:
        return () if self.avoid is None else (self.avoid,)

    @property
    def states(self) -> int:
        return len(self.stages) + 2

    @property
    def terminal_states(self) -> frozenset[int]:
        return frozenset({len(self.stages), len(self.stages) + 1})

    @property
    def accepting_states(self) -> frozenset[int]:
        return frozenset({len(self.stages)})

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        n = len(self.stages)
        if state >= n:
            return state, 0.0
        if self.avoid is not None and self.avoid in labels:
            return n + 1, 0.0
        if self.stages[state] in labels:
            return state + 1, 1.0 if state + 1 == n else 0.0
        return state, 0.0

    def skill(self, state: int) -> BoolExpr:
        if self.avoid is None:
            return parse_label(self.stages[state])
        return parse_label(f"{self.stages[state]} & !{self.avoid} & !@{self.avoid}")


COFFEE = SequenceMachine(("coffee", "office"))
PATROL = SequenceMachine(("a", "b", "c", "d"))
COFFEE_MAIL = SequenceMachine(("coffee", "mail", "office"))
