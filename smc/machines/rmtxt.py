"""The reward-machine text format of the public reward-machines code (Toro Icarte et al.).

A file looks like this (``#`` starts a comment)::

    0 # initial state
    [2] # terminal states
    (0,0,'!f&!n',ConstantRewardFunction(0))
    (0,1,'f&!n',ConstantRewardFunction(0))
    (1,1,'!g&!n',ConstantRewardFunction(0))
    (1,2,'g&!n',ConstantRewardFunction(1))

Line 1 is the initial state, line 2 the list of terminal states, and every
other line an edge ``(from, to, 'label', ConstantRewardFunction(reward))``
whose label is a DNF over propositions: ``|`` between terms, ``&`` between
literals, ``!`` for negation, ``True`` and ``False``.

The format has no specification beyond the code that reads it, so smc reads
a file the way that loader does, and warns wherever the loader's reading is
not the obvious one:

* it tries a state's edges in order and takes the *first* whose label
  matches, so overlapping labels are legal: the earlier line wins (a warning
  names both lines);
* it keeps one edge per source and target (a later line replaces an earlier
  one) and treats every terminal state as the same state; smc keeps both
  lines and warns;
* a letter no edge matches ends the episode there, paying the reward of an
  edge into a terminal state; smc completes the state with an explicit
  failure state (terminal, reward 0) instead, and warns.

:func:`write_rm_txt` writes files that loader reads as the same machine: one
line per source and target, failure states as ordinary absorbing states
(only accepting states are listed as terminal), and a copy of a state where
one source reaches it with two different rewards. On reading, smc turns such
an absorbing state without reward back into a failure state.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

from smc.automata.bdd import Alphabet, Function
from smc.errors import FormatError
from smc.limits import MAX_NUMBER_LENGTH
from smc.logic import boolexpr as bx
from smc.logic.boolexpr import BoolExpr
from smc.logic.recursion import deep_recursion
from smc.machines.reward import RewardMachine, RMEdge

__all__ = ["read_rm_txt", "write_rm_txt", "MAX_OVERLAP_WARNINGS", "MAX_PROPOSITIONS"]

#: Most propositions a file may use: labels are simplified by a walk one
#: Python frame deep per proposition, within :data:`smc.logic.recursion.FRAMES`.
MAX_PROPOSITIONS = 16_000

#: At most this many overlap warnings per file; the rest are counted in one line.
MAX_OVERLAP_WARNINGS = 10
#: Letter descriptions in messages are cut to this many characters.
_MAX_LETTERS_TEXT = 120

# Every pattern reads each character one way (no two quantifiers can share a
# run of digits or spaces), so matching and failing are linear in the line:
# ``\d+\.?\d*`` once split a run of digits every way, 25 s for 20,000 digits.
_INTEGER = r"[+-]?\d+"
_NUMBER = r"[+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?"
_EDGE = re.compile(
    rf"\(\s*(?P<source>{_INTEGER})\s*,\s*(?P<target>{_INTEGER})\s*,\s*"
    rf"(?P<quote>['\"])(?P<label>[^'\"]*)(?P=quote)\s*,\s*"
    rf"ConstantRewardFunction\s*\(\s*(?P<reward>{_NUMBER})\s*\)\s*\)\s*\Z"
)
_TERMINALS = re.compile(rf"\[\s*(?:{_INTEGER}\s*(?:,\s*{_INTEGER}\s*)*(?:,\s*)?)?\]\s*\Z")
_NAME = re.compile(r"[A-Za-z0-9_]+\Z")


def _strip_comment(line: str) -> str:
    """``line`` without a ``#`` comment (a ``#`` inside quotes is part of the label)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            return line[:i]
    return line


@dataclass(frozen=True)
class _Line:
    """One edge line as written."""

    number: int
    source: int
    target: int
    label: BoolExpr
    reward: float

    @property
    def key(self) -> tuple[int, float]:
        return (self.target, self.reward)


