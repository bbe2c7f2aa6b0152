"""The compiler pipeline as library calls: what ``smc compile`` does, one call away.

``task.ltl -> Formula -> DFA -> RewardMachine -> SkillMachine``. Each stage is
also available on its own (:func:`build_dfa`, :func:`build_reward_machine`,
:func:`build_skill_machine`, or :func:`build` by name), starting from a
:class:`CompileInput`: one value read from a file or text (a task, a DFA, a
reward machine or a skill machine) plus where it came from. Which value a
file holds is decided once: its suffix picks the parser
(:func:`smc.documents.syntax_of`), and a JSON/YAML document's ``schema``
picks the machine (:func:`smc.machines.load.parse_machine`). Warnings (a
task achieved by any first step, an imported machine that had to be
completed) are collected on the result, never printed: only :mod:`smc.cli`
prints.

Example:
    >>> import smc
    >>> sm = smc.compile_task("tasks/office/coffee.ltl")
    >>> str(sm.skill(sm.initial))
    'coffee & !decoration & !@decoration'
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from smc.automata import DEFAULT_MAX_STATES, DFA, check_task, translate
from smc.discount import DEFAULT_GAMMA
from smc.documents import Source, parse_document, syntax_of
from smc.errors import FormatError, InputError, SmcError
from smc.fileio import read_bytes
from smc.logic.boolexpr import to_string
from smc.logic.boolexpr import variables as bool_variables
from smc.logic.formula import Formula, propositions
from smc.logic.syntaxes import SyntaxName
from smc.logic.taskfile import Task, decode_task, parse_name_list, parse_task, read_task
from smc.machines.load import Machine, load_machine
from smc.machines.plan import unavoidable
from smc.machines.reward import RewardMachine, check_start, reward_machine
from smc.machines.rmtxt import read_rm_txt
from smc.machines.skill import SkillMachine, skill_machine

__all__ = [
    "BUILDS",
    "Compilable",
    "CompileInput",
    "CompileOptions",
    "build",
    "build_for_env",
    "build_dfa",
    "build_reward_machine",
    "build_skill_machine",
    "compile_task",
    "env_alphabet",
    "machine_warnings",
    "parse_constraints",
    "parse_names",
    "read_alphabet",
    "read_compile_input",
    "skill_machine_for_env",
    "task_input",
    "text_compile_input",
]

#: What can be compiled: a parsed task, or a machine read from a file.
Compilable = Task | Machine

#: The stages :func:`build` can stop at: the DFA, the reward machine, the skill machine.
BUILDS = ("dfa", "rm", "sm")


@dataclass(frozen=True)
class CompileInput:
    """What the user asked to compile, read and checked: one value and its provenance.

    Attributes:
        value: the task, DFA, reward machine or skill machine that was read.
        source: the text it was compiled from, when known (a task's file, a
            reward-machine text file, a skill machine's own source block).
        file: the name it was read from, for messages.
        warnings: messages for the user, collected as stages run.
    """

    value: Compilable
    source: Source | None = None
    file: str | None = None
    warnings: tuple[str, ...] = field(default=(), compare=False)

    @property
    def formula(self) -> Formula | None:
        """The task's formula, when a task (or a machine that records one) was read."""
        return self.value.formula

    @property
    def propositions(self) -> tuple[str, ...]:
        """The alphabet of whatever was read."""
        if isinstance(self.value, Task):
            return propositions(self.value.formula)
        return self.value.propositions

    @property
    def declared_constraints(self) -> tuple[str, ...]:
        """Constraints the input itself names (a task's ``# constraints:`` header, a skill machine's), the planning default."""
        if isinstance(self.value, (Task, SkillMachine)):
            return self.value.constraints
        return ()

    def warn(self, message: str) -> CompileInput:
        """A copy with one more warning."""
        return replace(self, warnings=self.warnings + (message,))


def task_input(task: Task) -> CompileInput:
    """A parsed task as a compile input (its text is the provenance, its parse warnings the first warnings)."""
    file = None if task.path.startswith("<") else task.path
    return CompileInput(task, Source(task.text, file), file=task.path, warnings=tuple(str(w) for w in task.warnings))


def _read_text(path: str) -> str:
    return decode_task(read_bytes(path), path)


def text_compile_input(text: str, file: str = "<formula>", *, syntax: SyntaxName | None = None) -> CompileInput:
    """A task given as text (``--formula``, or a file read from stdin), in ``syntax`` (see :func:`parse_task`)."""
    return task_input(parse_task(text, file, syntax=syntax))


def read_compile_input(path: str | Path, *, syntax: SyntaxName | None = None) -> CompileInput:
    """Read a task (``.ltl`` or any other name), a reward-machine text file (``.txt``) or a machine file.

    The suffix, in any case, picks the parser; a JSON/YAML file's ``schema``
    says whether it is a DFA, a reward machine or a skill machine. ``syntax``
    is how a task's formula is written (see :func:`smc.logic.taskfile.parse_task`);
    other files have no formula to read in one.

    Raises:
        InputError: ``syntax`` given for a file that is not a task.
    """
    name = str(path)
    file_syntax = syntax_of(name)
    if syntax is not None and file_syntax in ("rm-txt", "json", "yaml"):
        raise InputError(f"--syntax applies to task files, and {name} is a machine file", file=name)
    if file_syntax == "rm-txt":
        text = _read_text(name)
        machine, warnings = read_rm_txt(text, name)
        return CompileInput(machine, Source(text, name), file=name, warnings=tuple(warnings))
    if file_syntax in ("json", "yaml"):
        loaded = load_machine(name)
        # A skill machine keeps its task's provenance; DFA and reward-machine files are their own source.
        return CompileInput(loaded, loaded.source if isinstance(loaded, SkillMachine) else None, file=name)
    return task_input(read_task(name, syntax=syntax))


def build_dfa(
    given: CompileInput, *, max_states: int = DEFAULT_MAX_STATES, allow_empty: bool = False
) -> tuple[DFA, CompileInput]:
    """The task's minimal DFA (and the input with any new warnings).

    Args:
        allow_empty: return the DFA of a task no trace satisfies (one
            rejecting state, as MONA and Spot do) with a warning, instead of
            refusing it. Exporting an automaton wants it; planning and
            running cannot use it.

    Raises:
        InputError: the input is a reward or skill machine, which has no DFA.
        UnachievableTaskError: the task can never be achieved (unless
            ``allow_empty``).
        LimitError: more than ``max_states`` states would be needed.
    """
    value = given.value
    if isinstance(value, DFA):
        dfa = value
    elif isinstance(value, Task):
        dfa = translate(value.formula, max_states=max_states)
    else:
        what = "a skill machine" if isinstance(value, SkillMachine) else "a reward machine"
        raise InputError(
            f"this input is {what}; a DFA can only be compiled from a task or a DFA file",
            file=given.file,
            hint="use --emit rm",
        )
    if dfa.is_empty and allow_empty:
        messages: tuple[str, ...] = (
            "the task can never be achieved: no finite trace satisfies it; the automaton accepts nothing",
        )
    else:
        messages = check_task(dfa, file=given.file)
    for message in messages:
        given = given.warn(f"{given.file}: {message}" if given.file else message)
    return dfa, given


def build_reward_machine(
    given: CompileInput, *, repeat: bool = False, max_states: int = DEFAULT_MAX_STATES, allow_empty: bool = False
) -> tuple[RewardMachine, CompileInput]:
    """The reward machine: read from the input (a skill machine's own), or built from the task's DFA.

    ``allow_empty`` as for :func:`build_dfa`.
    """
    value = given.value
    machine = value.reward_machine if isinstance(value, SkillMachine) else value
    if isinstance(machine, RewardMachine):
        if repeat and not machine.repeat:
            raise InputError("--repeat applies to tasks and DFAs, not to a reward machine", file=given.file)
        for message in check_start(machine, file=given.file):
            given = given.warn(f"{given.file}: {message}" if given.file else message)
        return machine, given
    dfa, given = build_dfa(given, max_states=max_states, allow_empty=allow_empty)
    return reward_machine(dfa, repeat=repeat), given


def parse_names(text: str, *, what: str, option: str) -> tuple[str, ...]:
    """An option's ``"a, b"`` as distinct names (quoted names allowed; ``""`` is none), the one way every command reads them."""
    return parse_name_list(text, what=what, file=option)


def parse_constraints(text: str) -> tuple[str, ...]:
    """``--constraints a,b`` as constraint names."""
    return parse_names(text, what="constraint", option="--constraints")


def build_skill_machine(
    given: CompileInput,
    *,
    gamma: float = DEFAULT_GAMMA,
    constraints: Sequence[str] | None = None,
    alphabet: Iterable[Iterable[str]] | None = None,
    repeat: bool = False,
    max_states: int = DEFAULT_MAX_STATES,
) -> tuple[SkillMachine, CompileInput]:
    """Plan over the reward machine: the skill machine, ready to save or run.

    Args:
        constraints: propositions whose constraint primitives skills use;
            ``None`` takes the input's own (a task file's ``# constraints:``
            header, a skill machine's constraints).
        alphabet: the label sets that can occur (e.g. an env's
            ``possible_labels()``); it is projected onto the task's
            propositions, and edges no set satisfies are ignored by planning.
    """
    machine, given = build_reward_machine(given, repeat=repeat, max_states=max_states)
    chosen = tuple(constraints) if constraints is not None else given.declared_constraints
    source = given.source if given.source is not None else Source("", given.file)
    try:
        sm = skill_machine(machine, source=source, gamma=gamma, constraints=chosen, alphabet=alphabet)
    except SmcError as error:  # planning knows no file names; the input does
        raise error.with_file(given.file) if given.file else error from None
    for state in sm.plan.unachievable_states():
        given = given.warn(f"state {state}: nothing rewarding can be reached from it with the given alphabet")
    return sm, given


@dataclass(frozen=True)
class CompileOptions:
    """The options that change what is built (not how it is written).

    ``constraints`` ``None`` takes the input's own; ``alphabet`` ``None``
    plans over every letter.
    """

    max_states: int = DEFAULT_MAX_STATES
    repeat: bool = False
    gamma: float = DEFAULT_GAMMA
    constraints: tuple[str, ...] | None = None
    alphabet: tuple[frozenset[str], ...] | None = None


def build(
    kind: str, given: CompileInput, options: CompileOptions = CompileOptions()
) -> tuple[DFA | RewardMachine | SkillMachine, CompileInput]:
    """Compile ``given`` up to the stage ``kind`` names (one of :data:`BUILDS`), with ``options``.

    A task that can never be achieved still has a DFA and a reward machine
    (one rejecting state, as MONA and Spot write it), built with a warning;
    only a skill machine refuses it, having nothing to plan for.
    """
    if kind == "dfa":
        return build_dfa(given, max_states=options.max_states, allow_empty=True)
    if kind == "rm":
        return build_reward_machine(given, repeat=options.repeat, max_states=options.max_states, allow_empty=True)
    if kind == "sm":
        return build_skill_machine(
            given, gamma=options.gamma, constraints=options.constraints, alphabet=options.alphabet,
            repeat=options.repeat, max_states=options.max_states,
        )
    raise InputError(f"unknown stage {kind!r}; expected one of {', '.join(BUILDS)}")


def build_for_env(
    kind: str, given: CompileInput, env: Any, options: CompileOptions = CompileOptions()
) -> tuple[DFA | RewardMachine | SkillMachine, tuple[str, ...]]:
    """What a command given ``--env`` builds: a skill machine planned exactly as ``smc run`` plans it
    (:func:`skill_machine_for_env`), or a DFA or reward machine whose propositions the env has.

    ``smc compile --env`` and ``smc viz --env`` build through here, so every
    command that takes ``--env`` writes, draws and runs the same machine.
    ``options.alphabet`` (an ``--alphabet`` file) replaces the env's own
    list of label sets; a compiled skill machine is re-planned from its reward machine (with its own constraints
    unless ``options.constraints`` says otherwise). Returns the result and
    the warnings about it.
    """
    if isinstance(given.value, SkillMachine):
        constraints = given.value.constraints if options.constraints is None else options.constraints
        options = replace(options, constraints=constraints)
        given = replace(given, value=given.value.reward_machine)
    if kind == "sm":
        return skill_machine_for_env(
            given, env, gamma=options.gamma, constraints=options.constraints, alphabet=options.alphabet,
            repeat=options.repeat, max_states=options.max_states,
        )
    env_alphabet(env, given.propositions)  # the task's propositions must exist there
    built, given = build(kind, given, replace(options, alphabet=None))
    return built, given.warnings


def compile_task(
    task: str | Path | Task,
    *,
    gamma: float = DEFAULT_GAMMA,
    constraints: Sequence[str] | None = None,
    alphabet: Iterable[Iterable[str]] | None = None,
    repeat: bool = False,
    max_states: int = DEFAULT_MAX_STATES,
) -> SkillMachine:
    """Compile a task file (or parsed :class:`Task`) all the way to its skill machine.

    Warnings are dropped; use :func:`build_skill_machine` to see them.
    """
    given = task_input(task) if isinstance(task, Task) else read_compile_input(task)
    sm, _ = build_skill_machine(
        given, gamma=gamma, constraints=constraints, alphabet=alphabet, repeat=repeat, max_states=max_states
    )
    return sm


def env_alphabet(
    env: Any, task_propositions: Sequence[str], *, name: str | None = None
) -> tuple[frozenset[str], ...] | None:
    """The label sets ``env`` can produce, after checking it knows every task proposition.

    ``None`` when the env cannot list them (no tabular model, no
    ``possible_labels``): such an env is planned for over every letter, as
    ``smc train`` trains for it, rather than refused.

    Raises:
        InputError: a proposition the env lacks (naming it and listing the
            env's).
    """
    from smc.envs import possible_labels_of, propositions_of

    known = propositions_of(env) or ()
    unknown = [p for p in task_propositions if p not in known]
    if unknown:
        raise InputError(
            f"proposition {unknown[0]!r} does not exist in env {_env_called(env, name)} "
            f"(its propositions: {', '.join(known) or 'none'})"
        )
    letters = possible_labels_of(env)
    return None if letters is None else tuple(sorted(letters, key=sorted))


def _env_called(env: Any, name: str | None = None) -> str:
    """An env's name for messages: as given, else its short name or Gymnasium id, else its class."""
    from smc.envs.registry import short_name_of

    env_id = getattr(getattr(env, "spec", None), "id", None)
    return name or (env_id and (short_name_of(env_id) or env_id)) or type(env.unwrapped).__name__


def _unlisted_alphabet_warning(env: Any) -> str:
    """The warning for planning without an alphabet because ``env`` cannot list its label sets."""
    return (
        f"env {_env_called(env)} cannot list its possible labels, so the task is planned over every label set; "
        "to plan with the ones that occur, give its labeller a possible_labels attribute (man 7 smc-envs) "
        "or give --alphabet FILE"
    )


def read_alphabet(path: str | Path) -> tuple[frozenset[str], ...]:
    """An alphabet file: a JSON list of label sets, each a list of proposition names.

    Raises:
        FormatError: with the line and column of a JSON syntax error, or the
            index of the first entry that is not a list of names.
    """
    name = str(path)
    data = parse_document(_read_text(name), "json", name)
    if not isinstance(data, list) or not data:
        raise FormatError("an alphabet is a non-empty JSON list of label sets (lists of names)", file=name)
    letters = []
    for index, entry in enumerate(data):
        if not isinstance(entry, list) or not all(isinstance(n, str) and n for n in entry):
            raise FormatError(f"[{index}]: expected a list of proposition names, got {json.dumps(entry)}", file=name)
        letters.append(frozenset(entry))
    return tuple(letters)


def skill_machine_for_env(
    path: CompileInput | str | Path,
    env: Any,
    *,
    bundle_constraints: Sequence[str] | None = None,
    gamma: float = DEFAULT_GAMMA,
    constraints: Sequence[str] | None = None,
    use_alphabet: bool = True,
    alphabet: Iterable[Iterable[str]] | None = None,
    repeat: bool = False,
    max_states: int = DEFAULT_MAX_STATES,
) -> tuple[SkillMachine, tuple[str, ...]]:
    """The skill machine to run in ``env``: a skill-machine file as it is, anything else compiled for it.

    Every command that takes ``--env`` plans through here (``smc compile``,
    ``smc viz --emit sm``, ``smc run``), so they all draw, write and run the
    same machine. A task is compiled with the env's possible labels as the
    alphabet (``alphabet``, e.g. an ``--alphabet`` file, in their place;
    none with ``use_alphabet`` false) and with the constraints of its
    ``# constraints:`` header, or, without one, the bundle's constraints
    that the task mentions (``bundle_constraints`` ``None``: the env's
    suggested ones, which the shipped bundles are trained with). An env that
    cannot list its labels is planned for over every letter, with a warning:
    whatever ``smc train`` trains for can be run. Returns the machine and
    the warnings about it (:func:`machine_warnings`).

    Raises:
        InputError: the task reads a proposition the env lacks, or
            ``alphabet`` is given with ``use_alphabet`` false.
    """
    if alphabet is not None and not use_alphabet:
        raise InputError("give --alphabet or --no-alphabet, not both")
    given = path if isinstance(path, CompileInput) else read_compile_input(path)
    if isinstance(given.value, SkillMachine):
        env_alphabet(env, given.value.propositions)  # the same proposition check as for tasks
        return given.value, machine_warnings(given.value, given.file)
    if bundle_constraints is None:
        from smc.envs import suggested_constraints_of

        bundle_constraints = suggested_constraints_of(env)
    task_props = given.propositions
    letters = env_alphabet(env, task_props)
    unlisted: tuple[str, ...] = ()
    if alphabet is not None:
        letters = tuple(frozenset(letter) for letter in alphabet)
    elif letters is None and use_alphabet:
        unlisted = (_unlisted_alphabet_warning(env),)
    if constraints is None:
        constraints = given.declared_constraints or tuple(c for c in bundle_constraints if c in task_props)
    sm, given = build_skill_machine(
        given, gamma=gamma, constraints=constraints, alphabet=letters if use_alphabet else None, repeat=repeat,
        max_states=max_states,
    )
    return sm, unlisted + given.warnings + machine_warnings(sm)


def machine_warnings(sm: SkillMachine, file: str | None = None) -> tuple[str, ...]:
    """What to tell a user about to run ``sm``: failures its skills cannot steer around.

    A stage must avoid the letters of its failure edges, but a skill only
    sees the constraints it was planned with (:func:`smc.machines.plan.unavoidable`):
    ``G !coffee`` without ``coffee`` among them lets the agent walk through
    coffee and fail. One warning per such condition, naming the states. A
    skill-machine file (``file`` given) also gets the start-state checks of
    :func:`smc.machines.reward.check_start`.
    """
    warnings = [f"{file}: {message}" for message in check_start(sm.reward_machine, file=file)] if file else []
    blind: dict[str, list[int]] = {}
    names: dict[str, list[str]] = {}
    for plan in sm.plan.state_plans:
        if plan is None or not plan.achievable:
            continue
        condition = unavoidable(plan.sigma_c, sm.propositions, sm.constraints, sm.plan.alphabet)
        if condition.op != "false":
            text = to_string(condition)
            blind.setdefault(text, []).append(plan.state)
            names[text] = sorted({v.name for v in bool_variables(condition)})  # type: ignore[misc]
    constraints = ", ".join(sm.constraints) or "none"
    for text, states in blind.items():
        where = f"state{'s' if len(states) > 1 else ''} {', '.join(map(str, states))}"
        suggestion = ",".join([*sm.constraints, *names[text]])
        warnings.append(
            f"{where} must avoid {text}, which no constraint of the skill machine sees (constraints: {constraints}): "
            f"its skills may walk through such states and fail; plan with --constraints {suggestion} and run it with "
            f"a bundle trained with them (smc train --constraints {suggestion})"
        )
    return tuple(warnings)
