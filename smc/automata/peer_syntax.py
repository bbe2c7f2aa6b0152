"""Formulas spelled for other LTLf tools: Spot and ltlf2dfa.

The tools disagree with smc, and with each other, on spelling: Spot's LTLf
``X`` is the *weak* next and ``X[!]`` the strong one, while ltlf2dfa's ``X``
is strong and its ``WX`` weak; ltlf2dfa has no ``W``, ``M`` or ``xor``. Both
functions print the negation normal form of the formula, fully
parenthesised, so precedence never matters; the differential tests and
``benchmarks/compile.py`` feed them to the peers.
"""

from __future__ import annotations

from smc.logic.formula import Formula
from smc.logic.transform import nnf

__all__ = ["to_spot", "to_ltlf2dfa"]


class _Printer:
    """Prints an NNF formula; a class rather than a recursive closure (no reference cycle)."""

    def __init__(self, strong_next: str, weak_next: str, native_weak_until: bool) -> None:
        self.strong_next = strong_next
        self.weak_next = weak_next
        self.native_weak_until = native_weak_until
        self.memo: dict[Formula, str] = {}

    def text(self, node: Formula) -> str:
        done = self.memo.get(node)
        if done is not None:
            return done
        op, args = node.op, node.args
        if op in ("true", "false"):
            result = op
        elif op == "ap":
            result = '"' + node.name.replace("\\", "\\\\").replace('"', '\\"') + '"'  # type: ignore[union-attr]
            if node.name.isidentifier() and node.name.islower():  # type: ignore[union-attr]
                result = node.name  # type: ignore[assignment]
        elif op == "!":
            result = f"!{self.text(args[0])}"
        elif op in ("&", "|"):
            result = "(" + f" {op} ".join(self.text(a) for a in args) + ")"
        elif op in ("X", "WX"):
            result = f"({self.strong_next if op == 'X' else self.weak_next}({self.text(args[0])}))"
        elif op in ("F", "G"):
            result = f"({op}({self.text(args[0])}))"
        elif op in ("U", "R") or self.native_weak_until:
            result = f"(({self.text(args[0])}) {op} ({self.text(args[1])}))"
        elif op == "W":  # f W g = (f U g) | G f
            f, g = (self.text(a) for a in args)
            result = f"((({f}) U ({g})) | (G({f})))"
        else:  # f M g = g U (f & g)
            f, g = (self.text(a) for a in args)
            result = f"(({g}) U (({f}) & ({g})))"
        self.memo[node] = result
        return result


def to_spot(f: Formula) -> str:
    """``f`` for ``spot.from_ltlf``: ``X[!]`` strong, ``X`` weak."""
    return _Printer("X[!]", "X", native_weak_until=True).text(nnf(f))


def to_ltlf2dfa(f: Formula) -> str:
    """``f`` for ltlf2dfa's parser: ``X`` strong, ``WX`` weak, ``W``/``M`` rewritten with ``U``."""
    return _Printer("X", "WX", native_weak_until=False).text(nnf(f))
