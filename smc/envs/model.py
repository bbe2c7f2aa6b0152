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
the start state are never read (docs/THEORY.md section 1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium
import numpy as np

from smc.errors import InputError
from smc.limits import MAX_IMAGE_SIDE, MAX_VIEW_SIDE, check_range

__all__ = [
    "START_OPTION",
    "LabellingWrapper",
    "TabularModel",
    "Successors",
    "ViewGeometry",
    "model_of",
    "possible_labels_of",
    "propositions_of",
    "suggested_constraints_of",
    "reachable_labels",
    "toy_text_model",
    "view_geometry_of",
]


#: ``env.reset(options={START_OPTION: s})`` asks a tabular env to start in state ``s``.
START_OPTION = "start_state"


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


class TabularModel:
    """A finite, fully known environment: what solvers and the compiler read.

    Attributes:
        successors: the sparse transition table (:class:`Successors`): what
            solvers iterate over.
        transitions: float64 array of shape ``(S, A, S)``, ``P(s' | s, a)``;
            every row sums to 1. Built on first use from :attr:`successors`
            when the model was given sparse (OfficeLong's dense table would
            take hundreds of MB; its sparse one takes a few hundred KB).
        labels: for each state ``s``, the propositions true in it.
        start_states: the states ``reset()`` can return, drawn uniformly;
            solvers report values "from every start" over these.
        terminal: bool array of shape ``(S,)``: the episode ends on entering
            ``s`` (FrozenLake's holes and goal); all False for the office.
        propositions: the env's ordered propositions; every label is one.

    Give exactly one of ``transitions`` (dense) or ``successors`` (sparse).
    The arrays are made read-only so a model can be cached and shared.
    """

    __slots__ = ("labels", "start_states", "terminal", "propositions", "_dense", "_sparse", "__dict__")

    def __init__(
        self,
        transitions: np.ndarray | None = None,
        labels: Sequence[frozenset[str]] = (),
        start_states: Sequence[int] = (),
        terminal: np.ndarray | None = None,
        propositions: Sequence[str] = (),
        *,
        successors: Successors | None = None,
    ) -> None:
        if (transitions is None) == (successors is None):
            raise InputError("a model needs exactly one of a dense or a sparse transition table")
        if transitions is not None:
            dense = np.asarray(transitions, dtype=np.float64)
            if dense.ndim != 3 or dense.shape[0] != dense.shape[2]:
                raise InputError(f"model transitions must have shape (S, A, S), got {dense.shape}")
            if np.any(dense < 0) or not np.allclose(dense.sum(axis=2), 1.0):
                raise InputError("model transitions must be probabilities whose rows sum to 1")
            dense.setflags(write=False)
            n_states = dense.shape[0]
        else:
            assert successors is not None
            n_states = successors.states.shape[0]
            if successors.states.ndim != 3 or successors.states.shape != successors.probabilities.shape:
                raise InputError("model successor tables must share a shape (S, A, K)")
            if successors.states.min(initial=0) < 0 or successors.states.max(initial=0) >= n_states:
                raise InputError(f"model successor states must lie in 0..{n_states - 1}")
            if np.any(successors.probabilities < 0) or not np.allclose(successors.probabilities.sum(axis=2), 1.0):
                raise InputError("model transitions must be probabilities whose rows sum to 1")
            for array in (successors.states, successors.probabilities):
                array.setflags(write=False)
            dense = None
        flags = np.zeros(n_states, dtype=bool) if terminal is None else np.asarray(terminal, dtype=bool)
        if flags.shape != (n_states,):
            raise InputError(f"model terminal must have shape ({n_states},), got {flags.shape}")
        if len(labels) != n_states:
            raise InputError(f"model has {n_states} states but {len(labels)} label sets")
        known = frozenset(propositions)
        for state, state_labels in enumerate(labels):
            unknown = frozenset(state_labels) - known
            if unknown:
                raise InputError(
                    f"model state {state} has label {sorted(unknown)[0]!r}, "
                    f"not one of the propositions ({', '.join(propositions)})"
                )
        if not start_states or not all(0 <= s < n_states for s in start_states):
            raise InputError(f"model start states must be a non-empty subset of 0..{n_states - 1}")
        flags.setflags(write=False)
        self._dense = dense
        self._sparse = successors
        self.terminal = flags
        self.labels = tuple(frozenset(ls) for ls in labels)
        self.start_states = tuple(int(s) for s in start_states)
        self.propositions = tuple(propositions)

    def __repr__(self) -> str:
        return f"TabularModel(states={self.n_states}, actions={self.n_actions}, propositions={self.propositions})"

    @property
    def n_states(self) -> int:
        """``S``, the number of states."""
        return self.terminal.shape[0]

    @property
    def n_actions(self) -> int:
        """``A``, the number of actions."""
        table = self._dense if self._dense is not None else self._sparse.states  # type: ignore[union-attr]
        return table.shape[1]

    @property
    def successors(self) -> Successors:
        """The sparse form of :attr:`transitions` (computed once, then kept)."""
        if self._sparse is None:
            self._sparse = _sparse(self._dense)  # type: ignore[arg-type]
        return self._sparse

    @property
    def transitions(self) -> np.ndarray:
        """The dense ``(S, A, S)`` table (computed once from the sparse one, then kept)."""
        if self._dense is None:
            sparse = self._sparse
            assert sparse is not None
            dense = np.zeros((self.n_states, self.n_actions, self.n_states))
            rows, actions = np.indices(sparse.states.shape[:2])
            for k in range(sparse.states.shape[2]):
                np.add.at(dense, (rows, actions, sparse.states[:, :, k]), sparse.probabilities[:, :, k])
            dense.setflags(write=False)
            self._dense = dense
        return self._dense

    def relabelled(self, labels: Sequence[frozenset[str]], propositions: Sequence[str]) -> TabularModel:
        """The same dynamics with other labels (what a labeller wrapper reports)."""
        if self._dense is not None:
            return TabularModel(self._dense, labels, self.start_states, self.terminal, propositions)
        return TabularModel(
            labels=labels, start_states=self.start_states, terminal=self.terminal,
            propositions=propositions, successors=self.successors,
        )

    @classmethod
    def deterministic(
        cls,
        next_state: np.ndarray,
        labels: Sequence[frozenset[str]],
        start_states: Sequence[int],
        propositions: Sequence[str],
        terminal: np.ndarray | None = None,
    ) -> TabularModel:
        """Build a model from a next-state table of shape ``(S, A)``, without a dense table."""
        n_states, n_actions = next_state.shape
        successors = Successors(
            states=np.asarray(next_state, dtype=np.int64)[:, :, None].copy(),
            probabilities=np.ones((n_states, n_actions, 1)),
        )
        return cls(
            labels=labels,
            start_states=start_states,
            terminal=terminal,
            propositions=propositions,
            successors=successors,
        )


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


class LabellingWrapper(gymnasium.Wrapper):
    """A wrapper that answers smc's questions for the env it wraps.

    :func:`model_of`, :func:`possible_labels_of` and :func:`propositions_of`
    ask only wrappers of this class (:class:`~smc.envs.labelled.Labelled` is
    one) and the unwrapped env: other wrappers, third-party ones included,
    may use the names ``model``, ``possible_labels`` or ``propositions`` for
    unrelated things. A base class rather than a name check keeps this module
    free of any wrapper it does not need to know.
    """


def _layers(env: gymnasium.Env) -> list[gymnasium.Env]:
    """The wrapper chain from the outside in, ending with ``env.unwrapped``."""
    layers = [env]
    while isinstance(layers[-1], gymnasium.Wrapper):
        layers.append(layers[-1].env)
    return layers


def _first_offering(env: gymnasium.Env, method: str):
    """Call ``method`` on the outermost smc layer that has it, or return None.

    Only :class:`LabellingWrapper` layers and the unwrapped env are asked.
    """
    for layer in _layers(env):
        if isinstance(layer, LabellingWrapper) or layer is env.unwrapped:
            offered = getattr(layer, method, None)
            if callable(offered):
                return offered()
    return None


@dataclass(frozen=True)
class ViewGeometry:
    """How an egocentric grid image lays out board cells, and where each action moves the agent.

    An env whose observation is a picture of a grid centred on the agent can
    declare this (``view_geometry()``), and deep learners then use it to
    read the picture cell by cell and to plan on it (a value-iteration
    network, :mod:`smc.skills.networks`): the agent is always at view cell
    ``centre``, action ``a`` moves it to ``centre + moves[a]`` unless that
    cell is a wall (then it stays), and the view's cells are ``pixels``
    pixels square. With ``wrap`` the view is a cyclic shift of the board
    (what leaves one edge comes back on the opposite one, so neighbours
    are taken modulo the view's size); otherwise nothing lies beyond its
    edges. Declaring it also promises that the env never ends an episode
    itself (only a time limit truncates it), so never terminating is worth
    0 and every world value is at least 0.

    Attributes:
        cells: the view's ``(rows, columns)`` of cells.
        pixels: pixels per cell side (the image is ``rows * pixels`` high).
        centre: the agent's view cell ``(row, column)``.
        moves: each action's ``(row step, column step)``, in action order.
        wrap: the view wraps around (a cyclic shift of the board).
    """

    cells: tuple[int, int]
    pixels: int
    centre: tuple[int, int]
    moves: tuple[tuple[int, int], ...]
    wrap: bool

    def __post_init__(self) -> None:
        rows, columns = self.cells
        for side in self.cells:
            check_range("a view's cells", side, 1, MAX_VIEW_SIDE)
        check_range("a view's pixels per cell", self.pixels, 1, MAX_IMAGE_SIDE)
        if not (0 <= self.centre[0] < rows and 0 <= self.centre[1] < columns):
            raise InputError(f"the agent's view cell {self.centre} is outside a {rows} x {columns} view")
        if not self.moves or any(abs(dr) + abs(dc) != 1 for dr, dc in self.moves):
            raise InputError(f"every action must move one cell north, east, south or west, got {self.moves}")


def view_geometry_of(env: gymnasium.Env) -> ViewGeometry | None:
    """The env's :class:`ViewGeometry` (``view_geometry()``), looking through wrappers; None if it declares none."""
    geometry = _first_offering(env, "view_geometry")
    return geometry if isinstance(geometry, ViewGeometry) else None


def model_of(env: gymnasium.Env) -> TabularModel | None:
    """The env's :class:`TabularModel`, looking through wrappers; None if it has none."""
    model = _first_offering(env, "model")
    return model if isinstance(model, TabularModel) else None


def possible_labels_of(env: gymnasium.Env) -> frozenset[frozenset[str]] | None:
    """Every label set the env can show after a step, or None if it cannot say."""
    return _first_offering(env, "possible_labels")


def propositions_of(env: gymnasium.Env) -> tuple[str, ...] | None:
    """The env's ordered propositions (from a labelling wrapper or the env itself)."""
    for layer in _layers(env):
        if isinstance(layer, LabellingWrapper) or layer is env.unwrapped:
            propositions = getattr(layer, "propositions", None)
            if propositions is not None:
                return tuple(propositions)
    return None


def suggested_constraints_of(env: gymnasium.Env) -> tuple[str, ...]:
    """The propositions the env suggests as constraints (office: ``decoration``; MiniGrid: ``lava``).

    Asked of the labelling wrappers, then the env itself, as :func:`propositions_of` is.
    """
    for layer in _layers(env):
        if isinstance(layer, LabellingWrapper) or layer is env.unwrapped:
            suggested = getattr(layer, "suggested_constraints", None)
            if suggested is not None:
                return tuple(suggested)
    return ()
