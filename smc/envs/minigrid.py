"""Bring your own image env: Farama's MiniGrid with a labeller (DoorKey).

MiniGrid knows nothing of smc. Three standard pieces make it an smc env:

1. MiniGrid's own ``FullyObsWrapper`` and ``ImgObsWrapper``: the observation
   becomes the whole grid as an ``H x W x 3`` uint8 image (object type,
   colour, state per cell), which is Markov (the partial 7 x 7 view is
   not: it hides whether the key was picked up). Its channels hold small
   codes (object 0-10, colour 0-5, state or the agent's direction 0-3),
   which a network reading 8-bit pixels scales into 0-0.04; so
   :class:`SpreadCodes` spreads each channel's codes over 0-255 (same
   shape, same information);
2. a labeller, :func:`doorkey_labeller`, reading the env's state after each
   step: ``key`` (the agent faces the key), ``door`` (it faces the door),
   ``goal`` (it stands on the goal), ``carrying`` (it holds the key) and
   ``open`` (the door is open);
3. :class:`~smc.envs.labelled.Labelled`, which adds ``propositions`` and
   ``info["labels"]``.

``make_env("doorkey")`` (``smc/DoorKey-5x5-v0``) does all three; any other
MiniGrid env takes the same wrappers and its own labeller. It needs the
``minigrid`` package (``pip install 'smc[minigrid]'``).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import gymnasium
import numpy as np

from smc.errors import InputError

__all__ = ["DOORKEY_LABEL_SETS", "DOORKEY_PROPOSITIONS", "SpreadCodes", "doorkey_labeller", "make_doorkey"]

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


def make_doorkey(size: int = 5, **kwargs: Any) -> gymnasium.Env:
    """MiniGrid's ``DoorKey-SIZExSIZE`` with full image observations and the DoorKey labeller.

    Raises:
        InputError: the ``minigrid`` package is not installed.
    """
    try:
        import minigrid  # noqa: F401 - registers the MiniGrid envs
        from minigrid.wrappers import FullyObsWrapper, ImgObsWrapper
    except ImportError:
        raise InputError("MiniGrid envs need the minigrid package", hint="pip install 'smc[minigrid]'") from None
    from smc.envs.labelled import Labelled

    base = gymnasium.make(f"MiniGrid-DoorKey-{size}x{size}-v0", **kwargs)
    image = SpreadCodes(ImgObsWrapper(FullyObsWrapper(base)))

    def label(obs: Any, info: dict[str, Any]) -> Iterable[str]:
        return doorkey_labeller(obs, info, env=base)

    label.possible_labels = DOORKEY_LABEL_SETS  # type: ignore[attr-defined]
    label.__qualname__ = "doorkey_labeller"
    label.__module__ = __name__
    return Labelled(image, label, DOORKEY_PROPOSITIONS)