class _Reader:
    """Parses one file, keeping what errors need to point at the problem."""

    def __init__(self, text: str, file: str) -> None:
        self.file = file
        self.lines = text.splitlines()

    def error(self, number: int, message: str, column: int | None = None, hint: str | None = None) -> FormatError:
        return FormatError(
            message,
            file=self.file,
            line=number,
            column=column,
            source_line=self.lines[number - 1] if column is not None else None,
            hint=hint,
        )

    def number(self, text: str, number: int, column: int, what: str) -> str:
        """``text``, a number the patterns matched, if it is at most :data:`MAX_NUMBER_LENGTH` characters long."""
        if len(text) > MAX_NUMBER_LENGTH:
            raise self.error(
                number,
                f"{what} is a number of {len(text):,} characters; smc reads numbers of at most {MAX_NUMBER_LENGTH}",
                column=column,
            )
        return text

    def content(self) -> list[tuple[int, str, int]]:
        """``(line number, text without comment, column of that text)`` for non-blank lines."""
        kept = []
        for number, raw in enumerate(self.lines, start=1):
            body = _strip_comment(raw)
            stripped = body.strip()
            if stripped:
                kept.append((number, stripped, len(body) - len(body.lstrip()) + 1))
        return kept

    def label(self, text: str, number: int, column: int) -> BoolExpr:
        """A DNF label: terms joined by ``|``, literals by ``&``, ``!`` negates."""
        terms = []
        offset = 0
        for term in text.split("|"):
            literals = []
            for literal in term.split("&"):
                start = offset + (len(literal) - len(literal.lstrip()))  # where the literal starts in the label
                at = column + start
                offset += len(literal) + 1
                item = literal.strip()
                negated = False
                while item.startswith("!"):
                    negated = not negated
                    item = item[1:].lstrip()
                if item == "True":
                    atom = bx.B_TRUE
                elif item == "False":
                    atom = bx.B_FALSE
                elif _NAME.match(item):
                    atom = bx.var(item)
                else:
                    # An empty literal sits before the next '&' or '|', or at the label's end.
                    shown = repr(item) if item else repr(text[start]) if start < len(text) else "the end of the label"
                    raise self.error(
                        number,
                        f"expected a proposition, True or False in the label, found {shown}",
                        column=at,
                        hint="labels are DNF: literals joined by '&', terms by '|', '!' for not; no parentheses",
                    )
                literals.append(bx.neg(atom) if negated else atom)
            terms.append(bx.conj(*literals))
        return bx.disj(*terms)

    def edges(self, content: list[tuple[int, str, int]]) -> list[_Line]:
        parsed = []
        for number, body, column in content:
            match = _EDGE.match(body)
            if not match:
                raise self.error(
                    number,
                    "expected an edge (FROM, TO, 'LABEL', ConstantRewardFunction(REWARD))",
                    column=column,
                    hint="only constant rewards are supported",
                )
            source, target, reward_text = (
                self.number(match.group(key), number, column + match.start(key), what)
                for key, what in (("source", "the source state"), ("target", "the target state"), ("reward", "the reward"))
            )
            reward = float(reward_text)
            if not math.isfinite(reward):
                raise self.error(number, "the reward is not a finite number", column=column + match.start("reward"))
            label = self.label(match.group("label"), number, column + match.start("label"))
            parsed.append(_Line(number, int(source), int(target), label, reward))
        return parsed


def _reward_text(reward: float) -> str:
    return str(int(reward)) if reward.is_integer() else repr(reward)


