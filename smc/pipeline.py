"""The compiler pipeline as library calls: what ``smc compile`` does, one call away.

``task.ltl -> Formula -> DFA -> RewardMachine -> SkillMachine``. Each stage is
also available on its own (:func:`build_dfa`, :func:`build_reward_machine`,
:func:`build_skill_machine`), starting from a :class:`CompileInput` that says
what was read: a task, a reward machine in the public text format, or an smc
DFA / reward-machine file. Warnings (a task achieved by any first step, an
imported machine that had to be completed) are collected on the result, never
printed: only :mod:`smc.cli` prints.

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
from smc.errors import FormatError, InputError
from smc.fileio import read_bytes
from smc.logic.formula import Formula, propositions
from smc.logic.taskfile import Task, decode_task, parse_name_list, parse_task, read_task
from smc.machines.formats import load_machine
from smc.machines.plan import DEFAULT_GAMMA
from smc.machines.reward import RewardMachine, reward_machine
from smc.machines.rmtxt import read_rm_txt
from smc.machines.skill import SkillMachine, Source, skill_machine

__all__ = [
    "CompileInput",
    "input_kind",
    "read_compile_input",
    "text_compile_input",
    "build_dfa",
    "build_reward_machine",
    "build_skill_machine",
    "compile_task",
    "read_alphabet",
    "env_alphabet",
    "skill_machine_for_env",
    "parse_constraints",
]


@dataclass(frozen=True)
class CompileInput:
    """What the user asked to compile, read and checked.

    Exactly one of ``task``, ``dfa`` and ``reward_machine`` is set, by kind:
    ``"ltl"`` (a task), ``"rm-txt"`` (a reward machine in the public text
    format), ``"machine"`` (an smc DFA or reward-machine JSON/YAML file).

    Attributes:
        declared_constraints: constraints the input itself names (a task's
            ``# constraints:`` header, a skill machine's constraints), the
            default for planning.
        warnings: messages for the user, collected as stages run.
    """

    kind: str
    source: Source | None
    file: str | None = None
    task: Task | None = None
    dfa: DFA | None = None
    reward_machine: RewardMachine | None = None
    declared_constraints: tuple[str, ...] = ()
    warnings: tuple[str, ...] = field(default=(), compare=False)

    @property
    def formula(self) -> Formula | None:
        return self.task.formula if self.task is not None else None

    @property
    def propositions(self) -> tuple[str, ...]:
        """The alphabet of whatever was read."""
        if self.task is not None:
            return propositions(self.task.formula)
        machine = self.dfa if self.dfa is not None else self.reward_machine
        return machine.propositions  # type: ignore[union-attr]

    def warn(self, message: str) -> CompileInput:
        """A copy with one more warning."""
        return replace(self, warnings=self.warnings + (message,))


def input_kind(path: str) -> str:
    """The kind of an input file, by name: ``rm-txt``, ``machine`` (JSON/YAML) or ``ltl``."""
    name = path.lower()
    if name.endswith(".txt"):
        return "rm-txt"
    if name.endswith((".json", ".yaml", ".yml")):
        return "machine"
    return "ltl"


def _read_text(path: str) -> str:
    return decode_task(read_bytes(path), path)


def text_compile_input(text: str, file: str = "<formula>") -> CompileInput:
    """A task given as text (``--formula``, or a file read from stdin)."""
    task = parse_task(text, file)
    return CompileInput("ltl", Source(text, None if file.startswith("<") else file), file=file, task=task,
                        declared_constraints=task.constraints)


def read_compile_input(path: str | Path) -> CompileInput:
    """Read a task file, a reward-machine text file or an smc machine file, by suffix."""
    name = str(path)
    kind = input_kind(name)
    if kind == "ltl":
        parsed = read_task(name)
        return CompileInput(kind, Source(parsed.text, parsed.path), file=name, task=parsed,
                            declared_constraints=parsed.constraints)
    if kind == "rm-txt":
        text = _read_text(name)
        machine, warnings = read_rm_txt(text, name)
        return CompileInput(kind, Source(text, name), file=name, reward_machine=machine, warnings=tuple(warnings))
    if name.lower().endswith((".sm.json", ".sm.yaml", ".sm.yml")):
        # A skill machine's reward machine can be re-planned or exported.
        from smc.machines.skill import load_skill_machine

        sm = load_skill_machine(name)
        return CompileInput(kind, sm.source, file=name, reward_machine=sm.reward_machine,
                            declared_constraints=sm.constraints)
    loaded = load_machine(name)
    if isinstance(loaded, DFA):
        return CompileInput(kind, None, file=name, dfa=loaded)
    return CompileInput(kind, None, file=name, reward_machine=loaded)


def build_dfa(given: CompileInput, *, max_states: int = DEFAULT_MAX_STATES) -> tuple[DFA, CompileInput]:
    """The task's minimal DFA (and the input with any new warnings).

    Raises:
        UnachievableTaskError: the task can never be achieved.
        LimitError: more than ``max_states`` states would be needed.
    """
    if given.dfa is not None:
        dfa = given.dfa
    elif given.task is not None:
        dfa = translate(given.task.formula, max_states=max_states)
    else:
        raise InputError(
            "this input is a reward machine; a DFA can only be compiled from a task or a DFA file",
            file=given.file,
            hint="use --emit rm",
        )
    for message in check_task(dfa, file=given.file):
        given = given.warn(f"{given.file}: {message}" if given.file else message)
    return dfa, given


def build_reward_machine(
    given: CompileInput, *, repeat: bool = False, max_states: int = DEFAULT_MAX_STATES
) -> tuple[RewardMachine, CompileInput]:
    """The reward machine: read from the input, or built from the task's DFA."""
    if given.reward_machine is not None:
        if repeat and not given.reward_machine.repeat:
            raise InputError("--repeat applies to tasks and DFAs, not to a reward machine", file=given.file)
        return given.reward_machine, given
    dfa, given = build_dfa(given, max_states=max_states)
    return reward_machine(dfa, repeat=repeat), given


def parse_constraints(text: str, *, what: str = "--constraints") -> tuple[str, ...]:
    """``"a, b"`` as constraint names (quoted names allowed)."""
    return parse_name_list(text, what="constraint", file=what)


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
    letters = None
    if alphabet is not None:
        known = frozenset(machine.propositions)
        letters = sorted({frozenset(letter) & known for letter in alphabet}, key=sorted)
    source = given.source if given.source is not None else Source("", given.file)
    sm = skill_machine(machine, source=source, gamma=gamma, constraints=chosen, alphabet=letters)
    for state in sm.plan.unachievable_states():
        given = given.warn(f"state {state}: nothing rewarding can be reached from it with the given alphabet")
    return sm, given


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
    if isinstance(task, Task):
        given = CompileInput("ltl", Source(task.text, None if task.path.startswith("<") else task.path),
                             file=task.path, task=task, declared_constraints=task.constraints)
    else:
        given = read_compile_input(task)
    sm, _ = build_skill_machine(
        given, gamma=gamma, constraints=constraints, alphabet=alphabet, repeat=repeat, max_states=max_states
    )
    return sm


def env_alphabet(env: Any, task_propositions: Sequence[str], *, name: str | None = None) -> tuple[frozenset[str], ...]:
    """The label sets ``env`` can produce, after checking it knows every task proposition.

    Raises:
        InputError: a proposition the env lacks (naming it and listing the
            env's), or an env that cannot list its possible labels.
    """
    from smc.envs import possible_labels_of, propositions_of

    called = name or getattr(getattr(env, "spec", None), "id", None) or type(env.unwrapped).__name__
    known = propositions_of(env) or ()
    unknown = [p for p in task_propositions if p not in known]
    if unknown:
        raise InputError(
            f"proposition {unknown[0]!r} does not exist in env {called} "
            f"(its propositions: {', '.join(known) or 'none'})"
        )
    letters = possible_labels_of(env)
    if letters is None:
        raise InputError(f"env {called} cannot list its possible labels; give --alphabet FILE instead")
    return tuple(sorted(letters, key=sorted))


def read_alphabet(path: str | Path) -> tuple[frozenset[str], ...]:
    """An alphabet file: a JSON list of label sets, each a list of proposition names.

    Raises:
        FormatError: with the line and column of a JSON syntax error, or the
            index of the first entry that is not a list of names.
    """
    name = str(path)
    text = _read_text(name)
    try:
        data: Any = json.loads(text)
    except json.JSONDecodeError as error:
        raise FormatError(f"invalid JSON: {error.msg}", file=name, line=error.lineno, column=error.colno) from None
    if not isinstance(data, list) or not data:
        raise FormatError("an alphabet is a non-empty JSON list of label sets (lists of names)", file=name)
    letters = []
    for index, entry in enumerate(data):
        if not isinstance(entry, list) or not all(isinstance(n, str) and n for n in entry):
            raise FormatError(f"[{index}]: expected a list of proposition names, got {json.dumps(entry)}", file=name)
        letters.append(frozenset(entry))
    return tuple(letters)


def skill_machine_for_env(
    path: str | Path,
    env: Any,
    *,
    bundle_constraints: Sequence[str],
    gamma: float = DEFAULT_GAMMA,
    constraints: Sequence[str] | None = None,
    use_alphabet: bool = True,
    repeat: bool = False,
) -> tuple[SkillMachine, tuple[str, ...]]:
    """The skill machine to run in ``env``: loaded (``*.sm.json``/``*.sm.yaml``) or compiled for it.

    A task is compiled with the env's possible labels as the alphabet (unless
    ``use_alphabet`` is false) and with the constraints of its
    ``# constraints:`` header, or, without one, the bundle's constraints that
    the task mentions. Returns the machine and any warnings.

    Raises:
        InputError: the task reads a proposition the env lacks.
    """
    from smc.machines.skill import load_skill_machine

    name = str(path)
    if name.lower().endswith((".sm.json", ".sm.yaml", ".sm.yml")):
        sm = load_skill_machine(name)
        env_alphabet(env, sm.propositions)  # the same proposition check as for tasks
        return sm, ()
    given = read_compile_input(name)
    task_props = given.propositions
    letters = env_alphabet(env, task_props)
    if constraints is None:
        constraints = given.declared_constraints or tuple(c for c in bundle_constraints if c in task_props)
    sm, given = build_skill_machine(
        given, gamma=gamma, constraints=constraints, alphabet=letters if use_alphabet else None, repeat=repeat
    )
    return sm, given.warnings
