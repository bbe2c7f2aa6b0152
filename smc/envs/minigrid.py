"""Farama's MiniGrid as smc envs: any registered ``MiniGrid-*`` id, and DoorKey's worked labeller.

MiniGrid knows nothing of smc. :func:`make_minigrid` (what ``--env
MiniGrid-FourRooms-v0`` builds) makes any registered MiniGrid env an smc
env in three steps:

1. **One layout.** Walls and objects are those ``reset(seed=0)`` draws,
   at every reset, so that propositions can name the layout's objects
   (an env that draws a new layout each episode, like FourRooms, is played
   on that one). Where the env draws the agent's start anew each episode,
   so does smc (uniformly over the layout's empty cells and the four
   directions, on the pose-indexed envs below).
2. **A labeller from the layout's objects**: ``goal`` and ``lava`` when
   the agent stands on one; ``key``, ``ball``, ``box`` and ``door`` when it
   faces one; ``carrying_key`` (``_ball``, ``_box``) while it holds one;
   ``open_door`` while a door is open; lava is the suggested constraint
   (entering it ends the episode). Where the layout has objects of one
   kind in several colours, each colour is its own proposition
   (``key_red``, ``carrying_key_red``, ``open_door_blue``); objects of one
   kind and one colour share the kind's name.
3. **Observations.** A layout of walls, floor, goals and lava only (Empty,
   FourRooms, LavaGap, the Crossings, DistShift) on MiniGrid's own
   dynamics has the agent's pose as its whole state, so the observation is
   that pose as one index, ``(y * width + x) * 4 + direction`` (a
   ``Discrete`` space), with the exact tabular model: ``smc train`` then
   learns tables by default, ``--method value-iteration`` and
   ``--all-starts`` apply, and the learner checks itself against the
   optimum. Any other layout (keys, doors, boxes, moving obstacles) keeps
   the image: MiniGrid's own ``FullyObsWrapper`` and ``ImgObsWrapper``
   make the observation the whole grid as an ``H x W x 3`` uint8 image
   (object type, colour, state per cell), which is Markov (the partial
   7 x 7 view is not: it hides whether the key was picked up). Its channels
   hold small codes (object 0-10, colour 0-5, state or the agent's
   direction 0-3), which a network reading 8-bit pixels scales into
   0-0.04; so :class:`SpreadCodes` spreads each channel's codes over 0-255
   (same shape, same information), and ``smc train`` learns networks.

``make_env("doorkey")`` (``smc/DoorKey-5x5-v0``) is the hand-written
example: the image wrappers and its own labeller,
:func:`doorkey_labeller` (``key``, ``door``, ``goal``, ``carrying``,
``open``), on MiniGrid's DoorKey with its layouts drawn anew each episode.
All of it needs the ``minigrid`` package (``pip install 'smc[minigrid]'``).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium
import numpy as np

from smc.envs.model import START_OPTION, LabellingWrapper, TabularModel
from smc.errors import InputError

__all__ = [
    "DOORKEY_LABEL_SETS",
    "DOORKEY_PROPOSITIONS",
    "LAYOUT_SEED",
    "MINIGRID_PREFIX",
    "ObjectNames",
    "OneLayout",
    "PoseIndex",
    "SpreadCodes",
    "doorkey_labeller",
    "is_minigrid_id",
    "make_doorkey",
    "make_minigrid",
    "require_minigrid",
]

#: What MiniGrid's registered ids start with.
MINIGRID_PREFIX = "MiniGrid-"
#: The seed whose layout :func:`make_minigrid` plays at every reset.
LAYOUT_SEED = 0
#: Object kinds named when the agent stands on one, faces one, holds one, or one is open.
_UNDERFOOT = ("goal", "lava")
_FACED = ("key", "ball", "box", "door")
_HELD = ("key", "ball", "box")
#: Cells a layout may hold for the agent's pose to be its whole state.
_POSE_CELLS = frozenset({"wall", "floor", "goal", "lava"})
#: How many resets :func:`make_minigrid` draws to see whether the env draws the agent's start.
_PROBES = 4

#: The DoorKey labeller's propositions, in order.
DOORKEY_PROPOSITIONS: tuple[str, ...] = ("key", "door", "goal", "carrying", "open")


def _consistent(labels: frozenset[str]) -> bool:
    """DoorKey's facts: the agent faces one cell, and it cannot face the key it holds.

    The goal does not imply ``open``: an agent through the door can turn
    and close it behind itself before stepping onto the goal (exploration
    was seen to do it).
    """
    return not ({"key", "door"} <= labels or {"key", "carrying"} <= labels)


#: Every label set the DoorKey labeller can return (a superset of those an
#: episode meets: planning over a few impossible letters only costs caution).
DOORKEY_LABEL_SETS: frozenset[frozenset[str]] = frozenset(
    labels
    for mask in range(1 << len(DOORKEY_PROPOSITIONS))
    if _consistent(labels := frozenset(p for i, p in enumerate(DOORKEY_PROPOSITIONS) if mask >> i & 1))
)


class SpreadCodes(gymnasium.ObservationWrapper):
    """MiniGrid's ``H x W x 3`` code image with each channel's codes spread over 0-255.

    The codes (object type up to 10, colour up to 5, door state or agent
    direction up to 3) read as pixels would use 4% of the input range of a
    network that scales 8-bit images by 1/255, so two states would differ
    by a few hundredths at its input. Multiplying each channel by
    ``255 // its largest code`` keeps the dtype, the shape and every
    distinction.
    """

    #: Per-channel factors: 255 // the largest object, colour and state code.
    FACTORS = np.array([25, 51, 85], dtype=np.uint8)

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        self.observation_space = env.observation_space

    def observation(self, observation: Any) -> Any:
        return np.asarray(observation, dtype=np.uint8) * self.FACTORS


def _minigrid_state(env: gymnasium.Env) -> Any:
    return env.unwrapped


def doorkey_labeller(obs: Any, info: dict[str, Any], *, env: gymnasium.Env | None = None) -> Iterable[str]:
    """The DoorKey propositions true now (see the module docstring).

    MiniGrid's observation image does not say what the agent faces, so the
    labeller reads the env itself; :func:`make_doorkey` binds it.
    """
    if env is None:
        raise InputError("the DoorKey labeller reads the env's state; build the env with smc.envs.minigrid.make_doorkey")
    grid_env = _minigrid_state(env)
    labels = set()
    front = grid_env.grid.get(*grid_env.front_pos)
    here = grid_env.grid.get(*grid_env.agent_pos)
    if front is not None and front.type == "key":
        labels.add("key")
    if front is not None and front.type == "door":
        labels.add("door")
    if here is not None and here.type == "goal":
        labels.add("goal")
    if grid_env.carrying is not None and grid_env.carrying.type == "key":
        labels.add("carrying")
    for cell in grid_env.grid.grid:
        if cell is not None and cell.type == "door" and cell.is_open:
            labels.add("open")
    return labels


def require_minigrid() -> None:
    """Import ``minigrid``, which registers its ``MiniGrid-*`` ids with Gymnasium.

    Raises:
        InputError: the package is not installed.
    """
    try:
        import minigrid  # noqa: F401 - registers the MiniGrid envs
    except ImportError:
        raise InputError("MiniGrid envs need the minigrid package", hint="pip install 'smc[minigrid]'") from None


def is_minigrid_id(env_id: str) -> bool:
    """Whether ``env_id`` names one of MiniGrid's envs (``MiniGrid-Empty-8x8-v0``)."""
    return env_id.startswith(MINIGRID_PREFIX)


