"""``smc compile``: a task (or a machine file) to a DFA or reward machine, in one of several formats.

The command is a table: each ``--emit`` kind says how to build its object from
the input and which ``--format`` writers it has. A new kind (the skill
machine) is one more :class:`Emit` entry in :data:`EMITS`, and a new option
one more field of :class:`CompileOptions`.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import click

from smc.automata import DEFAULT_MAX_STATES, DFA, check_task, translate
from smc.automata.hoa import to_hoa
from smc.cli.common import warn, write_output
from smc.errors import InputError
from smc.logic.formula import Formula
from smc.logic.taskfile import Task, decode_task, parse_task, read_task
from smc.machines.formats import dump_dfa, dump_reward_machine, load_machine
from smc.machines.reward import RewardMachine, reward_machine
from smc.machines.rmtxt import read_rm_txt, write_rm_txt
from smc.machines.skill import Source
from smc.viz.dot import dfa_graph, reward_machine_graph

__all__ = [
    "command",
    "CompileInput",
    "CompileOptions",
    "Emit",
    "EMITS",
    "DEFAULT_EMIT",
    "read_input",
    "input_kind",
    "build_dfa",
    "build_reward_machine",
    "format_for",
]


@dataclass(frozen=True)
class CompileInput:
    """What the user asked to compile, read and checked.

    Exactly one of ``task``, ``dfa`` and ``reward_machine`` is set, by kind:
    ``"ltl"`` (a task), ``"rm-txt"`` (a reward machine in the public text
    format), ``"machine"`` (an smc DFA or reward-machine JSON/YAML file).
    """

    kind: str
    source: Source | None
    task: Task | None = None
    dfa: DFA | None = None
    reward_machine: RewardMachine | None = None
    warnings: tuple[str, ...] = ()

    @property
    def formula(self) -> Formula | None:
        return self.task.formula if self.task is not None else None


@dataclass(frozen=True)
class CompileOptions:
    """The options that change what is built (not how it is written)."""

    max_states: int = DEFAULT_MAX_STATES
    repeat: bool = False
    file: str | None = None


@dataclass(frozen=True)
class Emit:
    """One ``--emit`` kind: how to build it and how to write it in each format."""

    build: Callable[[CompileInput, CompileOptions], Any]
    writers: Mapping[str, Callable[[Any, Source | None], str]]
    help: str = ""


def input_kind(path: str) -> str:
    """The kind of an input file, by name: ``rm-txt``, ``machine`` (JSON/YAML) or ``ltl``."""
    name = path.lower()
    if name.endswith(".txt"):
        return "rm-txt"
    if name.endswith((".json", ".yaml", ".yml")):
        return "machine"
    return "ltl"


def read_input(task: str | None, formula_text: str | None = None) -> CompileInput:
    """Read TASK (a file or ``-`` for stdin) or ``--formula`` text into a :class:`CompileInput`."""
    if (task is None) == (formula_text is None):
        raise InputError("give exactly one of TASK or --formula")
    if formula_text is not None:
        parsed = parse_task(formula_text, "<formula>")
        return CompileInput("ltl", Source(formula_text), task=parsed)
    if task == "-":
        text = decode_task(sys.stdin.buffer.read(), "<stdin>")
        return CompileInput("ltl", Source(text, "<stdin>"), task=parse_task(text, "<stdin>"))
    kind = input_kind(task)  # type: ignore[arg-type]
    if kind == "ltl":
        parsed = read_task(task)  # type: ignore[arg-type]
        return CompileInput(kind, Source(parsed.text, parsed.path), task=parsed)
    if kind == "rm-txt":
        text = _read_text(task)  # type: ignore[arg-type]
        machine, warnings = read_rm_txt(text, task)  # type: ignore[arg-type]
        return CompileInput(kind, Source(text, task), reward_machine=machine, warnings=warnings)
    loaded = load_machine(task)  # type: ignore[arg-type]
    if isinstance(loaded, DFA):
        return CompileInput(kind, None, dfa=loaded)
    return CompileInput(kind, None, reward_machine=loaded)


def _read_text(path: str) -> str:
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError("no such file", file=path) from None
    except IsADirectoryError:
        raise InputError("is a directory, expected a file", file=path) from None
    except OSError as error:
        raise InputError(f"cannot read: {error.strerror}", file=path) from None
    return decode_task(data, path)


def build_dfa(given: CompileInput, options: CompileOptions) -> DFA:
    """The task's minimal DFA; refuses tasks that can never be achieved, warns about trivial ones."""
    if given.dfa is not None:
        dfa = given.dfa
    elif given.task is not None:
        dfa = translate(given.task.formula, max_states=options.max_states)
    else:
        raise InputError(
            "this input is a reward machine; a DFA can only be compiled from a task or a DFA file",
            file=options.file,
            hint="use --emit rm",
        )
    where = given.task.path if given.task is not None else options.file
    for message in check_task(dfa, file=where):
        warn(f"{where}: {message}")
    return dfa


