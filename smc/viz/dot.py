"""DOT pictures of machines, built with the ``graphviz`` package (no binary needed).

One drawing style for every machine, so a DFA, its reward machine and its
skill machine look alike side by side: states left to right, an arrow from
nowhere into the initial state, accepting states as green double circles,
failure states (the rejecting sink) grey and dashed, edges labelled with
their Boolean label (and, for reward machines, `` / reward``). Other
machines (skill machines) reuse :func:`machine_graph` with notes per state.

Only :func:`render` needs Graphviz's ``dot`` program; DOT text is produced by
Python alone and is byte-for-byte reproducible.
"""

from __future__ import annotations

import subprocess
from collections.abc import Iterable, Mapping

import graphviz

from smc.automata.dfa import DFA
from smc.errors import SmcError
from smc.logic.boolexpr import to_string
from smc.logic.formula import to_string as formula_text
from smc.machines.reward import RewardMachine
from smc.machines.skill import SkillMachine

__all__ = ["machine_graph", "dfa_graph", "reward_machine_graph", "skill_machine_graph", "render", "RENDER_FORMATS"]

#: Image formats :func:`render` offers.
RENDER_FORMATS = ("svg", "png")

_FONT = "Helvetica"


def _text(*lines: str) -> str:
    """DOT label text showing ``lines`` literally, one per line."""
    return graphviz.nohtml("\\n".join(line.replace("\\", "\\\\") for line in lines))


def machine_graph(
    *,
    states: int,
    initial: int,
    edges: Iterable[tuple[int, int, str]],
    accepting: Iterable[int] = (),
    failure: Iterable[int] = (),
    notes: Mapping[int, str] | None = None,
    title: str | None = None,
    name: str = "machine",
) -> graphviz.Digraph:
    """A DOT graph of any machine given as numbered states and labelled edges.

    Args:
        states: number of states, ``0 .. states - 1``.
        initial: the state the start arrow points at.
        edges: ``(source, target, text)`` per edge, drawn in this order.
        accepting: states drawn as accepting (green double circles).
        failure: states drawn as failures (grey, dashed).
        notes: an extra line of text under a state's number (skill expressions).
        title: a caption above the picture (usually the task).
        name: the DOT graph name.
    """
    accepting_set, failure_set = set(accepting), set(failure)
    graph = graphviz.Digraph(name=name)
    graph.attr(rankdir="LR", fontname=_FONT, labelloc="t")
    if title is not None:
        graph.attr(label=_text(title))
    graph.attr("node", fontname=_FONT, shape="circle", style="filled", fillcolor="white")
    graph.attr("edge", fontname=_FONT, fontsize="11")
    graph.node("start", label="", shape="point", width="0.08")
    for state in range(states):
        noted = bool(notes and state in notes)
        lines = [str(state)] + ([notes[state]] if noted else [])  # type: ignore[index]
        # A long note would swell a circle; a rounded box fits it snugly.
        attributes: dict[str, str] = {"shape": "box", "style": "rounded,filled"} if noted else {}
        if state in accepting_set:
            attributes.update(shape="doublecircle", fillcolor="#d9f2d9", color="#2e7d32")
        elif state in failure_set:
            attributes.update(style="filled,dashed", fillcolor="#e0e0e0", color="#757575", fontcolor="#424242")
        graph.node(str(state), label=_text(*lines), **attributes)
    graph.edge("start", str(initial))
    for source, target, text in edges:
        graph.edge(str(source), str(target), label=_text(text))
    return graph


def dfa_graph(dfa: DFA) -> graphviz.Digraph:
    """The DOT graph of a DFA."""
    sink = dfa.rejecting_sink
    return machine_graph(
        states=dfa.states,
        initial=dfa.initial,
        edges=((e.source, e.target, to_string(e.label)) for e in dfa.edges),
        accepting=dfa.accepting,
        failure=() if sink is None else (sink,),
        title=None if dfa.formula is None else formula_text(dfa.formula),
        name="dfa",
    )


def _reward_text(reward: float) -> str:
    return str(int(reward)) if reward.is_integer() else f"{reward:g}"


def reward_machine_graph(
    machine: RewardMachine, *, notes: Mapping[int, str] | None = None, name: str = "reward_machine"
) -> graphviz.Digraph:
    """The DOT graph of a reward machine; terminal states' own loops are left out (episodes end there).

    ``notes`` adds a line under a state's number (a skill machine's skills).
    """
    edges = (
        (e.source, e.target, f"{to_string(e.label)} / {_reward_text(e.reward)}")
        for e in machine.edges
        if not (e.source in machine.terminal_states and e.target == e.source)
    )
    title = None if machine.formula is None else formula_text(machine.formula)
    if machine.repeat and title is not None:
        title += "  (repeat)"
    return machine_graph(
        states=machine.states,
        initial=machine.initial,
        edges=edges,
        accepting=machine.accepting_states,
        failure=machine.failure_states,
        notes=notes,
        title=title,
        name=name,
    )


def skill_machine_graph(sm: SkillMachine) -> graphviz.Digraph:
    """The paper's skill-machine figure: the reward machine with each state's skill expression."""
    notes = {p.state: to_string(p.skill) for p in sm.plan.state_plans if p is not None}
    return reward_machine_graph(sm.reward_machine, notes=notes, name="skill_machine")


def render(graph: graphviz.Digraph, format: str) -> bytes:
    """The picture of ``graph`` as SVG or PNG bytes, drawn by Graphviz's ``dot``.

    Raises:
        SmcError: ``dot`` is not installed, or failed.
    """
    if format not in RENDER_FORMATS:
        raise SmcError(f"cannot render {format!r}; choose one of {', '.join(RENDER_FORMATS)}")
    try:
        return graph.pipe(format=format)
    except graphviz.ExecutableNotFound:
        raise SmcError(
            "rendering needs Graphviz's 'dot' program, which is not installed",
            hint="install Graphviz (Debian: apt-get install graphviz), or write DOT text without --render",
        ) from None
    except (subprocess.CalledProcessError, OSError) as error:
        raise SmcError(f"Graphviz's 'dot' failed: {error}") from None