def make_doorkey(size: int = 5, **kwargs: Any) -> gymnasium.Env:
    """MiniGrid's ``DoorKey-SIZExSIZE`` with full image observations and the DoorKey labeller.

    Raises:
        InputError: the ``minigrid`` package is not installed.
    """
    require_minigrid()
    from minigrid.wrappers import FullyObsWrapper, ImgObsWrapper

    from smc.envs.labelled import Labelled

    base = gymnasium.make(f"MiniGrid-DoorKey-{size}x{size}-v0", **kwargs)
    image = SpreadCodes(ImgObsWrapper(FullyObsWrapper(base)))

    def label(obs: Any, info: dict[str, Any]) -> Iterable[str]:
        return doorkey_labeller(obs, info, env=base)

    label.possible_labels = DOORKEY_LABEL_SETS  # type: ignore[attr-defined]
    label.__qualname__ = "doorkey_labeller"
    label.__module__ = __name__
    return Labelled(image, label, DOORKEY_PROPOSITIONS)


#: A pose: column, row and direction (MiniGrid's 0 east, 1 south, 2 west, 3 north).
Pose = tuple[int, int, int]


@dataclass(frozen=True)
class ObjectNames:
    """What a layout's objects are called, as propositions (see the module docstring).

    Attributes:
        names: ``(kind, colour) -> name`` for every object kind the
            labeller reads: the kind alone where the layout has it in one
            colour, else ``kind_colour``.
    """

    names: Mapping[tuple[str, str], str]

    @classmethod
    def of_layout(cls, grid: Any) -> ObjectNames:
        """The names of the objects on a MiniGrid ``Grid``."""
        colours: dict[str, set[str]] = {}
        for cell in grid.grid:
            if cell is not None and cell.type in (*_UNDERFOOT, *_FACED):
                colours.setdefault(cell.type, set()).add(cell.color)
        return cls({
            (kind, colour): kind if len(shades) == 1 else f"{kind}_{colour}"
            for kind, shades in sorted(colours.items()) for colour in sorted(shades)
        })

    def _named(self, kinds: Sequence[str], prefix: str = "") -> tuple[str, ...]:
        return tuple(prefix + name for (kind, _), name in self.names.items() if kind in kinds)

    def name(self, cell: Any) -> str | None:
        """The name of the object ``cell`` (None: empty, a wall, or an object the layout did not have)."""
        return None if cell is None else self.names.get((cell.type, cell.color))

    @property
    def propositions(self) -> tuple[str, ...]:
        """Underfoot and faced objects, then those held, then open doors."""
        return (*self._named((*_UNDERFOOT, *_FACED)), *self._named(_HELD, "carrying_"), *self._named(("door",), "open_"))

    def possible_labels(self) -> frozenset[frozenset[str]]:
        """A superset of the label sets :meth:`labels` returns.

        At most one object underfoot, one faced and one held, with any set
        of doors open (planning over a few impossible letters only costs
        caution).
        """
        underfoot, faced = self._named(_UNDERFOOT), self._named(_FACED)
        held, doors = self._named(_HELD, "carrying_"), self._named(("door",), "open_")
        open_sets = [frozenset(c) for n in range(len(doors) + 1) for c in itertools.combinations(doors, n)]
        return frozenset(
            frozenset(name for name in (here, front, holding) if name is not None) | opened
            for here in (None, *underfoot) for front in (None, *faced) for holding in (None, *held) for opened in open_sets
        )

    def labels(self, grid_env: Any) -> frozenset[str]:
        """The propositions true in a MiniGrid env's current state."""
        here = grid_env.grid.get(*grid_env.agent_pos)
        front = grid_env.grid.get(*grid_env.front_pos)
        labels = {
            self.name(here) if here is not None and here.type in _UNDERFOOT else None,
            self.name(front) if front is not None and front.type in _FACED else None,
        }
        held = self.name(grid_env.carrying)
        if held is not None:
            labels.add("carrying_" + held)
        for cell in grid_env.grid.grid:
            if cell is not None and cell.type == "door" and cell.is_open and (door := self.name(cell)) is not None:
                labels.add("open_" + door)
        labels.discard(None)
        return frozenset(labels)  # type: ignore[arg-type]


