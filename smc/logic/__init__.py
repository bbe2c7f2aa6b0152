"""Logic: LTL formulas, propositional expressions, parsing, semantics, normal forms."""

from __future__ import annotations

from smc.logic.boolexpr import BoolExpr
from smc.logic.formula import Formula, propositions, to_string, to_unicode
from smc.logic.parser import parse_formula, parse_label

__all__ = [
    "BoolExpr",
    "Formula",
    "parse_formula",
    "parse_label",
    "propositions",
    "to_string",
    "to_unicode",
]
