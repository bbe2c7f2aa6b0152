"""What Spot and ltlf2dfa themselves make of formula text, as smc formulas, for the syntax tests.

* :func:`spot_reading`: Spot's parser; ``None`` where it refuses the text or
  reads it as something other than LTL (PSL, SERE).
* :func:`ltlf2dfa_reading`: ltlf2dfa's parser, its tree read by its
  documented n-ary meanings (``->`` folds left, a ``<->`` chain means all
  equal, ``U`` and ``R`` fold right, ``last`` is ``WX false``); the tests
  check those meanings against MONA.
* :func:`same_meaning`: equal languages on non-empty traces, by comparing
  smc's minimal DFAs (identical formulas are compared without translating).
"""

from __future__ import annotations

import functools
import warnings

from smc.automata import translate
from smc.logic import formula as fm
from smc.logic.formula import Formula

__all__ = ["spot_module", "spot_reading", "spot_text", "ltlf2dfa_parser", "ltlf2dfa_reading", "from_ltlf2dfa",
           "same_meaning", "strong_next"]


def spot_module():
    """Spot's Python bindings, or ``None`` when they are not installed."""
    try:
        with warnings.catch_warnings():  # its SWIG types lack __module__ (Python 3.12 warns)
            warnings.simplefilter("ignore", DeprecationWarning)
            import spot
    except ImportError:
        return None
    return spot


def spot_reading(text: str):
    """Spot's formula for ``text`` (a Spot object), or ``None`` where its parser refuses it or it is not LTL."""
    spot = spot_module()
    result = spot.parse_infix_psl(text)
    if result.errors or not result.f.is_ltl_formula():
        return None
    return result.f


@functools.cache
def ltlf2dfa_parser():
    """ltlf2dfa's parser, or ``None`` when ltlf2dfa is not installed."""
    try:
        from ltlf2dfa.parser.ltlf import LTLfParser
    except ImportError:
        return None
    return LTLfParser()


def ltlf2dfa_reading(text: str) -> Formula | None:
    """ltlf2dfa's reading of ``text`` as an smc formula, or ``None`` where its parser refuses it."""
    try:
        tree = ltlf2dfa_parser()(text)
    except Exception:  # noqa: BLE001 - Lark's exceptions, as ltlf2dfa raises them
        return None
    return from_ltlf2dfa(tree)


def from_ltlf2dfa(node) -> Formula:
    """An ltlf2dfa formula tree as an smc formula, by ltlf2dfa's documented n-ary meanings."""
    kind = type(node).__name__
    if kind == "LTLfAtomic":
        return fm.prop(node.s)
    if kind in ("LTLfTrue", "LTLfFalse"):
        return fm.TRUE if kind == "LTLfTrue" else fm.FALSE
    if kind == "LTLfLast":
        return fm.WeakNext(fm.FALSE)
    unary = {"LTLfNot": fm.Not, "LTLfNext": fm.Next, "LTLfWeakNext": fm.WeakNext, "LTLfEventually": fm.Eventually,
             "LTLfAlways": fm.Always}
    if kind in unary:
        return unary[kind](from_ltlf2dfa(node.f))
    parts = [from_ltlf2dfa(x) for x in node.formulas]
    if kind == "LTLfAnd":
        return fm.And(*parts)
    if kind == "LTLfOr":
        return fm.Or(*parts)
    if kind == "LTLfImplies":  # folds to the left
        result = parts[0]
        for part in parts[1:]:
            result = fm.Implies(result, part)
        return result
    if kind == "LTLfEquivalence":  # all equal
        return fm.Equiv(*parts) if len(parts) == 2 else fm.Or(fm.And(*parts), fm.And(*map(fm.Not, parts)))
    folds = {"LTLfUntil": fm.Until, "LTLfRelease": fm.Release}  # fold to the right
    result = parts[-1]
    for part in reversed(parts[:-1]):
        result = folds[kind](part, result)
    return result


def spot_text(f: Formula) -> str:
    """``f`` in Spot's syntax, fully parenthesised: ``WX`` as Spot's (weak) ``X``, ``X`` as ``X[!]``.

    Spot normalises what it parses (it sorts and flattens ``&`` and ``|``,
    applies trivial identities), so ``spot.formula(spot_text(f))`` equals
    Spot's own parse of a text exactly when the two have the same tree.
    """
    done: dict[Formula, str] = {}
    stack: list[tuple[Formula, bool]] = [(f, False)]
    while stack:  # iterative: formulas may be deep
        node, ready = stack.pop()
        if node in done:
            continue
        if node.args and not ready:
            stack.append((node, True))
            stack.extend((a, False) for a in node.args)
            continue
        done[node] = _spot_node(node, [done[a] for a in node.args])
    return done[f]


_SPOT_PREFIX = {"!": "!", "X": "X[!]", "WX": "X", "F": "F", "G": "G"}


def _spot_node(node: Formula, parts: list[str]) -> str:
    if node.op == "ap":
        return '"' + node.name.replace("\\", "\\\\").replace('"', '\\"') + '"'  # type: ignore[union-attr]
    if node.op in ("true", "false"):
        return "1" if node.op == "true" else "0"
    if len(parts) == 1:
        return f"{_SPOT_PREFIX[node.op]}({parts[0]})"
    return "(" + f" {node.op} ".join(f"({p})" for p in parts) + ")"


def strong_next(f: Formula) -> Formula:
    """``f`` with every weak next made strong: Spot's reading as if its X were smc's."""
    memo: dict[Formula, Formula] = {}

    def go(node: Formula) -> Formula:
        done = memo.get(node)
        if done is None:
            args = tuple(go(a) for a in node.args)
            op = "X" if node.op == "WX" else node.op
            done = memo[node] = node if (op, args) == (node.op, node.args) else fm.Formula(op, args, node.name)
        return done

    return go(f)


def _minimal_dfa(f: Formula, names: tuple[str, ...]):
    # Tautologies first, so both automata have the same propositions in the
    # same order (their canonical numbering depends on it); formula dropped.
    alphabet = [fm.Or(fm.prop(n), fm.Not(fm.prop(n))) for n in names]
    return translate(fm.And(*alphabet, f)).with_formula(None)


def same_meaning(f: Formula, g: Formula) -> bool:
    """``f`` and ``g`` accept the same non-empty traces (equal minimal DFAs over the same alphabet)."""
    if f is g:
        return True
    names = tuple(sorted(set(fm.propositions(f)) | set(fm.propositions(g))))
    return _minimal_dfa(f, names) == _minimal_dfa(g, names)
