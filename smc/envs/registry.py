"""Registration, short names and the one way to build a labelled env.

Every command that takes ``--env`` goes through :func:`make_env`: it accepts a
short name (``office``), any registered Gymnasium id (``smc/Office-v0``,
``FrozenLake-v1``) or ``module:Id`` (Gymnasium imports ``module`` first,
which is how third-party packages register their envs), and returns an env
that speaks the labelling protocol or raises an :class:`InputError` saying
what is missing.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium

from smc.envs.frozenlake import frozenlake_labeller
from smc.envs.labelled import Labelled, Labeller, import_user_module, labeller_name, load_labeller
from smc.envs.minigrid import is_minigrid_id, make_minigrid, require_minigrid
from smc.envs.model import propositions_of, suggested_constraints_of
from smc.errors import InputError

__all__ = [
    "BUILT_IN",
    "SHORT_NAMES",
    "TASK_ENV_ID",
    "BuiltInEnv",
    "describe_envs",
    "make_env",
    "register_envs",
    "resolve_env_id",
    "short_name_of",
]


@dataclass(frozen=True)
class BuiltInEnv:
    """One env smc knows by a short name.

    Attributes:
        name: the short name ``--env`` takes (also the name of its shipped
            bundle, ``smc/bundles/NAME.wvf``).
        env_id: the Gymnasium id.
        entry_point: ``module:Class`` for envs smc registers, or None for an
            env Gymnasium registers itself (FrozenLake).
        max_episode_steps: the time limit smc registers it with.
    """

    name: str
    env_id: str
    entry_point: str | None = None
    max_episode_steps: int | None = None


#: The built-in envs, in the order ``smc envs`` lists them: the one table
#: every list of env names (short names, registrations, shipped bundles) is
#: derived from.
BUILT_IN: tuple[BuiltInEnv, ...] = (
    BuiltInEnv("office", "smc/Office-v0", "smc.envs.office:OfficeEnv", 1000),
    BuiltInEnv("office-long", "smc/OfficeLong-v0", "smc.envs.office:OfficeLongEnv", 1000),
    BuiltInEnv("office-sink", "smc/OfficeSink-v0", "smc.envs.office:OfficeSinkEnv", 1000),
    BuiltInEnv("four-rooms", "smc/FourRooms-v0", "smc.envs.four_rooms:FourRoomsEnv", 500),
    BuiltInEnv("frozen-lake", "FrozenLake-v1"),
    BuiltInEnv("moving-targets", "smc/MovingTargets-v0", "smc.envs.moving_targets:MovingTargetsEnv", 50),
    BuiltInEnv("doorkey", "smc/DoorKey-5x5-v0", "smc.envs.minigrid:make_doorkey", 250),
    BuiltInEnv("safety-gym", "smc/SafetyGym-v1", "smc.envs.safety_gym:SafetyGymEnv", 500),
)

#: Short name -> Gymnasium id, for ``--env``.
SHORT_NAMES: dict[str, str] = {env.name: env.env_id for env in BUILT_IN}

#: The id of a task as an env, ``gymnasium.make(TASK_ENV_ID, env="office", task="F coffee")``
#: (:func:`smc.runtime.taskenv.task_env`'s arguments; no short name, no bundle of its own).
TASK_ENV_ID = "smc/Task-v0"



def _is_frozen_lake(env: gymnasium.Env) -> bool:
    """Whether ``env`` is Gymnasium's FrozenLake, whatever its id and map (``FrozenLake8x8-v1``, ``desc=...``)."""
    from gymnasium.envs.toy_text.frozen_lake import FrozenLakeEnv

    return isinstance(env.unwrapped, FrozenLakeEnv)


def short_name_of(name: str) -> str | None:
    """The short name of a built-in env given by short name or Gymnasium id, else None."""
    for env in BUILT_IN:
        if name in (env.name, env.env_id):
            return env.name
    return None


def register_envs() -> None:
    """Register the built-in envs and :data:`TASK_ENV_ID` with Gymnasium (idempotent: safe on re-import)."""
    for env in BUILT_IN:
        if env.entry_point is not None and env.env_id not in gymnasium.registry:
            gymnasium.register(id=env.env_id, entry_point=env.entry_point, max_episode_steps=env.max_episode_steps)
    if TASK_ENV_ID not in gymnasium.registry:  # the labelled env inside keeps its own time limit
        gymnasium.register(id=TASK_ENV_ID, entry_point="smc.runtime.taskenv:task_env")


def resolve_env_id(name: str) -> str:
    """The Gymnasium id for a short name, a registered id or ``module:Id``.

    Raises:
        InputError: the name is none of those; the message lists the short
            names and suggests the closest known name.
    """
    if name in SHORT_NAMES:
        return SHORT_NAMES[name]
    if ":" in name:
        module, _, env_id = name.partition(":")
        import_user_module(module, f"env {name!r}")
        name = env_id
    if name not in gymnasium.registry and name.lower().startswith("minigrid"):
        require_minigrid()  # registers MiniGrid's ids, so that they resolve (or a misspelt one is suggested)
    if name in gymnasium.registry:
        return name
    close = difflib.get_close_matches(name, [*SHORT_NAMES, *gymnasium.registry], n=1)
    raise InputError(
        f"unknown environment {name!r}; known short names: {', '.join(SHORT_NAMES)}, or any registered Gymnasium id",
        hint=f"did you mean {close[0]!r}?" if close else None,
    )


