"""smc: compile LTL tasks into skill machines and execute them zero-shot."""

from smc._version import __version__
from smc.errors import InputError, ParseError, SmcError
from smc.logic import BoolExpr, Formula, parse_formula, parse_label

__all__ = [
    "__version__",
    "BoolExpr",
    "Formula",
    "InputError",
    "ParseError",
    "SmcError",
    "parse_formula",
    "parse_label",
]
