"""A corridor small enough to solve by hand, where the recursively and the globally optimal policies differ.

Cells ``0 1 2 3 4`` in a row; action 0 moves left, 1 right (walls at the
ends). ``a`` is true in cells 0 and 3, ``b`` in cell 4. The task "reach
``a``, then ``b``" as a hand-written reward machine: state 0 waits for
``a``, state 1 for ``b`` (reward 1, state 2 accepts).

From start cell 1 the nearest ``a`` is cell 0 (1 step), then ``b`` is 4
steps away: 5 steps, return ``gamma**4``; going right instead reaches ``a``
in cell 3 after 2 steps and ``b`` one later: 3 steps, ``gamma**2``. From
start cell 2 the nearest ``a`` is cell 3 and both policies take 2 steps
(``gamma``). So with gamma 0.9 the product optimum averages
``(0.81 + 0.9) / 2`` and the recursively optimal policy (nearest ``a``
first, which HRM converges to) ``(0.6561 + 0.9) / 2``.
"""

from __future__ import annotations

import numpy as np

from smc.envs.model import TabularModel

__all__ = ["GAMMA", "OPTIMUM", "RECURSIVE", "AThenB", "corridor"]

GAMMA = 0.9
OPTIMUM = (GAMMA**2 + GAMMA) / 2
RECURSIVE = (GAMMA**4 + GAMMA) / 2


def corridor(*, slip: float = 0.0, terminal: tuple[int, ...] = ()) -> TabularModel:
    """The corridor; with ``slip`` > 0 each move goes the other way with that probability; entering a cell of
    ``terminal`` ends the episode."""
    labels = [frozenset({"a"}), frozenset(), frozenset(), frozenset({"a"}), frozenset({"b"})]
    n = len(labels)
    transitions = np.zeros((n, 2, n))
    for cell in range(n):
        left, right = max(cell - 1, 0), min(cell + 1, n - 1)
        transitions[cell, 0, left] += 1 - slip
        transitions[cell, 0, right] += slip
        transitions[cell, 1, right] += 1 - slip
        transitions[cell, 1, left] += slip
    ends = np.isin(np.arange(n), terminal)
    return TabularModel(transitions, labels, start_states=(1, 2), terminal=ends, propositions=("a", "b"))


class AThenB:
    """Reach ``a``, then ``b``: states 0 (want a), 1 (want b), 2 (accepting)."""

    initial, states = 0, 3
    terminal_states = accepting_states = frozenset({2})

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        if state == 0:
            return (1, 0.0) if "a" in labels else (0, 0.0)
        return (2, 1.0) if "b" in labels else (1, 0.0)
