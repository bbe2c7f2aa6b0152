"""How the public reward-machines code (Toro Icarte et al.) reads and runs an rm-txt file.

An independent model of that code's documented behaviour, to test smc's
reader and writer against; it shares nothing with :mod:`smc.machines.rmtxt`.

* Line 1 is the initial state and line 2 the list of terminal states, each
  a Python literal (a trailing ``#`` comment is allowed); every further line
  is ``(u1, u2, 'dnf', ConstantRewardFunction(r))``. There are no blank lines.
* Edges out of a terminal state are dropped; every terminal state becomes
  the one state ``-1``.
* A state keeps one edge per target, in the order targets first appear; a
  later line with the same source and target replaces the label and reward
  (the position stays that of the first).
* A step tries a state's targets in that order and takes the first whose DNF
  holds; when none holds it goes to ``-1``. Its reward is that of the edge
  from the state to the target reached, or 0 when there is none.
* The episode is done when the machine reaches ``-1``.
* A DNF is evaluated by splitting on ``|``, then ``&``, then stripping a
  leading ``!``; ``True`` and ``False`` are constants and any other text is a
  proposition, true when it is among the true propositions. Spaces are not
  stripped, so ``'a & b'`` never holds for ``{a, b}``.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable

__all__ = ["ReferenceMachine", "TERMINAL", "evaluate_dnf", "parse_literal", "parse_edge"]

#: The one terminal state of a loaded machine.
TERMINAL = -1


def parse_literal(text: str):
    return ast.literal_eval(text.split("#", 1)[0].strip())


def parse_edge(text: str) -> tuple[int, int, str, float]:
    """``(u1, u2, dnf, reward)`` of an edge line (only constant rewards are modelled)."""
    tree = ast.parse(text.strip(), mode="eval").body
    assert isinstance(tree, ast.Tuple) and len(tree.elts) == 4, text
    u1, u2, dnf, call = tree.elts
    assert isinstance(call, ast.Call) and getattr(call.func, "id", None) == "ConstantRewardFunction", text
    return ast.literal_eval(u1), ast.literal_eval(u2), ast.literal_eval(dnf), float(ast.literal_eval(call.args[0]))


def evaluate_dnf(formula: str, true_props: frozenset[str]) -> bool:
    """The DNF's value when exactly ``true_props`` hold."""
    if "|" in formula:
        return any(evaluate_dnf(part, true_props) for part in formula.split("|"))
    if "&" in formula:
        return all(evaluate_dnf(part, true_props) for part in formula.split("&"))
    if formula.startswith("!"):
        return not evaluate_dnf(formula[1:], true_props)
    if formula == "True":
        return True
    if formula == "False":
        return False
    return formula in true_props


class ReferenceMachine:
    """An rm-txt file loaded and stepped as the reward-machines code does."""

    def __init__(self, text: str) -> None:
        lines = [line.rstrip() for line in text.rstrip("\n").split("\n")]
        self.initial = parse_literal(lines[0])
        terminal = set(parse_literal(lines[1]))
        self.delta_u: dict[int, dict[int, str]] = {}
        self.delta_r: dict[int, dict[int, float]] = {}
        for line in lines[2:]:
            u1, u2, dnf, reward = parse_edge(line)
            if u1 in terminal:
                continue
            if u2 in terminal:
                u2 = TERMINAL
            self.delta_u.setdefault(u1, {})[u2] = dnf
            self.delta_r.setdefault(u1, {})[u2] = reward

    def step(self, state: int, true_props: Iterable[str]) -> tuple[int, float, bool]:
        """``(next state, reward, done)``."""
        letter = frozenset(true_props)
        assert state != TERMINAL, "the machine is already in its terminal state"
        target = next((u2 for u2, dnf in self.delta_u[state].items() if evaluate_dnf(dnf, letter)), TERMINAL)
        return target, self.delta_r.get(state, {}).get(target, 0.0), target == TERMINAL
