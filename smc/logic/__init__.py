"""Logic: LTL formulas, propositional expressions, parsing, semantics, normal forms."""

from __future__ import annotations

import sys

from smc.logic.boolexpr import BoolExpr
from smc.logic.formula import Formula, propositions
from smc.logic.parser import parse_formula, parse_label
from smc.logic.printer import to_string, to_unicode

# Formulas up to smc.logic.parser.MAX_DEPTH operators deep are walked
# recursively by several stages; give them room (Python frames, not C stack).
if sys.getrecursionlimit() < 20_000:
    sys.setrecursionlimit(20_000)

__all__ = [
    "BoolExpr",
    "Formula",
    "parse_formula",
    "parse_label",
    "propositions",
    "to_string",
    "to_unicode",
]
