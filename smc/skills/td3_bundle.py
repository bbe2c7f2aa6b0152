"""Actor-critic bundles: TD3 world value functions on disk, for envs with continuous actions.

The same ``NAME.wvf/`` directory and files as network bundles
(:mod:`smc.skills.netbundle`: ``weights.safetensors``, optionally
``learner.safetensors`` and ``learner.json`` for ``smc train --resume``),
under a sibling schema, :data:`ACTOR_CRITIC_SCHEMA`, because what a network
bundle's ``network`` and ``actions`` fields say (a value per goal and
discrete action) does not describe an actor. ``manifest.json`` has the
fields every kind shares plus:

======================  ====================================================
``schema``              ``"smc.wvf-actor-critic/1"``
``network``             ``{"kind": "td3", "observation_size", "constraints",
                        "goals", "hidden"}``: every actor and critic reads a
                        row of the observation, the violated set's bits and
                        the goal's one-hot
``actions``             the action space, a ``Box``: ``{"shape": [A],
                        "low": [...], "high": [...]}``; the actors'
                        ``tanh`` is scaled into it
``training``            provenance: updates, episodes, wall time, steps/s,
                        device, torch version
``tensors``             per tensor (``q_max.actor.*``, ``q_max.critic.q1.*``,
                        ``q_max.critic.q2.*`` and the same for ``q_min``):
                        ``shape``, ``dtype`` (float32) and ``sha256``
``files``               per file: ``sha256`` and ``bytes``
======================  ====================================================

:func:`read_actor_critic` checks every field, every file hash and every
tensor's name, shape, dtype, hash and finiteness against the architecture
before anything is built, as network bundles are checked.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from smc.documents import Fields, check_schema
from smc.skills.bundle import read_common
from smc.skills.netbundle import build_learned, save_weights_bundle
from smc.skills.protocol import EnvFingerprint
from smc.skills.td3 import ActorCriticPrimitives, ActorCriticSpec
from smc.skills.torch_support import require_torch

__all__ = ["ACTOR_CRITIC_SCHEMA", "read_actor_critic", "save_actor_critic_bundle"]

#: The schema name and version of actor-critic bundles.
ACTOR_CRITIC_SCHEMA = "smc.wvf-actor-critic/1"


def save_actor_critic_bundle(
    primitives: ActorCriticPrimitives,
    path: str | Path,
    *,
    learner_tensors: Mapping[str, np.ndarray] | None = None,
    learner_scalars: Mapping[str, Any] | None = None,
) -> Path:
    """Write TD3 primitives as the bundle directory ``path``, atomically (see the module docstring)."""
    fields = {"actions": primitives.spec.actions_json(), "network": primitives.spec.network_json()}
    return save_weights_bundle(primitives, path, ACTOR_CRITIC_SCHEMA, fields,
                               learner_tensors=learner_tensors, learner_scalars=learner_scalars)


def read_actor_critic(root: Path, fields: Fields, fingerprint: EnvFingerprint) -> ActorCriticPrimitives:
    """Read the actor-critic kind into :class:`~smc.skills.td3.ActorCriticPrimitives`.

    Raises:
        InputError: PyTorch is not installed (the ``smc[deep]`` extra).
        FormatError: anything that does not match the manifest (see the
            module docstring).
    """
    family, version = ACTOR_CRITIC_SCHEMA.split("/")
    check_schema(fields, family, int(version))
    where = str(root)
    common = read_common(fields, fingerprint)
    spec = ActorCriticSpec.from_json(fields.get("network", dict), fields.get("actions", dict), where)
    require_torch(f"the actor-critic bundle {root}")  # after the manifest's checks, which need no PyTorch
    return build_learned(ActorCriticPrimitives, root, fields, spec, common)
