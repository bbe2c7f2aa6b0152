"""Reading any machine file: its ``schema`` says what it is, its suffix only how to parse it.

``coffee.json`` may hold a DFA, a reward machine or a skill machine; which
one is the document's ``schema`` field (:mod:`smc.documents`), never its
name. Everything that takes "a machine file" (``smc compile``, ``smc run``,
``smc viz``, :func:`smc.pipeline.read_compile_input`) reads it here.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from smc.automata.dfa import DFA
from smc.documents import describe_kind, kind_of, read_document
from smc.errors import FormatError
from smc.machines.formats import DFA_SCHEMA, RM_SCHEMA, parse_dfa, parse_reward_machine
from smc.machines.reward import RewardMachine
from smc.machines.skill import SCHEMA as SM_SCHEMA
from smc.machines.skill import SkillMachine, parse_skill_machine

__all__ = ["MACHINE_SCHEMAS", "Machine", "load_machine", "parse_machine"]

#: What a machine file can hold.
Machine = DFA | RewardMachine | SkillMachine

#: The parser of each machine schema family.
MACHINE_SCHEMAS: dict[str, Callable[[Any, str], Machine]] = {
    DFA_SCHEMA.split("/")[0]: parse_dfa,
    RM_SCHEMA.split("/")[0]: parse_reward_machine,
    SM_SCHEMA.split("/")[0]: parse_skill_machine,
}


def parse_machine(data: Any, file: str = "<string>") -> Machine:
    """The machine a parsed document describes, by its schema.

    Raises:
        FormatError: the document is not a machine (naming what it is
            instead, e.g. a run report), or is malformed.
    """
    parse = MACHINE_SCHEMAS.get(kind_of(data) or "")
    if parse is None:
        expected = ", ".join(schema for schema in (DFA_SCHEMA, RM_SCHEMA, SM_SCHEMA))
        hint = "a bundle is its directory: give NAME.wvf, not its manifest" if kind_of(data) == "smc.wvf-bundle" else None
        raise FormatError(f"schema: expected a machine ({expected}); this is {describe_kind(data)}", file=file, hint=hint)
    return parse(data, file)


def load_machine(path: str | Path) -> Machine:
    """Read a DFA, reward-machine or skill-machine file (JSON, or YAML by suffix in any case)."""
    return parse_machine(read_document(path), str(path))
