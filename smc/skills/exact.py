"""Exact world value functions by value iteration, for envs with a tabular model.

The optimal ``Q_MAX`` and ``Q_MIN`` of the task primitives (Definition 9.1)
solve a Bellman equation over the product ``(s, c)`` that is the same for
every goal, so one sweep updates all goals at once (numpy over the goal axis):

* terminate in ``(s, c)``: ``R`` if ``g`` is ``(L(s), c)``, else the penalty
  (``R`` = 1 for ``Q_MAX``, 0 for ``Q_MIN``);
* env action ``a``: ``sum_s' P(s'|s,a) * [T(s', c', g) if s' is terminal
  else gamma * max_a' Q(s', c', g, a')]`` with ``c' = c | (L(s') & C)``;
* in a terminal state (the env has ended the episode) every action
  terminates.

Label goals are every label set of the model paired with every violated set
(the same goal space the learner builds from the label sets it sees); state
goals are every state paired with every violated set (``goals="states"``),
``S * K`` of them, which the global planner needs. The result is both a fast
way to make bundles for tabular envs and the oracle the learner is tested
against.
"""

from __future__ import annotations

from collections.abc import Iterable

import gymnasium
import numpy as np

from smc.discount import DEFAULT_GAMMA, check_gamma
from smc.envs.model import TabularModel, model_of
from smc.errors import InputError
from smc.limits import check_table_size
from smc.skills.goals import PENALTY, R_MAX, R_MIN, ConstraintSpace, Goal
from smc.skills.primitives import GOAL_KINDS, Primitives
from smc.skills.protocol import EnvFingerprint, fingerprint_of

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_TOLERANCE",
    "MAX_TABLE_ENTRIES",
    "check_goal_kind",
    "exact_values",
    "value_iteration",
]

#: Sweeps stop when no value moves by more than this (far below float32 resolution).
DEFAULT_TOLERANCE = 1e-10
#: A guard against models that converge too slowly (gamma close to 1).
DEFAULT_MAX_ITERATIONS = 100_000
#: The largest table (``S * K * G * (A + 1)`` entries) state goals may make: 256 MiB of float32.
MAX_TABLE_ENTRIES = 1 << 26


def check_goal_kind(goals: str, n_states: int, n_violated: int, n_actions: int) -> None:
    """Refuse an unknown goal kind, or state goals whose tables would not fit in :data:`MAX_TABLE_ENTRIES`.

    State-goal tables grow with the square of the states: ``S * K`` goals for
    each of the ``S * K`` rows.
    """
    if goals not in GOAL_KINDS:
        raise InputError(f"goals must be one of {', '.join(GOAL_KINDS)}, got {goals!r}")
    entries = n_states * n_violated * n_states * n_violated * (n_actions + 1)
    if goals == "states" and entries > MAX_TABLE_ENTRIES:
        raise InputError(
            f"state goals for {n_states} states and {n_violated} violated sets need {entries * 4 / 2**20:,.0f} MiB "
            f"per table (the limit is {MAX_TABLE_ENTRIES * 4 / 2**20:,.0f} MiB)",
            hint="use label goals (--goals labels); the global planner then is not available",
        )


def _label_sets(model: TabularModel) -> list[frozenset[str]]:
    return sorted(set(model.labels), key=sorted)


