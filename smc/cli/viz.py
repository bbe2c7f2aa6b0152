"""``smc viz``: draw a task's DFA or reward machine (DOT text, or SVG/PNG through Graphviz).

What gets drawn depends on the input, through the :data:`INPUT_KINDS` table:
each :class:`InputKind` says which inputs it recognises and how it turns one
into a DOT graph. Today there is one kind, tasks and machine files (anything
``smc compile`` reads); skill-machine files, world-value-function bundles and
environment pictures are added as further entries *before* it, since it
accepts every file.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import click
import graphviz

from smc.automata import DEFAULT_MAX_STATES
from smc.cli.common import atomic_writer, warn, write_output
from smc.cli.compile import EMITS, CompileOptions, read_input
from smc.errors import InputError
from smc.viz.dot import RENDER_FORMATS, dfa_graph, render, reward_machine_graph

__all__ = ["command", "InputKind", "INPUT_KINDS", "VizOptions"]


@dataclass(frozen=True)
class VizOptions:
    """What a drawing may depend on besides the input."""

    emit: str = "rm"
    repeat: bool = False
    max_states: int = DEFAULT_MAX_STATES


@dataclass(frozen=True)
class InputKind:
    """One kind of thing ``smc viz`` can draw.

    Attributes:
        name: shown in messages.
        matches: whether an input path is of this kind.
        draw: the DOT graph of such an input.
    """

    name: str
    matches: Callable[[str], bool]
    draw: Callable[[str, VizOptions], graphviz.Digraph]


_GRAPHS = {"dfa": dfa_graph, "rm": reward_machine_graph}


def _draw_machine(path: str, options: VizOptions) -> graphviz.Digraph:
    given = read_input(path)
    compile_options = CompileOptions(max_states=options.max_states, repeat=options.repeat, file=path)
    graph = _GRAPHS[options.emit](EMITS[options.emit].build(given, compile_options))
    for message in given.warnings:
        warn(message)
    return graph


INPUT_KINDS: list[InputKind] = [
    InputKind("task or machine file", lambda path: True, _draw_machine),
]


@click.command("viz")
@click.argument("source", metavar="TASK|FILE", type=click.Path(allow_dash=True))
@click.option(
    "--emit", type=click.Choice(list(_GRAPHS)), default="rm", show_default=True, help="Which machine to draw."
)
@click.option("-o", "--output", metavar="PATH", help="Write here (atomically) instead of stdout.")
@click.option(
    "--render",
    "render_format",
    type=click.Choice(RENDER_FORMATS),
    help="Draw an image with Graphviz's dot instead of writing DOT (default: from an .svg/.png -o suffix).",
)
@click.option("--repeat", is_flag=True, help="Draw the repeating reward machine.")
@click.option("--max-states", type=click.IntRange(min=1), default=DEFAULT_MAX_STATES, show_default=True,
              help="Stop with an error if the automaton needs more states.")
def command(
    source: str, emit: str, output: str | None, render_format: str | None, repeat: bool, max_states: int
) -> None:
    """Draw TASK|FILE: a task (.ltl), a reward machine (.txt) or an smc DFA/RM file.

    Writes DOT text (no Graphviz needed), or with --render an SVG or PNG
    picture (needs Graphviz's dot). Initial state: arrow from a dot;
    accepting: green double circle; failure sink: grey, dashed; reward
    machine edges show `label / reward`.
    """
    if render_format is None and output not in (None, "-"):
        suffix = Path(output).suffix.lower().lstrip(".")  # type: ignore[arg-type]
        render_format = suffix if suffix in RENDER_FORMATS else None
    if render_format == "png" and output in (None, "-") and sys.stdout.isatty():
        raise InputError("refusing to write a PNG to the terminal", hint="give -o FILE.png")
    kind = next(k for k in INPUT_KINDS if k.matches(source))
    graph = kind.draw(source, VizOptions(emit=emit, repeat=repeat, max_states=max_states))
    if render_format is None:
        write_output(graph.source, output)
        return
    picture = render(graph, render_format)
    if output in (None, "-"):
        sys.stdout.buffer.write(picture)
        sys.stdout.buffer.flush()
        return
    with atomic_writer(output, "wb") as handle:
        handle.write(picture)