class _StateReading:
    """The edges of one non-terminal state, read first-match as the reference loader does."""

    def __init__(self, alphabet: Alphabet, file: str, source: int, terminal: set[int]) -> None:
        self.alphabet = alphabet
        self.file = file
        self.source = source
        self.terminal = terminal
        self.lines: list[_Line] = []
        self.guards: list[Function] = []

    def add(self, line: _Line, guard: Function) -> None:
        self.lines.append(line)
        self.guards.append(guard)

    def _letters(self, f: Function) -> str:
        text = self.alphabet.letters_text(f)
        return text if len(text) <= _MAX_LETTERS_TEXT else text[: _MAX_LETTERS_TEXT - 3] + "..."

    def replaced_lines(self) -> list[str]:
        """Warnings for lines the reference loader drops: one edge per source and target, one terminal."""
        groups: dict[int | None, list[_Line]] = {}
        for line in self.lines:
            # The loader keys a state's edges by target, every terminal state being one.
            groups.setdefault(None if line.target in self.terminal else line.target, []).append(line)
        warnings = []
        for target_key, group in groups.items():
            if len(group) < 2:
                continue
            last = group[-1]
            numbers = [str(line.number) for line in group]
            listed = (
                " and ".join(numbers) if len(group) == 2 else
                ", ".join(numbers[:-1]) + " and " + numbers[-1] if len(group) <= 5 else
                f"{', '.join(numbers[:3])}, ... and {numbers[-1]} ({len(group)} lines)"
            )
            targets = sorted({line.target for line in group})
            where = (
                f"enter a terminal state from state {self.source} (states "
                f"{', '.join(map(str, targets))}, one state to the reward-machines code)"
                if target_key is None and len(targets) > 1
                else f"lead from state {self.source} to state {last.target}"
            )
            warnings.append(
                f"{self.file}:{last.number}: lines {listed} {'both' if len(group) == 2 else 'all'} {where}; "
                f"the reward-machines code keeps only line {last.number} (its label and reward), "
                "smc reads every line"
            )
        return warnings

    def effective(self) -> tuple[dict[tuple[int, float], Function], list[str]]:
        """The letters each (target, reward) gets, earlier lines first, and the overlap warnings."""
        alphabet = self.alphabet
        by_key: dict[tuple[int, float], list[Function]] = {}
        for line, guard in zip(self.lines, self.guards, strict=True):
            by_key.setdefault(line.key, []).append(guard)
        unions = {key: alphabet.disjunction(parts) for key, parts in by_key.items()}
        if self._disjoint(list(unions.values())):
            return unions, []
        # Some lines of different targets or rewards overlap: the first line wins.
        warnings = []
        assigned = alphabet.false
        won: dict[tuple[int, float], Function] = {key: alphabet.false for key in by_key}
        for index, (line, guard) in enumerate(zip(self.lines, self.guards, strict=True)):
            lost = guard & assigned & ~won[line.key]
            if lost != alphabet.false:
                earlier = next(
                    i for i in range(index)
                    if self.lines[i].key != line.key and (self.guards[i] & lost) != alphabet.false
                )
                shown = self._letters(self.guards[earlier] & lost)
                if (guard & ~assigned) == alphabet.false:
                    fate = f"line {line.number} is never taken"
                else:
                    fate = f"line {self.lines[earlier].number} takes those letters"
                warnings.append(
                    f"{self.file}:{line.number}: lines {self.lines[earlier].number} and {line.number} both leave "
                    f"state {self.source} on '{shown}'; {fate} (the first matching line wins, as in the "
                    "reward-machines code)"
                )
            won[line.key] = won[line.key] | (guard & ~assigned)
            assigned = assigned | guard
        return won, warnings

    def _disjoint(self, parts: list[Function]) -> bool:
        """Whether the functions are pairwise disjoint (deepest first keeps every step small)."""
        union = self.alphabet.false
        for part in sorted(parts, key=lambda f: int(f.level), reverse=True):
            if (part & union) != self.alphabet.false:
                return False
            union = union | part
        return True

    def uncovered_message(self, missing: BoolExpr) -> str:
        """The warning for letters no line matches, saying what the reference loader does with them."""
        message = (
            f"{self.file}: state {self.source} has no edge for '{bx.to_string(missing)}'; "
            "added an edge to a failure state (reward 0)"
        )
        into_terminal = [line for line in self.lines if line.target in self.terminal]
        paid = into_terminal[-1].reward if into_terminal else 0.0
        if paid != 0.0:
            message += (
                f"; the reward-machines code ends the episode on those letters paying {_reward_text(paid)} "
                f"(the reward of line {into_terminal[-1].number})"
            )
        return message
