"""Boolean composition of world value functions (docs/THEORY.md section 7, thesis chapter 6).

Arrays have the goal axis second to last and the action axis last
(``(..., G, A + 1)``): whole bundles ``(S, K, G, A + 1)`` and single states
``(G, A + 1)`` compose alike.

Two paths compute the value ``Q_e`` of a skill expression ``e`` over
propositions ``p`` and constraint primitives ``@p``:

* the **general path** (:func:`compose`) builds each primitive's WVF from the
  two tables (``Q_p(g) = Q_MAX(g)`` if ``p`` is in goal ``g`` else
  ``Q_MIN(g)``) and combines them with the operators: ``max`` for ``|``,
  ``min`` for ``&``, and for ``!`` either the Boolean negation (default:
  ``Q_SUP`` where ``Q_a`` is closer to ``Q_INF``, else ``Q_INF``) or De
  Morgan's ``Q_SUP + Q_INF - Q_a``, with ``Q_SUP = Q_MAX`` and ``Q_INF = Q_MIN``.
  This is what holds for approximate WVFs (function approximation, or tables
  learned only part way).
* the **fast path** (:func:`compose_fast`) evaluates ``e`` once per goal and
  selects ``Q_MAX`` where ``e`` is true of the goal, ``Q_MIN`` elsewhere. For
  exact WVFs (``Q_MAX >= Q_MIN`` everywhere, which optimal values satisfy)
  it equals the general path; the property test checks that.

A composed skill acts greedily on ``max_g Q_e(..., g, a)`` over the env
actions only (:func:`greedy_actions`): the terminate action is disabled when
executing skill machines, and ties go to the lowest action index.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from smc.errors import InputError
from smc.logic.boolexpr import BoolExpr
from smc.skills.goals import Goal

__all__ = [
    "NEGATIONS",
    "compose",
    "compose_fast",
    "conjunction",
    "disjunction",
    "goal_mask",
    "greedy_actions",
    "negation",
    "primitive_values",
    "skill_values",
]

#: The two negation operators of the general path.
NEGATIONS = ("boolean", "de-morgan")


def goal_mask(expression: BoolExpr, goals: Sequence[Goal]) -> np.ndarray:
    """Which goals ``expression`` is true of: a bool array of shape ``(G,)``."""
    return np.fromiter((goal.satisfies(expression) for goal in goals), dtype=bool, count=len(goals))


def primitive_values(
    variable: BoolExpr,
    q_max: np.ndarray,
    q_min: np.ndarray,
    goals: Sequence[Goal],
    masks: dict[BoolExpr, np.ndarray] | None = None,
) -> np.ndarray:
    """The WVF of one primitive (a proposition or ``@constraint``): ``Q_MAX`` where it is in the goal.

    ``masks`` caches each primitive's goal mask across calls (the goals do
    not change from one step of an episode to the next).
    """
    if variable.op != "var":
        raise InputError(f"not a primitive: {variable}")
    cached = None if masks is None else masks.get(variable)
    mask = cached if cached is not None else goal_mask(variable, goals)
    if masks is not None and cached is None:
        masks[variable] = mask
    return np.where(mask[:, None], q_max, q_min)


def disjunction(*values: np.ndarray) -> np.ndarray:
    """``Q_(a | b | ...)``: the elementwise maximum."""
    return np.maximum.reduce(values) if len(values) > 1 else values[0]


def conjunction(*values: np.ndarray) -> np.ndarray:
    """``Q_(a & b & ...)``: the elementwise minimum."""
    return np.minimum.reduce(values) if len(values) > 1 else values[0]


def negation(value: np.ndarray, q_sup: np.ndarray, q_inf: np.ndarray, kind: str = "boolean") -> np.ndarray:
    """``Q_!a`` by the Boolean negation (nearest bound, flipped) or De Morgan's ``Q_SUP + Q_INF - Q_a``."""
    if kind == "de-morgan":
        return (q_sup + q_inf) - value
    if kind == "boolean":
        return np.where(value - q_inf <= q_sup - value, q_sup, q_inf)
    raise InputError(f"unknown negation {kind!r}; expected one of {', '.join(NEGATIONS)}")


def compose(
    expression: BoolExpr,
    q_max: np.ndarray,
    q_min: np.ndarray,
    goals: Sequence[Goal],
    *,
    negation_kind: str = "boolean",
    masks: dict[BoolExpr, np.ndarray] | None = None,
) -> np.ndarray:
    """``Q_e`` by the general operators, in float64 (so De Morgan's sums are exact).

    Args:
        expression: the skill expression (any shape; NNF is not required).
        q_max: ``Q_MAX`` (= ``Q_SUP``), goal axis second to last.
        q_min: ``Q_MIN`` (= ``Q_INF``), same shape.
        goals: the goal list of the goal axis.
        negation_kind: ``"boolean"`` or ``"de-morgan"``.
        masks: a cache of the primitives' goal masks, kept by callers that
            compose at every step (see :func:`primitive_values`).
    """
    if negation_kind not in NEGATIONS:
        raise InputError(f"unknown negation {negation_kind!r}; expected one of {', '.join(NEGATIONS)}")
    q_sup = np.asarray(q_max, dtype=np.float64)
    q_inf = np.asarray(q_min, dtype=np.float64)
    memo: dict[BoolExpr, np.ndarray] = {}

    def value(node: BoolExpr) -> np.ndarray:
        if node in memo:
            return memo[node]
        op = node.op
        if op == "var":
            result = primitive_values(node, q_sup, q_inf, goals, masks)
        elif op == "true":
            result = q_sup
        elif op == "false":
            result = q_inf
        elif op == "!":
            result = negation(value(node.args[0]), q_sup, q_inf, negation_kind)
        elif op == "&":
            result = conjunction(*(value(a) for a in node.args))
        elif op == "|":
            result = disjunction(*(value(a) for a in node.args))
        else:  # pragma: no cover - BoolExpr has no other operators
            raise InputError(f"unknown operator {op!r} in {expression}")
        memo[node] = result
        return result

    return value(expression)


def compose_fast(expression: BoolExpr, q_max: np.ndarray, q_min: np.ndarray, goals: Sequence[Goal]) -> np.ndarray:
    """``Q_e`` for exact WVFs: ``Q_MAX`` on the goals ``e`` is true of, ``Q_MIN`` elsewhere."""
    return np.where(goal_mask(expression, goals)[:, None], q_max, q_min)


def skill_values(composed: np.ndarray, n_actions: int | None = None) -> np.ndarray:
    """``max_g Q_e(..., g, a)``: the composed skill's action values, ``(..., A')``.

    ``n_actions`` keeps only the first ``n_actions`` columns (the env actions).
    """
    values = composed.max(axis=-2)
    return values if n_actions is None else values[..., :n_actions]


def greedy_actions(composed: np.ndarray, n_actions: int) -> np.ndarray:
    """The greedy env action (terminate disabled; ties to the lowest index), shape ``(...)``."""
    return skill_values(composed, n_actions).argmax(axis=-1)