def build_reward_machine(given: CompileInput, options: CompileOptions) -> RewardMachine:
    """The reward machine: read from the input, or built from the task's DFA."""
    if given.reward_machine is not None:
        if options.repeat and not given.reward_machine.repeat:
            raise InputError("--repeat applies to tasks and DFAs, not to a reward machine", file=options.file)
        return given.reward_machine
    return reward_machine(build_dfa(given, options), repeat=options.repeat)


EMITS: dict[str, Emit] = {
    "dfa": Emit(
        build=build_dfa,
        writers={
            "json": lambda dfa, source: dump_dfa(dfa, "json", source),
            "yaml": lambda dfa, source: dump_dfa(dfa, "yaml", source),
            "hoa": lambda dfa, source: to_hoa(dfa),
            "dot": lambda dfa, source: dfa_graph(dfa).source,
        },
        help="the minimal DFA",
    ),
    "rm": Emit(
        build=build_reward_machine,
        writers={
            "json": lambda rm, source: dump_reward_machine(rm, "json", source),
            "yaml": lambda rm, source: dump_reward_machine(rm, "yaml", source),
            "rm-txt": lambda rm, source: write_rm_txt(rm),
            "dot": lambda rm, source: reward_machine_graph(rm).source,
        },
        help="the reward machine",
    ),
}
DEFAULT_EMIT = "rm"

_SUFFIX_FORMATS = {
    ".json": "json", ".yaml": "yaml", ".yml": "yaml", ".hoa": "hoa", ".dot": "dot", ".gv": "dot", ".txt": "rm-txt",
}
_ALL_FORMATS = sorted({name for emit in EMITS.values() for name in emit.writers})


def format_for(emit: str, requested: str | None, output: str | None) -> str:
    """The format to write: as requested, else from the output's suffix, else JSON."""
    chosen = requested
    if chosen is None and output not in (None, "-"):
        chosen = _SUFFIX_FORMATS.get(Path(output).suffix.lower())  # type: ignore[arg-type]
    chosen = chosen or "json"
    writers = EMITS[emit].writers
    if chosen not in writers:
        raise InputError(
            f"--emit {emit} cannot be written as {chosen}; choose one of {', '.join(writers)}",
        )
    return chosen


@click.command("compile")
@click.argument("task", required=False, type=click.Path(dir_okay=False, allow_dash=True))
@click.option("-e", "--formula", "formula_text", metavar="LTL", help="Compile this formula text instead of a file.")
@click.option("-o", "--output", metavar="PATH", help="Write here (atomically) instead of stdout; '-' is stdout.")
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
    help="Output format (default: from the -o suffix, else json).",
)
@click.option("--repeat", is_flag=True, help="Reward machine that starts over each time the task is achieved.")
@click.option(
    "--max-states",
    type=click.IntRange(min=1),
    default=DEFAULT_MAX_STATES,
    show_default=True,
    help="Stop with an error if the automaton needs more states.",
)
def command(
    task: str | None,
    formula_text: str | None,
    output: str | None,
    emit: str,
    format_name: str | None,
    repeat: bool,
    max_states: int,
) -> None:
    """Compile TASK into a DFA or reward machine.

    TASK is an LTL task file (.ltl, or - for stdin), a reward machine in the
    reward-machines text format (*.txt), or an smc DFA/reward-machine file
    (*.json, *.yaml). Output is byte-for-byte reproducible. See
    `man smc-compile` for the formats.
    """
    chosen_format = format_for(emit, format_name, output)
    given = read_input(task, formula_text)
    options = CompileOptions(max_states=max_states, repeat=repeat, file=task)
    built = EMITS[emit].build(given, options)
    for message in given.warnings:  # only once the input is known to be usable
        warn(message)
    write_output(EMITS[emit].writers[chosen_format](built, given.source), output)