@deep_recursion
def read_rm_txt(text: str, file: str = "<string>") -> tuple[RewardMachine, tuple[str, ...]]:
    """Parse a reward-machines text file into a complete :class:`RewardMachine`.

    States keep their relative order (sorted by number) and are renumbered
    ``0 ..``; an added failure state comes last. A state's lines are read
    first-match (an earlier line takes the letters it shares with a later
    one); lines with the same source, target and reward are joined. A
    non-terminal state that loops on every letter with reward 0 is a failure
    state (:func:`write_rm_txt` writes failure states that way). Accepting
    states are the terminal states some transition with a positive reward
    enters. Labels are re-simplified.

    Returns:
        The machine and the warnings a user should see (overlapping lines,
        lines the reward-machines code would drop, completed states,
        ignored edges).

    Raises:
        FormatError: malformed lines, with line and column; more than
            :data:`MAX_PROPOSITIONS` propositions.
    """
    reader = _Reader(text, file)
    content = reader.content()
    if len(content) < 2:
        raise FormatError(
            "a reward-machine file needs an initial-state line and a terminal-states line",
            file=file,
            line=len(reader.lines) or 1,
        )
    (initial_line, initial_text, initial_column), (terminal_line, terminal_text, terminal_column) = content[:2]
    if not re.fullmatch(_INTEGER, initial_text):
        raise reader.error(initial_line, "expected the initial state (an integer)", column=initial_column)
    if not _TERMINALS.match(terminal_text):
        raise reader.error(
            terminal_line, "expected the terminal states as a list, such as [2] or [2, 3]", column=terminal_column
        )
    initial = int(reader.number(initial_text, initial_line, initial_column, "the initial state"))
    terminal = {
        int(reader.number(found.group(), terminal_line, terminal_column + found.start(), "a terminal state"))
        for found in re.finditer(_INTEGER, terminal_text)
    }
    parsed = reader.edges(content[2:])

    names: dict[str, None] = {}
    for line in parsed:
        for v in bx.variables(line.label):
            names.setdefault(v.name, None)  # type: ignore[arg-type]
            if len(names) > MAX_PROPOSITIONS:
                raise reader.error(line.number, f"more than {MAX_PROPOSITIONS} propositions (the most smc reads)")
    alphabet = Alphabet(tuple(names))
    ids = sorted({initial, *terminal, *(line.source for line in parsed), *(line.target for line in parsed)})
    index = {state: i for i, state in enumerate(ids)}
    warnings: list[str] = []

    readings = {state: _StateReading(alphabet, file, state, terminal) for state in ids if state not in terminal}
    for line in parsed:
        if line.source in terminal:
            warnings.append(f"{file}:{line.number}: edge out of terminal state {line.source} ignored")
            continue
        guard = alphabet.from_expr(line.label)
        if guard == alphabet.false:
            warnings.append(f"{file}:{line.number}: label '{bx.to_string(line.label)}' matches no letter; edge ignored")
            continue
        readings[line.source].add(line, guard)

    overlaps: list[str] = []
    failure = len(ids)
    needs_failure = False
    edges: list[RMEdge] = []
    terminal_states = {index[s] for s in terminal}
    for state, source_id in enumerate(ids):
        if source_id in terminal:
            edges.append(RMEdge(state, state, bx.B_TRUE, 0.0))
            continue
        reading = readings[source_id]
        warnings.extend(reading.replaced_lines())
        won, overlap_warnings = reading.effective()
        overlaps.extend(overlap_warnings)
        covered = alphabet.disjunction(list(won.values()))
        for (target, reward), guard in sorted(won.items()):
            if guard != alphabet.false:
                edges.append(RMEdge(state, index[target], alphabet.to_expr(guard), reward))
        if covered != alphabet.true:
            needs_failure = True
            missing = alphabet.to_expr(~covered)
            edges.append(RMEdge(state, failure, missing, 0.0))
            warnings.append(reading.uncovered_message(missing))
        elif len(won) == 1 and next(iter(won)) == (source_id, 0.0):
            terminal_states.add(state)  # absorbing and never paying: how failure states are written
    warnings.extend(overlaps[:MAX_OVERLAP_WARNINGS])
    if len(overlaps) > MAX_OVERLAP_WARNINGS:
        warnings.append(f"{file}: {len(overlaps) - MAX_OVERLAP_WARNINGS} more lines overlap earlier ones")
    states = len(ids) + needs_failure
    if needs_failure:
        edges.append(RMEdge(failure, failure, bx.B_TRUE, 0.0))
        terminal_states.add(failure)
    edges.sort(key=lambda e: (e.source, e.target, e.reward))
    accepting = frozenset(
        e.target for e in edges if e.target in terminal_states and e.source not in terminal_states and e.reward > 0
    )
    machine = RewardMachine(
        propositions=alphabet.propositions,
        initial=index[initial],
        states=states,
        terminal_states=frozenset(terminal_states),
        accepting_states=accepting,
        edges=tuple(edges),
    )
    return machine, tuple(warnings)
