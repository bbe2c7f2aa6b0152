"""``smc viz``: draw any stage of the pipeline.

What gets drawn depends on the input, through the :data:`INPUT_KINDS` table
(first match wins):

* no input, ``--env NAME``: the env's picture (walls, rooms, objects);
* a WVF bundle directory (``NAME.wvf/``): the primitives' value maps, one panel
  per primitive, over the env picture (``--env`` defaults to the bundle's env);
* anything ``smc compile`` reads (a task, an rm-txt file, a DFA,
  reward-machine or skill-machine file, whatever its name: the document's
  schema says which): its DFA, reward machine or skill machine (``--emit``;
  by default a skill-machine file draws as itself, the paper's figure with
  each state's skill expression, and anything else as its reward machine).

Machines become DOT text (or, with ``--render``, SVG/PNG through Graphviz's
``dot``); env and value pictures are drawn by smc itself as SVG or PNG.
"""

from __future__ import annotations

import io
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeAlias

import click
import graphviz

from smc.automata import DEFAULT_MAX_STATES
from smc.canvas import Drawing, save_picture
from smc.cli.common import (
    STATE_LIMIT,
    OutputFile,
    SmcCommand,
    atomic_writer,
    read_input,
    syntax_option,
    warn_all,
    write_output,
    write_stdout,
)
from smc.documents import syntax_of
from smc.errors import InputError
from smc.limits import MAX_RENDER_ELEMENTS
from smc.logic.syntaxes import SyntaxName
from smc.machines.skill import SkillMachine
from smc.pipeline import CompileOptions, build, build_for_env, skill_machine_for_env
from smc.skills.protocol import require_tabular, tabular
from smc.viz.dot import (
    RENDER_FORMATS,
    dfa_graph,
    render,
    reward_machine_graph,
    skill_machine_graph,
)

__all__ = ["command", "InputKind", "INPUT_KINDS", "VizOptions", "Figure"]

#: What a drawing is: a DOT graph, or a picture smc draws itself.
Figure: TypeAlias = "graphviz.Digraph | Drawing"


@dataclass(frozen=True)
class VizOptions:
    """What a drawing may depend on besides the input."""

    emit: str | None = None
    repeat: bool = False
    max_states: int = DEFAULT_MAX_STATES
    env: str | None = None
    """With a machine: plan (and check propositions) for this env, as ``smc run`` does."""
    syntax: SyntaxName | None = None


@dataclass(frozen=True)
class InputKind:
    """One kind of thing ``smc viz`` can draw.

    Attributes:
        name: shown in messages.
        matches: whether an input (a path, or ``None`` for no input) is of this kind.
        draw: the figure of such an input.
    """

    name: str
    matches: Callable[[str | None, VizOptions], bool]
    draw: Callable[[str | None, VizOptions], Figure]


_GRAPHS: dict[str, Callable[[Any], Figure]] = {"dfa": dfa_graph, "rm": reward_machine_graph, "sm": skill_machine_graph}


def _draw_env(_: str | None, options: VizOptions) -> Figure:
    from smc.envs import draw_grid, make_env
    from smc.envs.moving_targets import MovingTargetsEnv
    from smc.envs.safety_gym import SafetyGymEnv, safety_gym_drawing

    assert options.env is not None  # the kind matches only with --env
    env = make_env(options.env)
    try:
        if isinstance(env.unwrapped, MovingTargetsEnv):
            from smc.viz.moving_targets import board_drawing

            env.reset(seed=0)
            return board_drawing(env.unwrapped)
        if isinstance(env.unwrapped, SafetyGymEnv):  # a continuous layout: the one seed 0 places
            env.reset(seed=0)
            return safety_gym_drawing(env.unwrapped)
        return draw_grid(env, show_agent=False)
    finally:
        env.close()


def _is_bundle(path: str | None, _: VizOptions) -> bool:
    return path is not None and Path(path).is_dir()


def _draw_bundle(path: str | None, options: VizOptions) -> Figure:
    from smc.envs import make_env
    from smc.skills import load_bundle
    from smc.viz.values import value_map_drawing

    assert path is not None  # the kind matches only a directory
    if options.env is None:  # the bundle names its env
        primitives = load_bundle(path)
        env = make_env(primitives.env.env_id)
    else:
        env = make_env(options.env)
        primitives = load_bundle(path, env)
    try:
        if not tabular(primitives):
            return _network_drawing(primitives, env)
        return value_map_drawing(require_tabular(primitives, "value maps"), env)
    finally:
        env.close()


def _network_drawing(primitives: Any, env: Any) -> Drawing:
    """A network bundle: value maps over the board for Moving Targets, a summary of what it holds otherwise."""
    from smc.canvas import Text
    from smc.envs.moving_targets import MovingTargetsEnv

    if isinstance(env.unwrapped, MovingTargetsEnv):
        from smc.viz.moving_targets import network_value_maps

        return network_value_maps(primitives, env.unwrapped)
    training = primitives.training
    lines = [
        f"network bundle for {primitives.env.env_id}",
        primitives.spec.describe(),
        f"observations {primitives.env.observation_space}, actions {primitives.env.action_space}",
        f"propositions {' '.join(primitives.propositions)}; constraints {' '.join(primitives.constraints) or 'none'}",
        f"{primitives.method}: {primitives.steps:,} steps{' (partial)' if primitives.partial else ''}, "
        f"gamma {primitives.gamma}, seed {primitives.seed}",
        f"{training.get('updates', '?')} updates in {training.get('wall_seconds', '?')} s "
        f"({training.get('steps_per_second', '?')} steps/s) on {training.get('device', '?')}",
    ]
    shapes = tuple(Text((310, 20 + 24 * i), line, "#000000", 14) for i, line in enumerate(lines))
    return Drawing(620, 24 * len(lines) + 20, "#ffffff", shapes)


