"""``smc compile``: a task (or a machine file) to a skill machine, reward machine or DFA.

The command is a table: each ``--emit`` kind names the stage
:func:`smc.pipeline.build` stops at and the ``--format`` writers it has.
Options that change what is built travel in
:class:`~smc.pipeline.CompileOptions`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import click

from smc.automata import DEFAULT_MAX_STATES
from smc.automata.hoa import to_hoa
from smc.cli.common import (
    DISCOUNT,
    STATE_LIMIT,
    OutputFile,
    SmcCommand,
    print_route,
    read_input,
    start_kwargs,
    syntax_option,
    warn,
    warn_all,
    write_output,
)
from smc.discount import DEFAULT_GAMMA
from smc.documents import Source, syntax_of
from smc.errors import InputError
from smc.logic.syntaxes import SyntaxName
from smc.machines.formats import dump_dfa, dump_reward_machine
from smc.machines.rmtxt import write_rm_txt
from smc.machines.skill import SkillMachine, dump_skill_machine
from smc.pipeline import CompileOptions, build, build_for_env, parse_constraints, parse_names, read_alphabet

__all__ = [
    "command",
    "Emit",
    "EMITS",
    "DEFAULT_EMIT",
    "format_for",
]


def _dot(graph: str) -> Callable[[Any, Source | None], str]:
    """The writer of a DOT picture made by ``smc.viz.dot``'s ``graph``, imported when one is written.

    graphviz and the drawing code were a tenth of the start of every
    ``smc compile``, which mostly writes JSON.
    """

    def write(built: Any, source: Source | None) -> str:
        from smc.viz import dot

        return str(getattr(dot, graph)(built).source)

    return write


@dataclass(frozen=True)
class Emit:
    """One ``--emit`` kind: how to write what :func:`smc.pipeline.build` makes, in each format."""

    writers: Mapping[str, Callable[[Any, Source | None], str]]
    help: str = ""


EMITS: dict[str, Emit] = {
    "sm": Emit(
        writers={
            "json": lambda sm, source: dump_skill_machine(sm, "json"),
            "yaml": lambda sm, source: dump_skill_machine(sm, "yaml"),
            "dot": _dot("skill_machine_graph"),
        },
        help="the skill machine (default)",
    ),
    "rm": Emit(
        writers={
            "json": lambda rm, source: dump_reward_machine(rm, "json", source),
            "yaml": lambda rm, source: dump_reward_machine(rm, "yaml", source),
            "rm-txt": lambda rm, source: write_rm_txt(rm),
            "dot": _dot("reward_machine_graph"),
        },
        help="the reward machine",
    ),
    "dfa": Emit(
        writers={
            "json": lambda dfa, source: dump_dfa(dfa, "json", source),
            "yaml": lambda dfa, source: dump_dfa(dfa, "yaml", source),
            "hoa": lambda dfa, source: to_hoa(dfa),
            "dot": _dot("dfa_graph"),
        },
        help="the minimal DFA",
    ),
}
DEFAULT_EMIT = "sm"

_ALL_FORMATS = sorted({name for emit in EMITS.values() for name in emit.writers})
#: The syntaxes an ``-o`` name may announce (``.yml`` is YAML, ``.txt`` the reward-machines text format).
_OUTPUT_SYNTAXES = tuple(_ALL_FORMATS)


def format_for(emit: str, requested: str | None, output: str | None) -> str:
    """The format to write: as requested, else from the output's suffix, else JSON.

    The ``-o`` option has already refused a suffix no emit kind is written in.
    A ``--format`` the suffix contradicts is refused: smc reads files by
    their suffix, so YAML in ``out.json`` could never be read back. A name
    without a suffix (``/dev/null``) takes any format.

    Raises:
        InputError: a contradicting format, or one ``emit`` has no writer for.
    """
    suffix = syntax_of(output) if output not in (None, "-") else None
    if requested is not None and suffix is not None and requested != suffix:
        raise InputError(
            f"--format {requested} disagrees with the output name {output}, which smc would read as {suffix}",
            hint="drop --format (the suffix picks the format) or give the file a matching suffix",
        )
    chosen = requested or suffix or "json"
    writers = EMITS[emit].writers
    if chosen not in writers:
        raise InputError(
            f"--emit {emit} cannot be written as {chosen}; choose one of {', '.join(writers)}",
        )
    return chosen


def print_explanation(sm: SkillMachine) -> None:
    """The ``--explain`` table, on stderr (stdout stays the machine file)."""
    from rich.console import Console  # here, not at the top: only --explain draws a table
    from rich.table import Table

    from smc.machines.explain import explain

    console = Console(stderr=True, highlight=False)
    if not console.is_terminal:  # a log file or pipe: do not squeeze rows into 80 columns
        console.width = 160
    table = Table(title=f"skill machine of {sm.source.file or 'the task'}", title_justify="left")
    for header in ("state", "kind", "achieve", "avoid", "skill", "value"):
        table.add_column(header, overflow="fold")
    for row in explain(sm):
        value = "" if row.value is None else f"{row.value:.4g}"
        if row.value is None:  # a terminal state
            table.add_row(str(row.state), row.kind, row.note, "", "", "")
            continue
        achieve = row.achieve + (f" ({row.note})" if row.note else "")
        avoid = row.avoid + (f"; cannot avoid on the way (not a constraint): {row.unavoidable}" if row.unavoidable else "")
        table.add_row(str(row.state), row.kind, achieve, avoid, row.skill, value)
    console.print(table, markup=False)


@click.command("compile", cls=SmcCommand)
@click.argument("task", required=False, type=click.Path(dir_okay=False, allow_dash=True))
@click.option("-e", "--formula", "formula_text", metavar="LTL", help="Compile this formula text instead of a file.")
@click.option("-o", "--output", metavar="PATH", type=OutputFile(*_OUTPUT_SYNTAXES, dash=True),
              help="Write here (atomically) instead of stdout; '-' is stdout. The suffix picks the format "
                   "(.json .yaml .yml .hoa .txt .dot .gv); a name without one gets --format or JSON.")
@click.option(
    "--emit",
    type=click.Choice(list(EMITS)),
    default=DEFAULT_EMIT,
    show_default=True,
    help="What to build: " + "; ".join(f"{name}: {emit.help}" for name, emit in EMITS.items()) + ".",
)
@click.option(
    "--format",
    "format_name",
    type=click.Choice(_ALL_FORMATS),
    help="Output format (default: from the -o suffix, else json); it must agree with the -o suffix.",
)
@click.option("--gamma", type=DISCOUNT, default=DEFAULT_GAMMA, show_default=True,
              help="Discount factor of value iteration over the reward machine; one whose power over the "
                   "task's depth underflows is refused.")
@click.option("--constraints", "constraints_text", metavar="A,B",
              help="Constraint propositions (default: the task's '# constraints:' header).")
@click.option("--alphabet", "alphabet_file", type=click.Path(dir_okay=False), metavar="FILE",
              help="JSON list of the label sets that can occur; planning ignores edges none satisfies "
                   "(with --env, in place of the env's own list).")
@click.option("--env", "env_name", metavar="NAME",
              help="Plan with this env's possible labels as the alphabet, and check the task's propositions exist in it.")
@click.option("--labeller", metavar="MODULE:FUNCTION", help="With --env: label a third-party env with this function.")
@click.option("--propositions", "propositions_text", metavar="A,B",
              help="With --env: the labeller's propositions (default: its attribute).")
@click.option("--explain", is_flag=True,
              help="Print a table of what the agent achieves and avoids in each state (stderr); with --env, "
              "also the global plan's legs from --start.")
@click.option("--start", metavar="classic|X,Y",
              help="With --explain and --env: where the global plan starts (default: the classic start, else the first).")
@click.option("--bundle", "bundle_path", type=click.Path(), metavar="PATH",
              help="With --explain and --env: the state-goal bundle to plan over (default: the env's shipped one).")
@click.option("--repeat", is_flag=True, help="Start the task over each time it is achieved.")
@click.option(
    "--max-states",
    type=STATE_LIMIT,
    default=DEFAULT_MAX_STATES,
    show_default=True,
    help="Stop with an error if the automaton needs more states.",
)
@syntax_option
def command(
    task: str | None,
    formula_text: str | None,
    output: str | None,
    emit: str,
    format_name: str | None,
    gamma: float,
    constraints_text: str | None,
    alphabet_file: str | None,
    env_name: str | None,
    labeller: str | None,
    propositions_text: str | None,
    explain: bool,
    start: str | None,
    bundle_path: str | None,
    repeat: bool,
    max_states: int,
    syntax: SyntaxName | None,
) -> None:
    """Compile TASK into a skill machine (default), reward machine or DFA.

    TASK is an LTL task file (.ltl, or - for stdin), a reward machine in the
    reward-machines text format (*.txt), or an smc DFA/reward-machine file
    (*.json, *.yaml). Output is byte-for-byte reproducible. See
    `man smc-compile` and `man 5 smc-formats` for the formats.
    """
    chosen_format = format_for(emit, format_name, output)
    for flag, value in (("--labeller", labeller), ("--propositions", propositions_text)):
        if value is not None and env_name is None:
            raise InputError(f"{flag} goes with --env (it labels the env the task is planned for)")
    if explain and emit != "sm":
        raise InputError("--explain describes skill machines; drop --emit or use --emit sm")
    for flag, value in (("--start", start), ("--bundle", bundle_path)):
        if value is not None and not (explain and env_name is not None):
            raise InputError(f"{flag} goes with --explain and --env (it says where the global plan starts and over what)")
    given = read_input(task, formula_text, syntax)
    constraints = parse_constraints(constraints_text) if constraints_text is not None else None
    alphabet = read_alphabet(alphabet_file) if alphabet_file is not None else None
    propositions = parse_names(propositions_text, what="proposition", option="--propositions") if propositions_text else None
    options = CompileOptions(max_states=max_states, repeat=repeat, gamma=gamma, constraints=constraints, alphabet=alphabet)
    if env_name is not None:
        from smc.envs import make_env

        env = make_env(env_name, labeller=labeller, propositions=propositions)
        try:
            built, warnings = build_for_env(emit, given, env, options)
        finally:
            env.close()
    else:
        built, given = build(emit, given, options)
        warnings = given.warnings
    text = EMITS[emit].writers[chosen_format](built, given.source)
    warn_all(warnings)
    if explain and isinstance(built, SkillMachine):
        print_explanation(built)
        if env_name is not None:
            _explain_global_plan(built, env_name, start, bundle_path, labeller, propositions)
    write_output(text, output)


def _explain_global_plan(
    sm: SkillMachine, env_name: str, start: str | None, bundle_path: str | None, labeller: str | None,
    propositions: tuple[str, ...] | None,
) -> None:
    """The global plan's route from the start, where the bundle has state goals (else a note saying why not)."""
    from smc.envs import make_env, model_of
    from smc.envs.registry import short_name_of
    from smc.runtime.planner import plan_globally, state_goal_problem
    from smc.skills import default_bundle, load_bundle, shipped_bundles

    if bundle_path is None and short_name_of(env_name) not in shipped_bundles():
        warn(f"no global plan: {env_name} ships no bundle; give --bundle PATH")
        return
    env = make_env(env_name, labeller=labeller, propositions=propositions, **start_kwargs(start))
    try:
        primitives = load_bundle(bundle_path or default_bundle(env_name), env)
        problem = state_goal_problem(primitives)
        if problem is not None:
            warn(f"no global plan: {problem}")
            return
        layout = getattr(env.unwrapped, "layout", None)
        if start is None and getattr(layout, "classic_start", None) is not None:
            observation = env.unwrapped.state_of(layout.classic_start)  # type: ignore[attr-defined, union-attr]
        elif start is None:
            model = model_of(env)
            observation = model.start_states[0] if model is not None else env.reset(seed=0)[0]
        else:
            observation = env.reset(seed=0)[0]
        print_route(env, plan_globally(sm, primitives).route(int(observation)))
    finally:
        env.close()
