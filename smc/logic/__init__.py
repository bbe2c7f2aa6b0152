"""Logic: LTL formulas, propositional expressions, parsing, semantics, normal forms.

The parser's entry points load on first use: importing a module of this
package for its types (``smc.logic.syntaxes``, as ``smc --help`` does
through the command line's shared options) must not load Lark and the
grammar, a third of that command's start.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from smc._lazy import lazy_attributes
from smc.logic.boolexpr import BoolExpr
from smc.logic.formula import Formula, propositions, to_string, to_unicode

if TYPE_CHECKING:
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

_LAZY = {"parse_formula": "smc.logic.parser", "parse_label": "smc.logic.parser"}


__getattr__ = lazy_attributes(__name__, _LAZY, globals())