def _made(env_id: str, kwargs: dict[str, Any], make: Callable[..., gymnasium.Env]) -> gymnasium.Env:
    """``make(env_id, **kwargs)``, with a bad keyword or a failing constructor as one-line bad input."""
    try:
        return make(env_id, **kwargs)
    except TypeError as error:
        unknown = re.search(r"unexpected keyword argument '(\w+)'", str(error))
        if unknown is None:
            raise InputError(f"cannot make env {env_id!r}: {error}") from error
        option = unknown.group(1)
        raise InputError(
            f"env {env_id!r} has no option {option!r} (given {option}={kwargs.get(option)!r})",
            hint=f"--start applies to smc's own envs: {', '.join(e.name for e in BUILT_IN if e.entry_point)}"
            if option == "start" else None,
        ) from None
    except (ValueError, gymnasium.error.Error) as error:
        raise InputError(f"cannot make env {env_id!r}: {error}") from error


def make_env(
    name: str,
    *,
    labeller: Labeller | str | None = None,
    propositions: Sequence[str] | None = None,
    **kwargs: Any,
) -> gymnasium.Env:
    """Build an env that speaks the labelling protocol.

    Args:
        name: short name, registered Gymnasium id or ``module:Id``.
        labeller: a labeller function or a ``"module:function"`` spec; when
            given, the env is wrapped in :class:`Labelled`. Without one, smc
            envs label themselves and ``FrozenLake-v1`` gets
            :data:`~smc.envs.frozenlake.frozenlake_labeller` for its own map.
        propositions: the labeller's propositions (default: its
            ``propositions`` attribute). Only meaningful with a labeller.
        **kwargs: passed to :func:`gymnasium.make` (``render_mode``,
            ``start``, ``max_episode_steps``, env arguments).

    Every FrozenLake (``FrozenLake-v1``, ``FrozenLake8x8-v1``, a custom
    ``desc``) is labelled from its own map when no labeller is given, and
    every MiniGrid env (``MiniGrid-FourRooms-v0``) from its layout's objects
    (:func:`smc.envs.minigrid.make_minigrid`).

    Raises:
        InputError: unknown name, :data:`TASK_ENV_ID` (a task, not an env),
            bad arguments, a labeller that cannot be loaded, or an env that
            reports no labels and was given no labeller.

    Example:
        >>> env = make_env("office", start="classic")
        >>> obs, info = env.reset(seed=0)
        >>> info["cell"]
        (2, 1)
    """
    env_id = resolve_env_id(name)
    if env_id == TASK_ENV_ID:
        raise InputError(
            f"{TASK_ENV_ID} is a task made an env, not an env to give a task: name the env itself",
            hint="in Python, smc.task_env(env, task) or gymnasium.make('smc/Task-v0', env=..., task=...)",
        )
    if propositions is not None and labeller is None:
        raise InputError("propositions were given without a labeller; give --labeller too")
    if isinstance(labeller, str):
        labeller = load_labeller(labeller)
    if labeller is None and is_minigrid_id(env_id):
        return _made(env_id, kwargs, make_minigrid)
    env = _made(env_id, kwargs, gymnasium.make)
    if labeller is None and _is_frozen_lake(env):
        labeller = frozenlake_labeller  # bound to this env's own map by Labelled
    if labeller is not None:
        return Labelled(env, labeller, propositions)
    if propositions_of(env) is None:
        env.close()
        raise InputError(
            f"env {env_id!r} reports no labels; give a labeller (--labeller module:function) "
            "and its propositions (--propositions a,b,c)"
        )
    return env


def describe_envs() -> list[dict[str, Any]]:
    """One JSON-ready description per short name, for ``smc envs``.

    Keys: ``name``, ``id``, ``summary`` (the env docstring's first paragraph),
    ``propositions``, ``constraints`` (suggested), ``observation_space``,
    ``action_space``, ``max_episode_steps`` and ``labeller`` (the labeller
    applied, or None for envs that label themselves).
    """
    descriptions: list[dict[str, Any]] = []
    for name, env_id in SHORT_NAMES.items():
        try:
            env = make_env(name)
        except InputError as error:  # an env whose optional package is not installed
            descriptions.append({
                "name": name, "id": env_id, "summary": f"unavailable: {error.message} ({error.hint})",
                "propositions": [], "constraints": [], "observation_space": None, "action_space": None,
                "max_episode_steps": gymnasium.spec(env_id).max_episode_steps, "labeller": None,
            })
            continue
        unwrapped = env.unwrapped
        labeller = env.labeller if isinstance(env, Labelled) else None
        descriptions.append(
            {
                "name": name,
                "id": env_id,
                "summary": " ".join((type(unwrapped).__doc__ or "").strip().split("\n\n")[0].split()),
                "propositions": list(propositions_of(env) or ()),
                "constraints": list(suggested_constraints_of(env)),
                "observation_space": str(env.observation_space),
                "action_space": str(env.action_space),
                "max_episode_steps": gymnasium.spec(env_id).max_episode_steps,
                "labeller": labeller_name(labeller) if labeller is not None else None,
            }
        )
        env.close()
    return descriptions
