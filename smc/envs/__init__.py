"""Built-in environments, the labelling protocol and the optimal solver.

Importing this package registers ``smc/Office-v0``, ``smc/OfficeLong-v0``,
``smc/OfficeSink-v0`` and ``smc/FourRooms-v0`` with Gymnasium, the other
built-in envs of :data:`smc.envs.registry.BUILT_IN`, and ``smc/Task-v0``: a
task as an env (:func:`smc.runtime.taskenv.task_env`).

The labelling protocol: an env usable by smc has an ordered ``propositions``
tuple and reports the true ones as ``info["labels"]`` (a ``frozenset[str]``)
from ``reset`` and ``step``; reward machines read only the labels returned by
``step``. :class:`Labelled` adds both to any env from a labeller function.
Discrete envs may also offer ``model()`` and ``possible_labels()``; use
:func:`model_of` and :func:`possible_labels_of`, which look through wrappers.

Example:
    >>> from smc.envs import make_env
    >>> env = make_env("office", start="classic")
    >>> obs, info = env.reset(seed=0)
    >>> obs, info["cell"], sorted(env.step(3)[4]["labels"])
    (14, (2, 1), ['a'])
"""

from __future__ import annotations

from smc.envs.four_rooms import FourRoomsEnv
from smc.envs.frozenlake import frozenlake_labeller, labeller_for_map
from smc.envs.grid import GridEnv
from smc.envs.grid_picture import draw_grid
from smc.envs.labelled import Labelled, Labeller, load_labeller
from smc.envs.layout import GridLayout
from smc.envs.model import (
    START_OPTION,
    TabularModel,
    ViewGeometry,
    model_of,
    possible_labels_of,
    propositions_of,
    suggested_constraints_of,
    view_geometry_of,
)
from smc.envs.office import OfficeEnv, OfficeLongEnv, OfficeSinkEnv
from smc.envs.registry import (
    SHORT_NAMES,
    describe_envs,
    make_env,
    register_envs,
    resolve_env_id,
)
from smc.envs.solve import RewardMachineLike, Solution, solve

__all__ = [
    "START_OPTION",
    "FourRoomsEnv",
    "GridEnv",
    "GridLayout",
    "Labelled",
    "Labeller",
    "OfficeEnv",
    "OfficeLongEnv",
    "OfficeSinkEnv",
    "RewardMachineLike",
    "SHORT_NAMES",
    "Solution",
    "TabularModel",
    "ViewGeometry",
    "describe_envs",
    "draw_grid",
    "frozenlake_labeller",
    "labeller_for_map",
    "load_labeller",
    "make_env",
    "model_of",
    "possible_labels_of",
    "propositions_of",
    "register_envs",
    "resolve_env_id",
    "solve",
    "suggested_constraints_of",
    "view_geometry_of",
]

register_envs()
