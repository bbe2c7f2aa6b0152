"""Network bundles: deep world value functions on disk, weights in safetensors.

The same ``NAME.wvf/`` directory as tabular bundles, with another manifest
kind. ``manifest.json`` (schema :data:`NETWORK_SCHEMA`) holds everything the
tabular manifest does that still applies (env fingerprint, propositions,
constraints, goals, gamma, rewards, method, steps, seed, partial,
hyperparameters) plus:

======================  ====================================================
``schema``              ``"smc.wvf-network/2"`` (version 1, before the
                        VIN, is read too)
``network``             the architecture (:class:`~smc.skills.networks.NetworkSpec`
                        as JSON): torso kind, observation shape, layers,
                        goals ``G`` and env actions ``A`` per head; a
                        VIN's view geometry, sweeps and discount
``actions``             ``{"env": A, "terminate": null}``: the terminate
                        value is exact and never stored
``training``            provenance: updates, episodes, wall time, steps/s,
                        device, torch version, final loss
``tensors``             per parameter (``q_max.*`` and ``q_min.*``; a VIN has no ``q_min.*``):
                        ``shape``, ``dtype`` (float32) and ``sha256`` of its
                        C-order bytes, as the tabular arrays are hashed
``files``               per file: ``sha256`` and ``bytes``
======================  ====================================================

``weights.safetensors`` holds the parameters. safetensors is a flat table of
named arrays with a JSON header: reading it can never run code, unlike a
pickled ``torch.save`` file, which this module never reads or writes. Deep
q-learning bundles may also carry ``learner.safetensors`` (the target
networks and Adam's moments) and ``learner.json`` (counters and generator
states) for ``smc train --resume``.

:func:`load_network_bundle` checks the schema, every field, every file hash,
every tensor's name, shape, dtype, hash and finiteness, and that the shapes
are exactly those of the architecture, before anything is built.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from smc.documents import Fields, check_schema, read_document
from smc.errors import FormatError, InputError
from smc.skills.bundle import (
    MANIFEST,
    array_digest,
    check_bundle_target,
    common_manifest,
    read_common,
    read_file,
    write_bundle,
)
from smc.skills.networks import NetworkSpec
from smc.skills.protocol import EnvFingerprint
from smc.skills.torch_support import require_torch

__all__ = [
    "LEARNER_SCALARS",
    "LEARNER_TENSORS",
    "NETWORK_SCHEMA",
    "WEIGHTS",
    "read_network",
    "read_network_learner_state",
    "read_weights",
    "save_network_bundle",
    "save_weights_bundle",
    "tensor_entries",
]

#: The schema name and version of network bundles.
NETWORK_SCHEMA = "smc.wvf-network/2"

WEIGHTS = "weights.safetensors"
LEARNER_TENSORS = "learner.safetensors"
LEARNER_SCALARS = "learner.json"


def _safetensors_bytes(tensors: Mapping[str, np.ndarray]) -> bytes:
    from safetensors.numpy import save

    return save({name: np.ascontiguousarray(tensors[name]) for name in sorted(tensors)})


def _safetensors(data: bytes, name: str, where: str) -> dict[str, np.ndarray]:
    from safetensors import SafetensorError
    from safetensors.numpy import load

    try:
        return dict(load(data))
    except (SafetensorError, ValueError, TypeError) as error:
        raise FormatError(f"{name} is not a readable safetensors file: {error}", file=where) from None


def save_network_bundle(
    primitives: Any,
    path: str | Path,
    *,
    learner_tensors: Mapping[str, np.ndarray] | None = None,
    learner_scalars: Mapping[str, Any] | None = None,
) -> Path:
    """Write network primitives as the bundle directory ``path``, atomically (see the module docstring)."""
    fields = {"actions": {"env": primitives.n_actions, "terminate": None}, "network": primitives.spec.to_json()}
    return save_weights_bundle(primitives, path, NETWORK_SCHEMA, fields,
                               learner_tensors=learner_tensors, learner_scalars=learner_scalars)


def save_weights_bundle(
    primitives: Any,
    path: str | Path,
    schema: str,
    fields: Mapping[str, Any],
    *,
    learner_tensors: Mapping[str, np.ndarray] | None = None,
    learner_scalars: Mapping[str, Any] | None = None,
) -> Path:
    """Write any kind whose weights are safetensors: the common manifest, ``fields``, ``training`` and ``tensors``.

    ``primitives.weights`` go to ``weights.safetensors``; the learner state,
    when given, to ``learner.safetensors`` and ``learner.json``.
    """
    check_bundle_target(path)
    files = {WEIGHTS: _safetensors_bytes(primitives.weights)}
    if learner_tensors is not None:
        files[LEARNER_TENSORS] = _safetensors_bytes(learner_tensors)
        files[LEARNER_SCALARS] = (json.dumps(dict(learner_scalars or {}), sort_keys=True) + "\n").encode()
    manifest = common_manifest(primitives, schema)
    manifest.update(fields)
    manifest["training"] = dict(primitives.training)
    manifest["tensors"] = tensor_entries(primitives.weights)
    return write_bundle(path, manifest, files)


def tensor_entries(weights: Mapping[str, np.ndarray]) -> dict[str, dict[str, Any]]:
    """The manifest's ``tensors`` field: per tensor its shape, dtype and sha256 (what :func:`read_weights` checks)."""
    return {
        name: {"shape": list(array.shape), "dtype": "float32", "sha256": array_digest(array)}
        for name, array in sorted(weights.items())
    }


