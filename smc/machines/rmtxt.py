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
literals, ``!`` for negation, ``True`` and ``False``. The public code reads
these files with ``eval``; smc parses them with regular expressions and
checks them: an edge whose label overlaps another edge of the same state
with a different target or reward is an error naming both lines, and a
non-terminal state whose labels do not cover every letter is completed with
an explicit failure state (terminal, reward 0), with a warning naming the
letters that were missing. (The public code silently sends such letters to
its terminal state.)
"""

from __future__ import annotations

import math
import re

from smc.automata.bdd import Alphabet, Function, releases_bdds
from smc.errors import FormatError
from smc.logic import boolexpr as bx
from smc.logic.boolexpr import BoolExpr
from smc.machines.reward import RewardMachine, RMEdge

__all__ = ["read_rm_txt", "write_rm_txt"]

_INTEGER = r"[+-]?\d+"
_NUMBER = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_EDGE = re.compile(
    rf"\(\s*(?P<source>{_INTEGER})\s*,\s*(?P<target>{_INTEGER})\s*,\s*"
    rf"(?P<quote>['\"])(?P<label>[^'\"]*)(?P=quote)\s*,\s*"
    rf"ConstantRewardFunction\s*\(\s*(?P<reward>{_NUMBER})\s*\)\s*\)\s*\Z"
)
_TERMINALS = re.compile(rf"\[\s*(?:{_INTEGER}\s*(?:,\s*{_INTEGER}\s*)*,?\s*)?\]\s*\Z")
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
                at = column + offset + (len(literal) - len(literal.lstrip()))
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
                    shown = item or "nothing"
                    raise self.error(
                        number,
                        f"expected a proposition, True or False in the label, found {shown!r}",
                        column=at,
                        hint="labels are DNF: literals joined by '&', terms by '|', '!' for not; no parentheses",
                    )
                literals.append(bx.neg(atom) if negated else atom)
            terms.append(bx.conj(*literals))
        return bx.disj(*terms)


@releases_bdds
def read_rm_txt(text: str, file: str = "<string>") -> tuple[RewardMachine, tuple[str, ...]]:
    """Parse a reward-machines text file into a complete :class:`RewardMachine`.

    States keep their relative order (sorted by number) and are renumbered
    ``0 ..``; an added failure state comes last. Accepting states are the
    terminal states some transition with a positive reward enters. Labels are
    re-simplified, and edges with the same source, target and reward merged.

    Returns:
        The machine and the warnings a user should see (completed states,
        ignored edges).

    Raises:
        FormatError: malformed lines (with line and column), or conflicting
            edges (naming both lines).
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
    initial = int(initial_text)
    terminal = {int(x) for x in re.findall(_INTEGER, terminal_text)}

    parsed: list[tuple[int, int, int, BoolExpr, float]] = []
    for number, body, column in content[2:]:
        match = _EDGE.match(body)
        if not match:
            raise reader.error(
                number,
                "expected an edge (FROM, TO, 'LABEL', ConstantRewardFunction(REWARD))",
                column=column,
                hint="only constant rewards are supported",
            )
        label_column = column + match.start("label")
        reward = float(match.group("reward"))
        if not math.isfinite(reward):
            raise reader.error(number, "the reward is not a finite number", column=column + match.start("reward"))
        label = reader.label(match.group("label"), number, label_column)
        parsed.append((number, int(match.group("source")), int(match.group("target")), label, reward))

    names: dict[str, None] = {}
    for *_, label, _ in parsed:
        for v in bx.variables(label):
            names.setdefault(v.name, None)  # type: ignore[arg-type]
    alphabet = Alphabet(tuple(names))
    ids = sorted({initial, *terminal, *(p[1] for p in parsed), *(p[2] for p in parsed)})
    index = {state: i for i, state in enumerate(ids)}
    warnings: list[str] = []

    moves: list[dict[tuple[int, float], tuple[Function, int]]] = [{} for _ in ids]
    for number, source, target, label, reward in parsed:
        if source in terminal:
            warnings.append(f"{file}:{number}: edge out of terminal state {source} ignored")
            continue
        guard = alphabet.from_expr(label)
        if guard == alphabet.false:
            warnings.append(f"{file}:{number}: label '{bx.to_string(label)}' matches no letter; edge ignored")
            continue
        key = (index[target], reward)
        for other_key, (other_guard, other_line) in moves[index[source]].items():
            overlap = guard & other_guard
            if other_key != key and overlap != alphabet.false:
                raise FormatError(
                    f"edges on lines {other_line} and {number} both leave state {source} on "
                    f"'{alphabet.letters_text(overlap)}' but disagree on target or reward",
                    file=file,
                    line=number,
                )
        previous = moves[index[source]].get(key)
        moves[index[source]][key] = (guard if previous is None else previous[0] | guard, number)

    failure = len(ids)
    needs_failure = False
    edges: list[RMEdge] = []
    for state, source_id in enumerate(ids):
        if source_id in terminal:
            edges.append(RMEdge(state, state, bx.B_TRUE, 0.0))
            continue
        covered = alphabet.false
        for (target, reward), (guard, _) in sorted(moves[state].items()):
            covered = covered | guard
            edges.append(RMEdge(state, target, alphabet.to_expr(guard), reward))
        if covered != alphabet.true:
            needs_failure = True
            missing = alphabet.to_expr(~covered)
            edges.append(RMEdge(state, failure, missing, 0.0))
            warnings.append(
                f"{file}: state {source_id} has no edge for '{bx.to_string(missing)}'; "
                f"added an edge to a failure state (reward 0)"
            )
    states = len(ids) + needs_failure
    terminal_states = {index[s] for s in terminal}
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


def _reward_text(reward: float) -> str:
    return str(int(reward)) if reward.is_integer() else repr(reward)


@releases_bdds
def write_rm_txt(machine: RewardMachine) -> str:
    """The machine in the reward-machines text format.

    Labels are rewritten as DNF without spaces, as the public code's
    evaluator expects. Edges out of terminal states are left out (that code
    ignores them).

    Raises:
        FormatError: a proposition name is not made of letters, digits and
            ``_`` (the format has no quoting), or is ``True``/``False``.
    """
    for name in machine.propositions:
        if not _NAME.match(name) or name in ("True", "False"):
            raise FormatError(f"proposition {name!r} cannot be written in the rm-txt format (no quoting there)")
    alphabet = Alphabet(machine.propositions)
    terminal = sorted(machine.terminal_states)
    lines = [f"{machine.initial} # initial state", f"[{', '.join(map(str, terminal))}] # terminal states"]
    for edge in machine.edges:
        if edge.source in machine.terminal_states:
            continue
        dnf = alphabet.to_expr(alphabet.from_expr(edge.label))
        lines.append(f"({edge.source},{edge.target},'{_dnf_text(dnf)}',ConstantRewardFunction({_reward_text(edge.reward)}))")
    return "\n".join(lines) + "\n"


def _dnf_text(e: BoolExpr) -> str:
    """A DNF in the format's spelling: ``a&!b|c``, ``True``, ``False``."""
    if e is bx.B_TRUE:
        return "True"
    if e is bx.B_FALSE:
        return "False"
    terms = e.args if e.op == "|" else (e,)
    out = []
    for term in terms:
        literals = term.args if term.op == "&" else (term,)
        out.append("&".join(("!" + lit.args[0].name) if lit.op == "!" else lit.name for lit in literals))  # type: ignore[operator]
    return "|".join(out)