def exact_values(
    model: TabularModel,
    constraints: Iterable[str] = (),
    *,
    gamma: float = DEFAULT_GAMMA,
    tolerance: float = DEFAULT_TOLERANCE,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    goals: str = "labels",
) -> tuple[np.ndarray, np.ndarray, tuple[Goal, ...], int]:
    """Optimal ``(q_max, q_min, goals, sweeps)`` for ``model``, in float64.

    The arrays have the bundle layout ``(S, K, G, A + 1)`` (terminate last)
    and the goals the bundle order; ``goals`` picks label or state goals.

    Raises:
        InputError: a bad gamma, a constraint that is not a proposition, or
            state goals too big (:func:`check_goal_kind`).
    """
    gamma = check_gamma(gamma)
    space = ConstraintSpace(tuple(constraints))
    unknown = [c for c in space.constraints if c not in model.propositions]
    if unknown:
        raise InputError(f"constraint {unknown[0]!r} is not a proposition of the env ({', '.join(model.propositions)})")
    n_states, k = model.n_states, space.size
    check_goal_kind(goals, n_states, k, model.n_actions)
    if goals == "states":
        goal_list = space.state_goals_of(enumerate(model.labels))
        own = np.arange(n_states * k).reshape(n_states, k)
    else:
        label_sets = _label_sets(model)
        check_table_size(n_states, k, len(label_sets) * k, model.n_actions + 1)
        goal_list = space.goals_of(label_sets)
        index = {goal: i for i, goal in enumerate(goal_list)}
        own = np.array([[index[space.goal(model.labels[s], c)] for c in range(k)] for s in range(n_states)])
    hit = own[:, :, None] == np.arange(len(goal_list))  # (S, K, G): terminating in (s, c) reaches g
    bits = space.bits_table(model.labels)

    successors = model.successors
    targets, probabilities = successors.states, successors.probabilities  # (S, A, W)
    next_violated = space.step(np.arange(k), bits[:, None, None, None], bits[targets][..., None])  # (S, A, W, K)
    # One flat index per (s', c') so each sweep is a single gather over rows.
    flat_next = targets[..., None] * k + next_violated  # (S, A, W, K)
    enters_terminal = model.terminal[targets][..., None, None]  # (S, A, W, 1, 1)
    any_terminal = bool(model.terminal.any())
    weights = probabilities[..., None, None]
    deterministic = successors.deterministic

    results = []
    sweeps = 0
    for reward in (R_MAX, R_MIN):
        terminate = np.where(hit, reward, PENALTY)  # (S, K, G)
        ends_there = terminate.reshape(n_states * k, -1)[flat_next]  # (S, A, W, K, G)
        value = np.maximum(terminate, 0.0)
        for sweep in range(1, max_iterations + 1):  # noqa: B007 - the count is read after the loop
            backup = gamma * value.reshape(n_states * k, -1)[flat_next]
            if any_terminal:
                backup = np.where(enters_terminal, ends_there, backup)
            moves = backup[:, :, 0] if deterministic else (weights * backup).sum(axis=2)  # (S, A, K, G)
            moves = np.moveaxis(moves, 1, -1)  # (S, K, G, A)
            moves[model.terminal] = terminate[model.terminal][..., None]
            new_value = np.maximum(moves.max(axis=-1), terminate)
            delta = float(np.max(np.abs(new_value - value))) if new_value.size else 0.0
            value = new_value
            if delta <= tolerance:
                break
        else:
            raise InputError(f"value iteration did not converge in {max_iterations} sweeps (gamma {gamma})")
        sweeps = max(sweeps, sweep)
        results.append(np.concatenate([moves, terminate[..., None]], axis=-1))
    return results[0], results[1], goal_list, sweeps


def value_iteration(
    env: gymnasium.Env,
    constraints: Iterable[str] = (),
    *,
    gamma: float = DEFAULT_GAMMA,
    tolerance: float = DEFAULT_TOLERANCE,
    fingerprint: EnvFingerprint | None = None,
    goals: str = "labels",
) -> Primitives:
    """Exact :class:`Primitives` for an env that exposes a tabular model, over label or state ``goals``.

    Raises:
        InputError: the env has no model (use q-learning), or bad arguments.
    """
    constraints = tuple(constraints)  # read twice below: a generator would be empty the second time
    model = model_of(env)
    if model is None:
        raise InputError(
            f"{type(env.unwrapped).__name__} exposes no tabular model, so value iteration cannot run",
            hint="use --method q-learning",
        )
    q_max, q_min, goal_list, sweeps = exact_values(model, constraints, gamma=gamma, tolerance=tolerance, goals=goals)
    return Primitives(
        q_max=q_max,
        q_min=q_min,
        goals=goal_list,
        constraints=tuple(constraints),
        gamma=gamma,
        env=fingerprint or fingerprint_of(env),
        method="value-iteration",
        steps=0,
        steps_requested=0,
        iterations=sweeps,
        hyperparameters={"gamma": gamma, "tolerance": tolerance},
    )
