"""What a task means, as a document: the facts ``smc check`` reports.

:func:`check_report` gathers a parsed task's canonical form (ASCII and
Unicode), propositions, constraints, the syntax it was read in and the
warnings its text deserves, and its syntactic class, with a sentence per
top-level conjunct, as the ``smc.check/1`` document (``man smc-check``).
"""

from __future__ import annotations

from typing import Any

from smc.logic.classify import classify
from smc.logic.formula import propositions, to_unicode
from smc.logic.taskfile import Task

__all__ = ["CHECK_SCHEMA", "check_report"]

#: The schema of :func:`check_report`'s document.
CHECK_SCHEMA = "smc.check/1"


def check_report(task: Task) -> dict[str, Any]:
    """The facts ``smc check`` reports, as a JSON-ready dict (schema ``smc.check/1``)."""
    classification = classify(task.formula)
    return {
        "schema": CHECK_SCHEMA,
        "file": task.path,
        "name": task.name,
        "env": task.env,
        "formula": classification.text,
        "unicode": to_unicode(task.formula),
        "propositions": list(propositions(task.formula)),
        "constraints": list(task.constraints),
        "syntax": task.syntax,
        "warnings": [str(w) for w in task.warnings],
        "class": classification.fragment,
        "conjuncts": [
            {"formula": text, "class": fragment, "meaning": meaning}
            for text, fragment, meaning in classification.conjuncts
        ],
        "explanation": classification.explanation(),
    }