@deep_recursion
def write_rm_txt(machine: RewardMachine) -> str:
    """The machine in the reward-machines text format, as that code's loader reads it.

    The loader keeps one edge per source and target and merges every terminal
    state into one, so: only accepting states are listed as terminal;
    failure states are written as ordinary states looping on ``True`` with
    reward 0; each source gets one line per target, its labels merged; and
    where one source reaches a state with two different rewards (a repeating
    task going back to its start with and without reward), the second reward
    leads to a copy of that state, numbered after the machine's states.
    Labels are DNF without spaces, ``True`` and ``False`` spelled as there.

    Raises:
        FormatError: a proposition name is not made of letters, digits and
            ``_`` (the format has no quoting) or is ``True``/``False``; or a
            state enters accepting states with two different rewards, which
            the loader cannot tell apart.
    """
    for name in machine.propositions:
        if not _NAME.match(name) or name in ("True", "False"):
            raise FormatError(f"proposition {name!r} cannot be written in the rm-txt format (no quoting there)")
    alphabet = Alphabet(machine.propositions)
    accepting = machine.accepting_states
    # (state, reward) -> the number of the copy of ``state`` entered with that reward.
    copies: dict[tuple[int, float], int] = {}

    def lines_of(source: int, written_source: int) -> list[str]:
        """The lines of ``source``'s edges, written as leaving ``written_source``."""
        if source in machine.failure_states:
            return [f"({written_source},{written_source},'True',ConstantRewardFunction(0))"]
        merged: dict[int, list[Function]] = {}
        reward_of: dict[int, float] = {}
        into_accepting: list[RMEdge] = []
        for edge in machine.successors(source):
            guard = alphabet.from_expr(edge.label)
            if guard == alphabet.false:
                continue
            if edge.target in accepting:
                into_accepting.append(edge)
                continue
            target = edge.target
            if target in reward_of and reward_of[target] != edge.reward:
                target = copies.setdefault((edge.target, edge.reward), machine.states + len(copies))
            reward_of.setdefault(target, edge.reward)
            merged.setdefault(target, []).append(guard)
        if len({e.reward for e in into_accepting}) > 1:
            raise FormatError(
                f"state {source} enters accepting states with different rewards "
                f"({', '.join(sorted({_reward_text(e.reward) for e in into_accepting}))}); the reward-machines "
                "code treats every terminal state as one, so this machine cannot be written as rm-txt"
            )
        if into_accepting:
            target = into_accepting[0].target
            reward_of[target] = into_accepting[0].reward
            merged[target] = [alphabet.from_expr(e.label) for e in into_accepting]
        return [
            f"({written_source},{target},'{_dnf_text(alphabet.to_expr(alphabet.disjunction(merged[target])))}',"
            f"ConstantRewardFunction({_reward_text(reward_of[target])}))"
            for target in sorted(merged)
        ]

    body: list[str] = []
    for state in range(machine.states):
        if state not in accepting:
            body.extend(lines_of(state, state))
    written = 0
    while written < len(copies):  # a copy's own lines may call for further copies
        for (original, _), number in list(copies.items())[written:]:
            body.extend(lines_of(original, number))
            written += 1
    header = [f"{machine.initial} # initial state", f"[{', '.join(map(str, sorted(accepting)))}] # terminal states"]
    return "\n".join(header + body) + "\n"


def _dnf_text(e: BoolExpr) -> str:
    """A DNF in the format's spelling: ``a&!b|c``, ``True``, ``False``."""
    if e is bx.B_TRUE:
        return "True"
    if e is bx.B_FALSE:
        return "False"
    terms: Sequence[BoolExpr] = e.args if e.op == "|" else (e,)
    out = []
    for term in terms:
        literals = term.args if term.op == "&" else (term,)
        out.append("&".join(f"!{lit.args[0].name}" if lit.op == "!" else str(lit.name) for lit in literals))
    return "|".join(out)
