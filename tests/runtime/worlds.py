"""Random deterministic labelled-cell worlds and co-safe tasks over them, for the planner's property tests.

A *labelled-cell world* is a small gridworld with thin walls where each
proposition labels one cell (one of them optionally a second cell) and no
cell shows two: everything that moves a task's reward machine happens at
those cells, and with every proposition a constraint the violated sets see
every route through them.
"""

from __future__ import annotations

from dataclasses import dataclass

from hypothesis import strategies as st

from smc.envs.grid import GridEnv
from smc.envs.layout import GridLayout

__all__ = ["World", "tasks", "worlds"]

PROPOSITIONS = ("p", "q", "r", "s")


@dataclass(frozen=True)
class World:
    """A layout and the propositions placed on it."""

    layout: GridLayout

    @property
    def propositions(self) -> tuple[str, ...]:
        return self.layout.propositions

    def env(self) -> GridEnv:
        return GridEnv(self.layout)


@st.composite
def worlds(draw: st.DrawFn, max_side: int = 6, max_propositions: int = 4) -> World:
    """A ``w x h`` grid, a few thin walls, each proposition on its own cell and maybe one on a second."""
    width = draw(st.integers(3, max_side))
    height = draw(st.integers(2, max_side))
    cells = [(x, y) for y in range(height) for x in range(width)]
    count = draw(st.integers(2, max_propositions))
    names = PROPOSITIONS[:count]
    twice = draw(st.one_of(st.none(), st.sampled_from(names)))
    places = draw(st.lists(st.sampled_from(cells), min_size=count + 1, max_size=count + 1, unique=True))
    objects = {cell: frozenset({name}) for name, cell in zip(names, places)}
    if twice is not None:
        objects[places[-1]] = frozenset({twice})
    pairs = [((x, y), (x + 1, y)) for x, y in cells if x + 1 < width] + [
        ((x, y), (x, y + 1)) for x, y in cells if y + 1 < height
    ]
    walls = draw(st.lists(st.sampled_from(pairs), max_size=len(pairs) // 3, unique=True))
    layout = GridLayout(
        width=width,
        height=height,
        propositions=names,
        objects=objects,
        symbols={name: name for name in names},
        walls=frozenset(frozenset(pair) for pair in walls),
    )
    return World(layout)


def tasks(names: tuple[str, ...]) -> st.SearchStrategy[str]:
    """Co-safe tasks over ``names``: reaching, sequences, disjunctions, avoidance, conjunctions."""
    atom = st.sampled_from(names)
    literal = st.one_of(atom, atom.map(lambda a: f"!{a}"))
    goal = st.recursive(
        atom.map(lambda a: f"F {a}"),
        lambda inner: st.one_of(
            st.tuples(atom, inner).map(lambda t: f"F ({t[0]} & X {t[1]})"),
            st.tuples(inner, inner).map(lambda t: f"({t[0]}) | ({t[1]})"),
            st.tuples(inner, inner).map(lambda t: f"({t[0]}) & ({t[1]})"),
            st.tuples(literal, atom).map(lambda t: f"({t[0]} U {t[1]})"),
        ),
        max_leaves=5,
    )
    avoid = st.one_of(st.just(""), atom.map(lambda a: f" & G !{a}"))
    return st.tuples(goal, avoid).map(lambda t: f"({t[0]}){t[1]}")
