"""The tabular model an environment may expose, and how to find it through wrappers.

Solvers, the compiler's alphabet option and tests need more than the Gymnasium
API gives: the whole transition table, the labels of every state and the states
an episode may start in. A discrete environment offers them as a
:class:`TabularModel` from ``env.unwrapped.model()``; the
:class:`~smc.envs.labelled.Labelled` wrapper offers one for toy-text envs such
as ``FrozenLake-v1``. :func:`model_of` and :func:`possible_labels_of` find
whichever applies, so callers never walk wrapper chains themselves.

Convention: the observation of a tabular env *is* the model state index, and a
reward machine reads the labels of the state each step *enters*; the labels of
the start state are never read (THEORY.md section 1).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium
import numpy as np

from smc.errors import InputError

__all__ = [
    "TabularModel",
    "Successors",
    "model_of",
    "possible_labels_of",
    "propositions_of",
    "suggested_constraints_of",
    "reachable_labels",
    "toy_text_model",
]


@dataclass(frozen=True)
class Successors:
    """The non-zero entries of a transition table, padded to a common width.

    ``states[s, a, k]`` is the ``k``-th possible next state of action ``a`` in
    ``s`` and ``probabilities[s, a, k]`` its probability (0 for padding, whose
    state is ``s`` itself). Solvers iterate over this instead of the dense
    ``(S, A, S)`` table: office-sized models have one successor per action.
    """

    states: np.ndarray
    probabilities: np.ndarray

    @property
    def deterministic(self) -> bool:
        """True when every action has exactly one possible next state."""
        return self.states.shape[2] == 1


@dataclass(frozen=True, eq=False)
class TabularModel:
    """A finite, fully known environment: what solvers and the compiler read.

    Attributes:
        transitions: float64 array of shape ``(S, A, S)``, ``P(s' | s, a)``;
            every row sums to 1.
        labels: for each state ``s``, the propositions true in it.
        start_states: the states ``reset()`` can return, drawn uniformly;
            solvers report values "from every start" over these.
        terminal: bool array of shape ``(S,)``: the episode ends on entering
            ``s`` (FrozenLake's holes and goal); all False for the office.
        propositions: the env's ordered propositions; every label is one.

    The arrays are made read-only so a model can be cached and shared.
    """

    transitions: np.ndarray
    labels: tuple[frozenset[str], ...]
    start_states: tuple[int, ...]
    terminal: np.ndarray
    propositions: tuple[str, ...]

    def __post_init__(self) -> None:
        transitions = np.asarray(self.transitions, dtype=np.float64)
        if transitions.ndim != 3 or transitions.shape[0] != transitions.shape[2]:
            raise InputError(f"model transitions must have shape (S, A, S), got {transitions.shape}")
        n_states = transitions.shape[0]
        if np.any(transitions < 0) or not np.allclose(transitions.sum(axis=2), 1.0):
            raise InputError("model transitions must be probabilities whose rows sum to 1")
        terminal = np.asarray(self.terminal, dtype=bool)
        if terminal.shape != (n_states,):
            raise InputError(f"model terminal must have shape ({n_states},), got {terminal.shape}")
        if len(self.labels) != n_states:
            raise InputError(f"model has {n_states} states but {len(self.labels)} label sets")
        known = frozenset(self.propositions)
        for state, labels in enumerate(self.labels):
            unknown = labels - known
            if unknown:
                raise InputError(
                    f"model state {state} has label {sorted(unknown)[0]!r}, "
                    f"not one of the propositions ({', '.join(self.propositions)})"
                )
        if not self.start_states or not all(0 <= s < n_states for s in self.start_states):
            raise InputError(f"model start states must be a non-empty subset of 0..{n_states - 1}")
        transitions.setflags(write=False)
        terminal.setflags(write=False)
        object.__setattr__(self, "transitions", transitions)
        object.__setattr__(self, "terminal", terminal)
        object.__setattr__(self, "labels", tuple(frozenset(ls) for ls in self.labels))
        object.__setattr__(self, "start_states", tuple(int(s) for s in self.start_states))
        object.__setattr__(self, "propositions", tuple(self.propositions))

    @property
    def n_states(self) -> int:
        """``S``, the number of states."""
        return self.transitions.shape[0]

    @property
    def n_actions(self) -> int:
        """``A``, the number of actions."""
        return self.transitions.shape[1]

    @functools.cached_property
    def successors(self) -> Successors:
        """The sparse form of :attr:`transitions` (computed once, then cached)."""
        return _sparse(self.transitions)

    @classmethod
    def deterministic(
        cls,
        next_state: np.ndarray,
        labels: Sequence[frozenset[str]],
        start_states: Sequence[int],
        propositions: Sequence[str],
        terminal: np.ndarray | None = None,
    ) -> TabularModel:
        """Build a model from a next-state table of shape ``(S, A)``."""
        n_states, n_actions = next_state.shape
        transitions = np.zeros((n_states, n_actions, n_states))
        rows, actions = np.indices(next_state.shape)
        transitions[rows, actions, next_state] = 1.0
        model = cls(
            transitions=transitions,
            labels=tuple(labels),
            start_states=tuple(start_states),
            terminal=np.zeros(n_states, dtype=bool) if terminal is None else terminal,
            propositions=tuple(propositions),
        )
        # The sparse form is known already: seed the cached property rather
        # than scan the dense table again.
        model.__dict__["successors"] = Successors(
            states=next_state[:, :, None].astype(np.int64), probabilities=np.ones((n_states, n_actions, 1))
        )
        return model


def _sparse(transitions: np.ndarray) -> Successors:
    """Collect each row's non-zero entries in one linear pass (no sorting)."""
    n_states, n_actions, _ = transitions.shape
    rows, actions, targets = np.nonzero(transitions)
    flat_row = rows * n_actions + actions
    counts = np.bincount(flat_row, minlength=n_states * n_actions)
    width = int(counts.max())
    first = np.concatenate(([0], np.cumsum(counts)[:-1]))
    slot = np.arange(len(flat_row)) - first[flat_row]
    states = np.repeat(np.arange(n_states), n_actions * width).reshape(n_states, n_actions, width)
    probabilities = np.zeros((n_states, n_actions, width))
    states[rows, actions, slot] = targets
    probabilities[rows, actions, slot] = transitions[rows, actions, targets]
    return Successors(states=states, probabilities=probabilities)


def reachable_labels(
    successors: Successors, start_states: Sequence[int], labels: Sequence[frozenset[str]]
) -> frozenset[frozenset[str]]:
    """Every label set of a state reachable in one or more steps from a start state.

    Only entered states count because only their labels reach a reward
    machine; this is the alphabet a task over the env can actually see.
    Terminal states are entered but never left, which the model's own
    self-loops already express.
    """
    n_states = successors.states.shape[0]
    possible = successors.probabilities > 0
    seen = np.zeros(n_states, dtype=bool)
    frontier = np.zeros(n_states, dtype=bool)
    frontier[list(start_states)] = True
    while frontier.any():
        entered = np.zeros(n_states, dtype=bool)
        entered[successors.states[frontier][possible[frontier]]] = True
        frontier = entered & ~seen
        seen |= entered
    return frozenset(labels[int(s)] for s in np.flatnonzero(seen))


def toy_text_model(env: gymnasium.Env) -> TabularModel | None:
    """The model of a Gymnasium toy-text env (``P`` table), without labels.

    FrozenLake, CliffWalking and Taxi store ``P[s][a] = [(p, s', r, done), ...]``
    and ``initial_state_distrib``; anything else gives ``None``. The labels are
    left empty for :class:`~smc.envs.labelled.Labelled` to fill in.
    """
    table = getattr(env, "P", None)
    start = getattr(env, "initial_state_distrib", None)
    if not isinstance(table, dict) or start is None:
        return None
    n_states = len(table)
    n_actions = len(table[0])
    transitions = np.zeros((n_states, n_actions, n_states))
    terminal = np.zeros(n_states, dtype=bool)
    for state, by_action in table.items():
        for action, outcomes in by_action.items():
            for probability, next_state, _reward, done in outcomes:
                transitions[state, action, next_state] += probability
                terminal[next_state] |= bool(done)
    return TabularModel(
        transitions=transitions,
        labels=(frozenset(),) * n_states,
        start_states=tuple(int(s) for s in np.flatnonzero(np.asarray(start) > 0)),
        terminal=terminal,
        propositions=(),
    )


def _layers(env: gymnasium.Env) -> list[gymnasium.Env]:
    """The wrapper chain from the outside in, ending with ``env.unwrapped``."""
    layers = [env]
    while isinstance(layers[-1], gymnasium.Wrapper):
        layers.append(layers[-1].env)
    return layers


def _first_offering(env: gymnasium.Env, method: str):
    """Call ``method`` on the outermost smc layer that has it, or return None.

    Only the :class:`~smc.envs.labelled.Labelled` wrapper and the unwrapped
    env are asked: other wrappers (third-party ones included) may use the same
    names for unrelated things.
    """
    from smc.envs.labelled import Labelled

    for layer in _layers(env):
        if isinstance(layer, Labelled) or layer is env.unwrapped:
            offered = getattr(layer, method, None)
            if callable(offered):
                return offered()
    return None


def model_of(env: gymnasium.Env) -> TabularModel | None:
    """The env's :class:`TabularModel`, looking through wrappers; None if it has none."""
    model = _first_offering(env, "model")
    return model if isinstance(model, TabularModel) else None


def possible_labels_of(env: gymnasium.Env) -> frozenset[frozenset[str]] | None:
    """Every label set the env can show after a step, or None if it cannot say."""
    return _first_offering(env, "possible_labels")


def propositions_of(env: gymnasium.Env) -> tuple[str, ...] | None:
    """The env's ordered propositions (from a Labelled wrapper or the env itself)."""
    from smc.envs.labelled import Labelled

    for layer in _layers(env):
        if isinstance(layer, Labelled) or layer is env.unwrapped:
            propositions = getattr(layer, "propositions", None)
            if propositions is not None:
                return tuple(propositions)
    return None


def suggested_constraints_of(env: gymnasium.Env) -> tuple[str, ...]:
    """The propositions the env suggests as constraints (office: ``decoration``)."""
    return tuple(getattr(env.unwrapped, "suggested_constraints", ()))
