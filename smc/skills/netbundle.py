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

:func:`read_network` checks the schema, every field (the architecture's
within :mod:`smc.limits`), every file hash, every tensor's name, shape,
dtype, hash and finiteness, and that the shapes are exactly those of the
architecture, before anything is built. :func:`read_network_learner_state`
holds the learner state to the same tensor checks and to the run the
sealed manifest records.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from smc.documents import Fields, check_schema
from smc.errors import FormatError, InputError
from smc.limits import MAX_COUNT, check_range
from smc.skills.bundle import (
    array_digest,
    check_bundle_target,
    common_manifest,
    read_common,
    read_file,
    read_manifest,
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
    "build_learned",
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


def _observation_shape(space: str) -> tuple[int, ...] | None:
    """What a network reads of the space a fingerprint names: ``(n,)`` of ``Discrete(n)``, a ``Box``'s shape, else None.

    The fingerprint holds the space as Gymnasium prints it; checking the
    architecture against it keeps a network for another view (a few more
    cells of the same pixels, which changes no weight) from being built
    and failing on the env's first observation.
    """
    discrete = re.match(r"Discrete\((\d+)", space)
    if discrete:
        return (int(discrete.group(1)),)
    box = re.fullmatch(r"Box\(.*, \(([0-9, ]*)\), \w+\)", space)
    return None if box is None else tuple(int(n) for n in box.group(1).split(",") if n.strip())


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
    where = str(root)
    common = read_common(fields, fingerprint)
    spec = NetworkSpec.from_json(fields.get("network", dict), where, version)
    if fields.get("actions", dict) != {"env": spec.actions, "terminate": None}:
        raise fields.fail("actions", f"must be {{'env': {spec.actions}, 'terminate': null}}")
    observed = _observation_shape(fingerprint.observation_space)
    reads = (spec.observation_size,) if spec.kind == "onehot" else spec.observation_shape
    if observed != reads:
        raise fields.fail("network", f"reads observations of shape {reads}, not those of the env's "
                                     f"{fingerprint.observation_space}")
    # Only now PyTorch (seconds to import): a manifest that cannot be read is refused without it.
    require_torch(f"the network bundle {root}")
    from smc.skills.deep import NetworkPrimitives

    return build_learned(NetworkPrimitives, root, fields, spec, common)


def build_learned(kind: Callable[..., Any], root: Path, fields: Fields, spec: Any, common: dict[str, Any]) -> Any:
    """A learned kind's primitives from its read manifest: goal and constraint counts, checked weights, then ``kind``.

    The tail every reader of safetensors weights shares (networks, actors
    and critics); ``spec`` is the architecture the manifest described.
    """
    where = str(root)
    if spec.goals != len(common["goals"]) or spec.constraints != len(common["constraints"]):
        raise FormatError(
            f"the networks read {spec.goals} goals and {spec.constraints} constraint bits, the manifest lists "
            f"{len(common['goals'])} goals and {len(common['constraints'])} constraints",
            file=where,
        )
    training = fields.get("training", dict)
    weights = read_weights(root, fields, spec.parameter_shapes(), spec.describe())
    common.pop("iterations")
    try:
        return kind(spec, weights, training=training, **common)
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
    if set(weights) != set(tensors_json.data):
        unexpected = sorted(set(weights) ^ set(tensors_json.data))
        raise FormatError(f"{WEIGHTS} tensors differ from the manifest's (first difference: {unexpected[0]})", file=where)
    _check_tensors(weights, expected, WEIGHTS, network, where)
    for name in sorted(weights):
        array, entry = weights[name], tensors_json.sub(name).data
        if entry.get("dtype") != "float32" or entry.get("shape") != list(expected[name]):
            raise tensors_json.fail(name, f"must say dtype float32 and shape {list(expected[name])}")
        if array_digest(array) != entry.get("sha256"):
            raise FormatError(f"tensor {name} does not match its sha256 in the manifest (modified)", file=where)
    return weights


def _check_tensors(
    tensors: Mapping[str, np.ndarray], expected: Mapping[str, tuple[int, ...]], file: str, network: str, where: str
) -> None:
    """Each of ``tensors`` is one of ``expected``, with its shape, float32 and finite; every expected one is there.

    One check for the weights and for a resumed learner's state, so that
    state is held to what a bundle's weights are: a non-finite moment or
    target network trains the whole run into non-finite weights.
    """
    if set(tensors) != set(expected):
        first = sorted(set(tensors) ^ set(expected))[0]
        raise FormatError(f"{file} tensors do not match the network {network} (first difference: {first})",
                          file=where)
    for name in sorted(tensors):
        array = tensors[name]
        if array.dtype != np.float32:
            raise FormatError(f"{file}: tensor {name} has dtype {array.dtype}, expected float32", file=where)
        if tuple(array.shape) != expected[name]:
            raise FormatError(
                f"{file}: tensor {name} has shape {tuple(array.shape)}, the network {network} needs "
                f"{expected[name]}", file=where,
            )
        if not np.all(np.isfinite(array)):
            raise FormatError(f"{file}: tensor {name} has non-finite values", file=where)


def _adam_layout(primitives: Any, parameters: Mapping[str, tuple[int, ...]]) -> tuple[tuple[str, list[tuple[int, ...]]], ...]:
    """Each Adam a learner keeps, as its tensors' prefix and the shapes of the parameters it moves, in its order.

    Deep q-learning has one (``adam``) over every parameter; TD3 one over
    the actors (``actor_adam``) and one over the critics (``critic_adam``),
    each in :meth:`~smc.skills.td3.ActorCriticSpec.parameter_shapes` order.
    """
    if isinstance(primitives.spec, NetworkSpec):
        return (("adam", list(parameters.values())),)
    return tuple(
        (f"{part}_adam", [shape for name, shape in parameters.items() if f".{part}." in name])
        for part in ("actor", "critic")
    )


def _learner_shapes(primitives: Any, tensors: Mapping[str, np.ndarray]) -> dict[str, tuple[int, ...]]:
    """The learner tensors a resumable state holds: target networks, and Adam's moments of the parameters it moved.

    Adam's state is by parameter position (its ``N`` in ``adam.N.*``), in
    :func:`_adam_layout` order; a parameter has all three entries or none
    (none before the first update). A step count is written with shape
    ``(1,)`` (:func:`numpy.ascontiguousarray` makes a scalar one-dimensional).
    """
    parameters = primitives.spec.parameter_shapes()
    shapes = {f"target.{name}": shape for name, shape in parameters.items()}
    for prefix, moved in _adam_layout(primitives, parameters):
        for index, shape in enumerate(moved):
            if f"{prefix}.{index}.step" in tensors:
                shapes |= {f"{prefix}.{index}.exp_avg": shape, f"{prefix}.{index}.exp_avg_sq": shape,
                           f"{prefix}.{index}.step": (1,)}
    return shapes


def _check_same_run(scalars: Fields, primitives: Any) -> None:
    """The learner's counters are non-negative integers, and those of the run its bundle's manifest records.

    Its network and settings are the manifest's too: a VIN's sweeps, say,
    change no tensor's shape, so only this shows a state for another network.
    """
    same: list[tuple[str, Any]] = [("config", primitives.hyperparameters), ("constraints", list(primitives.constraints))]
    if isinstance(primitives.spec, NetworkSpec):  # an actor-critic state's architecture is its config's
        same.append(("network", primitives.spec.to_json()))
    for name, recorded in same:
        if scalars.data.get(name) != recorded:
            raise scalars.fail(name, "differs from the bundle's manifest")
    for name, recorded in (("steps", primitives.steps), ("episodes", primitives.training.get("episodes")),
                           ("updates", primitives.training.get("updates")), ("seed", primitives.seed)):
        value = scalars.convert(name, lambda v: check_range("a count", v, 0, MAX_COUNT))
        if value != recorded:
            raise scalars.fail(name, f"is {value!r}, the bundle's manifest records {recorded!r}")
    seconds = scalars.get("wall_seconds", float)
    if not 0.0 <= seconds < float("inf"):
        raise scalars.fail("wall_seconds", f"must be a non-negative number, got {seconds!r}")


def read_network_learner_state(path: str | Path, primitives: Any) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The learner tensors and scalars of a deep q-learning or TD3 bundle, checked as strictly as its weights (``--resume``).

    ``primitives`` is the bundle as :func:`~smc.skills.bundle.load_bundle`
    read it: the state must fit its network (every tensor there, shaped,
    float32, finite, Adam's second moments and step counts non-negative)
    and continue its run (counters non-negative and the ones its sealed
    manifest records). Its settings are checked when the learner is built
    from them (:class:`~smc.skills.deep.DQNConfig`, within
    :mod:`smc.limits`). All of it before any step is taken.
    """
    root = Path(path)
    where = str(root)
    fields = read_manifest(root)
    files = fields.sub("files").data
    if LEARNER_TENSORS not in files or LEARNER_SCALARS not in files:
        raise FormatError(f"{root} has no learner state to resume from", file=where)
    tensors = _safetensors(read_file(root, fields, LEARNER_TENSORS), LEARNER_TENSORS, where)
    _check_tensors(tensors, _learner_shapes(primitives, tensors), LEARNER_TENSORS, primitives.spec.describe(), where)
    for name, array in tensors.items():
        if name.endswith((".exp_avg_sq", ".step")) and np.any(array < 0):
            raise FormatError(f"{LEARNER_TENSORS}: tensor {name} must be non-negative", file=where)
        if name.endswith(".step") and np.any(array != np.round(array)):
            raise FormatError(f"{LEARNER_TENSORS}: tensor {name} must be a whole number of steps", file=where)
    try:
        data = json.loads(read_file(root, fields, LEARNER_SCALARS))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise FormatError(f"{LEARNER_SCALARS} is not valid JSON: {error}", file=where) from None
    scalars = Fields(data, f"{where}/{LEARNER_SCALARS}")
    _check_same_run(scalars, primitives)
    return tensors, scalars.data
