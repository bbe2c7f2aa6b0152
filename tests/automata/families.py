"""Systematic families of LTLf formulas, one size parameter each (the number of propositions).

Shared by the differential tests (small sizes, against MONA and Spot) and
``benchmarks/compile.py`` (growing sizes, time against minimal DFA size).
The families cover every temporal operator (``U R W M X WX F G``) in chains
nested to the left and to the right, alternating pairs of operators, unary
nestings under ``&`` and ``|``, the same shapes under Boolean context
(negation, a conjoined safety condition, a disjoined reachability goal),
and conjunctions and disjunctions of small patterns over neighbouring
propositions. Propositions are ``p1 .. pn``; a family of size ``n`` uses
exactly ``n`` of them.
"""

from __future__ import annotations

from collections.abc import Callable

__all__ = ["FAMILIES", "formula"]

Generator = Callable[[int], str]


def _p(i: int) -> str:
    return f"p{i}"


def _right(ops: str, n: int) -> str:
    """``p1 o1 (p2 o2 (... pn))``, cycling through the operators ``ops``."""
    text = _p(n)
    for i in range(n - 1, 0, -1):
        text = f"{_p(i)} {ops[(i - 1) % len(ops)]} ({text})"
    return text


def _left(ops: str, n: int) -> str:
    """``((p1 o1 p2) o2 p3) ... pn``."""
    text = _p(1)
    for i in range(2, n + 1):
        text = f"({text}) {ops[(i - 2) % len(ops)]} {_p(i)}"
    return text


def _nest(ops: tuple[str, ...], junction: str, n: int) -> str:
    """``o1 (p1 j o2 (p2 j ... on pn))``: unary operators nested under a Boolean junction."""
    text = f"{ops[(n - 1) % len(ops)]} {_p(n)}"
    for i in range(n - 1, 0, -1):
        text = f"{ops[(i - 1) % len(ops)]} ({_p(i)} {junction} {text})"
    return text


def _many(template: str, junction: str, n: int) -> str:
    """The template over ``a = p_i`` (and ``b = p_{i+1}``), joined by ``junction``."""
    uses_b = "{b}" in template
    count = n - 1 if uses_b else n
    return f" {junction} ".join(template.format(a=_p(i), b=_p(i + 1)) for i in range(1, count + 1))


_PATTERNS = {
    "F": "F {a}",
    "G": "G {a}",
    "GF": "G F {a}",
    "FG": "F G {a}",
    "X": "X {a}",
    "U": "({a} U {b})",
    "R": "({a} R {b})",
    "W": "({a} W {b})",
    "M": "({a} M {b})",
    "response": "G ({a} -> F {b})",
    "next-response": "G ({a} -> X {b})",
    "next2-response": "G ({a} -> X X {b})",
    "weak-next-response": "G ({a} -> WX {b})",
    "sequence2": "F ({a} & X F {b})",
    "until-next": "({a} U X {b})",
    "F-and-next": "F ({a} & X {b})",
    "G-or-next": "G ({a} | X {b})",
    "F-until": "F ({a} U {b})",
    "G-until": "G ({a} U {b})",
    "not-until": "!({a} U {b})",
}

FAMILIES: dict[str, Generator] = {}

for _op in "URWM":
    FAMILIES[f"{_op}-right"] = lambda n, op=_op: _right(op, n)
    FAMILIES[f"{_op}-left"] = lambda n, op=_op: _left(op, n)
    FAMILIES[f"not-{_op}-right"] = lambda n, op=_op: f"!({_right(op, n)})"
    FAMILIES[f"not-{_op}-left"] = lambda n, op=_op: f"!({_left(op, n)})"
    FAMILIES[f"{_op}-right-and-G"] = lambda n, op=_op: f"({_right(op, n - 1)}) & G !{_p(n)}"
    FAMILIES[f"{_op}-left-or-F"] = lambda n, op=_op: f"({_left(op, n - 1)}) | F {_p(n)}"
for _ops in ("UR", "WM", "UW", "RM", "UM", "RW", "URWM"):
    FAMILIES[f"{_ops}-right"] = lambda n, ops=_ops: _right(ops, n)
    FAMILIES[f"{_ops}-left"] = lambda n, ops=_ops: _left(ops, n)
for _unary in (("F",), ("G",), ("X",), ("WX",), ("F", "X"), ("X", "F"), ("G", "F"), ("F", "G"), ("G", "WX")):
    _name = "".join(_unary)
    FAMILIES[f"nest-and-{_name}"] = lambda n, ops=_unary: _nest(ops, "&", n)
    FAMILIES[f"nest-or-{_name}"] = lambda n, ops=_unary: _nest(ops, "|", n)
for _name, _template in _PATTERNS.items():
    FAMILIES[f"and-{_name}"] = lambda n, t=_template: _many(t, "&", n)
    FAMILIES[f"or-{_name}"] = lambda n, t=_template: _many(t, "|", n)
FAMILIES["sequence"] = lambda n: _nest(("F",), "& X", n)
FAMILIES["sequence-and-G"] = lambda n: f"{_nest(('F',), '& X', n - 1)} & G !{_p(n)}"
FAMILIES["next-chain"] = lambda n: " & ".join([f"{'X ' * (n - 1)}{_p(1)}"] + [
    f"G ({_p(i)} -> X {_p(i + 1)})" for i in range(1, n)])
FAMILIES["next-counter"] = lambda n: f"F ({_p(1)} & " + " & ".join(f"X {_p(i)}" for i in range(2, n + 1)) + ")"


def formula(family: str, n: int) -> str:
    """The text of ``family`` at size ``n`` (``n >= 2``)."""
    return FAMILIES[family](n)