def read_network(root: Path, fields: Fields, fingerprint: EnvFingerprint) -> Any:
    """Read the network kind (``smc.wvf-network/1`` or ``/2``) into :class:`~smc.skills.deep.NetworkPrimitives`.

    Raises:
        InputError: PyTorch is not installed (the ``smc[deep]`` extra).
        FormatError: anything that does not match the manifest (see the
            module docstring).
    """
    version = check_schema(fields, "smc.wvf-network", 2)
    require_torch(f"the network bundle {root}")
    from smc.skills.deep import NetworkPrimitives

    where = str(root)
    common = read_common(fields, fingerprint)
    spec = NetworkSpec.from_json(fields.get("network", dict), where, version)
    if fields.get("actions", dict) != {"env": spec.actions, "terminate": None}:
        raise fields.fail("actions", f"must be {{'env': {spec.actions}, 'terminate': null}}")
    if spec.goals != len(common["goals"]) or spec.constraints != len(common["constraints"]):
        raise FormatError(
            f"the network has {spec.goals} goal heads and {spec.constraints} constraint inputs, the manifest lists "
            f"{len(common['goals'])} goals and {len(common['constraints'])} constraints",
            file=where,
        )
    training = fields.get("training", dict)
    weights = read_weights(root, fields, spec.parameter_shapes(), spec.describe())
    common.pop("iterations")
    try:
        return NetworkPrimitives(spec, weights, training=training, **common)
    except InputError as error:  # the constructor's consistency checks
        raise FormatError(error.message, file=where) from None


def read_weights(root: Path, fields: Fields, expected: Mapping[str, tuple[int, ...]], network: str) -> dict[str, np.ndarray]:
    """``weights.safetensors``, every tensor checked against the manifest's ``tensors`` and the ``expected`` shapes.

    Name, shape, dtype (float32), sha256 and finiteness; ``network``
    describes the architecture in the refusals. Shared by every kind whose
    weights are safetensors.
    """
    where = str(root)
    tensors_json = fields.sub("tensors")
    weights = _safetensors(read_file(root, fields, WEIGHTS), WEIGHTS, where)
    if set(weights) != set(tensors_json.data) or set(weights) != set(expected):
        unexpected = sorted(set(weights) ^ set(expected)) or sorted(set(weights) ^ set(tensors_json.data))
        raise FormatError(
            f"{WEIGHTS} tensors do not match the network {network} (first difference: {unexpected[0]})", file=where
        )
    for name in sorted(weights):
        array, entry = weights[name], tensors_json.sub(name).data
        if array.dtype != np.float32 or entry.get("dtype") != "float32":
            raise FormatError(f"tensor {name} has dtype {array.dtype}, expected float32", file=where)
        if tuple(array.shape) != expected[name] or entry.get("shape") != list(expected[name]):
            raise FormatError(
                f"tensor {name} has shape {tuple(array.shape)}, the network {network} needs {expected[name]}",
                file=where,
            )
        if array_digest(array) != entry.get("sha256"):
            raise FormatError(f"tensor {name} does not match its sha256 in the manifest (modified)", file=where)
        if not np.all(np.isfinite(array)):
            raise FormatError(f"tensor {name} has non-finite values", file=where)
    return weights


def read_network_learner_state(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The learner tensors and scalars of a deep q-learning bundle, hash-checked (for ``--resume``)."""
    root = Path(path)
    where = str(root)
    fields = Fields(read_document(root / MANIFEST), where)
    files = fields.sub("files").data
    if LEARNER_TENSORS not in files or LEARNER_SCALARS not in files:
        raise FormatError(f"{root} has no learner state to resume from", file=where)
    tensors = _safetensors(read_file(root, fields, LEARNER_TENSORS), LEARNER_TENSORS, where)
    try:
        scalars = json.loads(read_file(root, fields, LEARNER_SCALARS))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise FormatError(f"{LEARNER_SCALARS} is not valid JSON: {error}", file=where) from None
    if not isinstance(scalars, dict):
        raise FormatError(f"{LEARNER_SCALARS} must be a JSON object", file=where)
    return tensors, scalars