def _pose_of(grid_env: Any) -> Pose:
    x, y = grid_env.agent_pos
    return int(x), int(y), int(grid_env.agent_dir)


class OneLayout(gymnasium.Wrapper):
    """A MiniGrid env reset to the layout of ``reset(seed=LAYOUT_SEED)`` every time.

    Args:
        env: the MiniGrid env.
        starts: where each reset puts the agent, drawn uniformly with the
            wrapper's own generator (seeded by ``reset(seed=...)``); None:
            where the layout's own reset puts it.
    """

    def __init__(self, env: gymnasium.Env, starts: Sequence[Pose] | None = None) -> None:
        super().__init__(env)
        self.starts = None if starts is None else tuple(starts)
        self._draws: np.random.Generator | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        if seed is not None or self._draws is None:
            self._draws = np.random.default_rng(seed)
        obs, info = self.env.reset(seed=LAYOUT_SEED)
        if self.starts is not None:
            grid_env = self.env.unwrapped
            x, y, direction = self.starts[int(self._draws.integers(len(self.starts)))]
            grid_env.agent_pos, grid_env.agent_dir = (x, y), direction  # type: ignore[attr-defined]
            obs = grid_env.gen_obs()  # type: ignore[attr-defined]
        return obs, info


class PoseIndex(LabellingWrapper):
    """A MiniGrid layout of walls, floor, goals and lava, observed as the agent's pose: one index.

    The index of pose ``(x, y, d)`` is ``(y * width + x) * 4 + d``; walls'
    indices are never entered. :meth:`model` is the layout's exact
    deterministic model (MiniGrid's turn and forward rules; the other
    actions change nothing here), with no labels: the labeller adds them.
    ``reset(options={"start_state": s})`` starts in pose index ``s``.
    """

    def __init__(self, env: gymnasium.Env, starts: Sequence[Pose]) -> None:
        super().__init__(env)
        grid_env = env.unwrapped
        self.width, self.height = int(grid_env.width), int(grid_env.height)  # type: ignore[attr-defined]
        self.observation_space = gymnasium.spaces.Discrete(self.n_states)
        self._grid = grid_env.grid  # type: ignore[attr-defined]
        self._starts = tuple(self.index(*pose) for pose in starts)
        self._model: TabularModel | None = None

    def index(self, x: int, y: int, direction: int) -> int:
        """The observation of pose ``(x, y, direction)``."""
        return (y * self.width + x) * 4 + direction

    @property
    def n_states(self) -> int:
        """How many indices there are, walls' included."""
        return self.width * self.height * 4

    def cell(self, index: int) -> Any:
        """What the layout holds where pose ``index`` stands (None: an empty cell)."""
        x, y, _ = self.pose(index)
        return self._grid.get(x, y)

    def pose(self, index: int) -> Pose:
        """The pose an observation shows."""
        cell, direction = divmod(int(index), 4)
        y, x = divmod(cell, self.width)
        return x, y, direction

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        _, info = self.env.reset(seed=seed)
        grid_env = self.env.unwrapped
        start = None if options is None else options.get(START_OPTION)
        if start is not None:
            if start not in self._starts:
                raise InputError(f"start state {start!r} is not one of this layout's start poses")
            x, y, direction = self.pose(start)
            grid_env.agent_pos, grid_env.agent_dir = (x, y), direction  # type: ignore[attr-defined]
        return self.index(*_pose_of(grid_env)), info

    def step(self, action: Any) -> tuple[int, SupportsFloat, bool, bool, dict[str, Any]]:
        _, reward, terminated, truncated, info = self.env.step(action)
        return self.index(*_pose_of(self.env.unwrapped)), reward, terminated, truncated, info

    def model(self) -> TabularModel:
        """The layout's exact model; entering a goal or lava ends the episode, as MiniGrid's step does."""
        if self._model is None:
            from minigrid.core.constants import DIR_TO_VEC

            actions = self.env.unwrapped.actions  # type: ignore[attr-defined]
            n_states, n_actions = self.n_states, int(self.action_space.n)  # type: ignore[attr-defined]
            next_state = np.repeat(np.arange(n_states)[:, None], n_actions, axis=1)
            terminal = np.zeros(n_states, dtype=bool)
            for y, x in itertools.product(range(self.height), range(self.width)):
                cell = self._grid.get(x, y)
                if cell is not None and not cell.can_overlap():
                    continue
                for direction in range(4):
                    state = self.index(x, y, direction)
                    if cell is not None and cell.type in _UNDERFOOT:
                        terminal[state] = True
                        continue
                    next_state[state, actions.left] = self.index(x, y, (direction - 1) % 4)
                    next_state[state, actions.right] = self.index(x, y, (direction + 1) % 4)
                    dx, dy = DIR_TO_VEC[direction]
                    front = self._grid.get(x + dx, y + dy)
                    if front is None or front.can_overlap():
                        next_state[state, actions.forward] = self.index(x + dx, y + dy, direction)
            self._model = TabularModel.deterministic(next_state, (frozenset(),) * n_states, self._starts, (), terminal)
        return self._model