def _draw_machine(path: str | None, options: VizOptions) -> Figure:
    given = read_input(path, syntax=options.syntax)
    emit = options.emit or ("sm" if isinstance(given.value, SkillMachine) else "rm")
    compile_options = CompileOptions(max_states=options.max_states, repeat=options.repeat)
    if options.env is None:
        built, given = build(emit, given, compile_options)
        warnings = given.warnings
    else:
        from smc.envs import make_env

        env = make_env(options.env)
        try:
            if isinstance(given.value, SkillMachine) and options.emit in (None, "sm"):
                built, warnings = skill_machine_for_env(given, env)  # a compiled machine draws as itself
            else:
                built, warnings = build_for_env(emit, given, env, compile_options)
        finally:
            env.close()
    warn_all(warnings)
    return _GRAPHS[emit](built)


INPUT_KINDS: list[InputKind] = [
    InputKind("env picture", lambda path, options: path is None, _draw_env),
    InputKind("WVF bundle", _is_bundle, _draw_bundle),
    InputKind("task or machine file", lambda path, options: True, _draw_machine),
]


def _check_render_size(graph: graphviz.Digraph, force: bool) -> None:
    """Refuse to hand ``dot`` a graph that would keep it busy for minutes, unless forced."""
    elements = len(graph.body)
    if elements > MAX_RENDER_ELEMENTS and not force:
        raise InputError(
            f"refusing to render a graph of {elements:,} nodes and edges with Graphviz's dot: above "
            f"{MAX_RENDER_ELEMENTS:,} it takes from seconds to many minutes",
            hint="write DOT text instead (-o FILE.dot), or pass --force to render it anyway",
        )


def _write_figure(figure: Figure, output: str | None, render_format: str | None, force: bool = False) -> None:
    if isinstance(figure, Drawing):
        if output not in (None, "-"):
            save_picture(figure, output)
            return
        if render_format == "png":
            stream = io.BytesIO()
            figure.to_image().save(stream, format="PNG")
            write_stdout(stream.getvalue())
            return
        write_output(figure.to_svg(), None)
        return
    if render_format is None:
        write_output(figure.source, output)
        return
    _check_render_size(figure, force)
    picture = render(figure, render_format)
    if output in (None, "-"):
        write_stdout(picture)
        return
    with atomic_writer(output, "wb") as handle:
        handle.write(picture)


@click.command("viz", cls=SmcCommand)
@click.argument("source", metavar="[TASK|FILE|BUNDLE]", required=False, type=click.Path(allow_dash=True))
@click.option(
    "--emit", type=click.Choice(list(_GRAPHS)), default=None,
    help="Which machine to draw from a task or machine file (default: a skill machine as itself, else rm).",
)
@click.option("--env", "env_name", metavar="NAME",
              help="Draw this env (no input), the env a bundle's value maps are drawn over, or the env a task is "
                   "planned for (the machine smc run executes there).")
@click.option("-o", "--output", metavar="PATH", type=OutputFile("dot", *RENDER_FORMATS, dash=True),
              help="Write here (atomically) instead of stdout: .dot/.gv (DOT text), .svg or .png.")
@click.option(
    "--render",
    "render_format",
    type=click.Choice(RENDER_FORMATS),
    help="Draw an image instead of DOT text (default: from an .svg/.png -o suffix).",
)
@click.option("--repeat", is_flag=True, help="Draw the repeating reward machine.")
@click.option("--force", is_flag=True,
              help=f"Render even a graph of more than {MAX_RENDER_ELEMENTS:,} nodes and edges (dot may take minutes).")
@click.option("--max-states", type=STATE_LIMIT, default=DEFAULT_MAX_STATES, show_default=True,
              help="Stop with an error if the automaton needs more states.")
@syntax_option
def command(
    source: str | None,
    emit: str | None,
    env_name: str | None,
    output: str | None,
    render_format: str | None,
    repeat: bool,
    force: bool,
    max_states: int,
    syntax: SyntaxName | None,
) -> None:
    """Draw a task's machine, a skill-machine file, a bundle's value maps, or an env.

    \b
    smc viz task.ltl [--emit dfa|rm|sm] [-o task.dot|.svg|.png]
    smc viz task.sm.json -o sm.svg
    smc viz office.wvf [--env office] -o values.png
    smc viz --env office -o office.png

    Machines are DOT text (no Graphviz needed), or with --render an SVG or
    PNG picture (needs Graphviz's dot). Initial state: arrow from a dot;
    accepting: green double circle; failure sink: grey, dashed; reward
    machine edges show `label / reward`; skill machines show each state's
    skill expression.
    """
    if source is None and env_name is None:
        raise InputError("give a TASK, FILE or BUNDLE to draw, or --env NAME for an env picture")
    if output not in (None, "-"):
        suffix = syntax_of(output)
        if render_format is not None and suffix in RENDER_FORMATS and suffix != render_format:
            raise InputError(f"--render {render_format} disagrees with the output name {output}")
        if render_format is None:
            render_format = suffix if suffix in RENDER_FORMATS else None
    if render_format == "png" and output in (None, "-") and sys.stdout.isatty():
        raise InputError("refusing to write a PNG to the terminal", hint="give -o FILE.png")
    options = VizOptions(emit=emit, repeat=repeat, max_states=max_states, env=env_name, syntax=syntax)
    kind = next(k for k in INPUT_KINDS if k.matches(source, options))
    _write_figure(kind.draw(source, options), output, render_format, force)