def _draws_starts(base: gymnasium.Env) -> bool:
    """Whether the env puts the agent somewhere new at each reset (seen over a few seeds)."""
    poses = set()
    for seed in range(_PROBES):
        base.reset(seed=seed)
        poses.add(_pose_of(base.unwrapped))
    return len(poses) > 1


def make_minigrid(env_id: str, **kwargs: Any) -> gymnasium.Env:
    """Any registered MiniGrid env as an smc env: one layout, labelled from its objects (see the module docstring).

    Raises:
        InputError: ``minigrid`` is not installed, or the env cannot be made.
    """
    require_minigrid()
    from minigrid.minigrid_env import MiniGridEnv
    from minigrid.wrappers import FullyObsWrapper, ImgObsWrapper

    from smc.envs.labelled import Labelled

    base = gymnasium.make(env_id, **kwargs)
    grid_env = base.unwrapped
    if not isinstance(grid_env, MiniGridEnv):
        base.close()
        raise InputError(f"env {env_id!r} is not a MiniGrid env")
    draws_starts = _draws_starts(base)
    base.reset(seed=LAYOUT_SEED)
    names = ObjectNames.of_layout(grid_env.grid)
    pose_state = type(grid_env).step is MiniGridEnv.step and all(
        cell is None or cell.type in _POSE_CELLS for cell in grid_env.grid.grid
    )
    if not names.names:
        base.close()
        raise InputError(
            f"env {env_id!r} has no object smc can name ({', '.join((*_UNDERFOOT, *_FACED))}); "
            "give a labeller (--labeller module:function)"
        )
    if pose_state:
        starts = (
            [(x, y, d) for y, x in itertools.product(range(grid_env.height), range(grid_env.width))
             if grid_env.grid.get(x, y) is None for d in range(4)]
            if draws_starts else [_pose_of(grid_env)]
        )
        poses = PoseIndex(OneLayout(base, starts if draws_starts else None), starts)
        underfoot = tuple(frozenset(filter(None, [names.name(poses.cell(s))])) for s in range(poses.n_states))

        def pose_labels(obs: Any, info: dict[str, Any]) -> Iterable[str]:
            return underfoot[int(obs)]

        pose_labels.__qualname__ = "pose_labeller"
        pose_labels.__module__ = __name__
        return _suggesting(Labelled(poses, pose_labels, names.propositions), names)
    image = SpreadCodes(ImgObsWrapper(FullyObsWrapper(OneLayout(base))))

    def object_labels(obs: Any, info: dict[str, Any]) -> Iterable[str]:
        return names.labels(grid_env)

    object_labels.possible_labels = names.possible_labels()  # type: ignore[attr-defined]
    object_labels.__qualname__ = "object_labeller"
    object_labels.__module__ = __name__
    return _suggesting(Labelled(image, object_labels, names.propositions), names)


def _suggesting(env: Any, names: ObjectNames) -> Any:
    """``env`` suggesting its lava as constraints: entering lava ends the episode, so tasks avoid it (``G !lava``)."""
    env.suggested_constraints = tuple(name for (kind, _), name in names.names.items() if kind == "lava")
    return env
