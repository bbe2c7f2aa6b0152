"""WVF bundles on disk: a directory with a manifest, one kind per manifest schema.

A bundle ``NAME.wvf/`` holds ``manifest.json`` and the files it lists, each
checked by sha256 and size on load. The manifest's ``schema`` says which kind
of primitives the directory holds; :data:`BUNDLE_KINDS` maps each schema
family to the module that reads it, so a new kind (networks, say) is one
entry there and one loader module, and :func:`load_bundle` hands back
whatever :class:`~smc.skills.protocol.SkillPrimitives` that loader makes.
Kinds are imported on first use, so a kind with heavy dependencies costs
nothing until a bundle of it is read.

## The tabular kind, ``smc.wvf-bundle/2``

``arrays.npz`` holds ``q_max`` and ``q_min`` (layout in
:mod:`smc.skills.primitives`; zip members LZMA-compressed, with fixed
timestamps so the same training run gives the same bytes; read with
``allow_pickle=False``); q-learning bundles also carry ``learner.npz``, the
learner's full state for ``smc train --resume``. The manifest fields (the
first block is what every kind shares, :func:`read_common`):

======================  ====================================================
``schema``              ``"smc.wvf-bundle/2"`` (``/1``: label goals, no ``goal_kind``)
``smc_version``         the smc that wrote it
``env``                 ``id``, ``observation_space``, ``action_space``,
                        ``propositions`` and ``fingerprint`` (sha256 of those)
``propositions``        the env's propositions, in order
``constraints``         the constraints ``C``, in bit order
``goal_kind``           ``"labels"`` or ``"states"`` (what the goal axis holds)
``goals``               label goals: ``[{"labels": [...], "violated": [...]}]``
``goal_states``         state goals instead: ``[{"state": s, "labels": [...]}]``
                        by ascending state; the goals are each of these with
                        each violated set, in violated-index order
``gamma``               discount factor
``rewards``             ``r_max``, ``r_min``, ``penalty``
``method``              how the values were made, e.g. ``"q-learning"``
``steps``               env steps of experience used (0 for value iteration)
``steps_requested``     the budget asked for (differs from ``steps`` if partial)
``iterations``          value-iteration sweeps (``null`` for q-learning)
``seed``                the learner's seed (``null`` for value iteration)
``partial``             true when training was interrupted or this is a
                        checkpoint; the values are valid but not final
``hyperparameters``     the learner's settings
``files``               per file: ``sha256`` and ``bytes``
``sha256``              ``sha256:`` of the manifest's other fields (canonical
                        JSON, sorted keys): an edit to any field (``gamma``,
                        ``steps``, ``partial``) is detected on load
----------------------  ----------------------------------------------------
``actions``             ``env`` (``A``) and ``terminate`` (its index, ``A``)
``arrays``              per array: ``shape``, ``dtype``, ``sha256`` of its
                        C-order bytes
======================  ====================================================

:func:`load_bundle` checks all of it (the manifest's own hash, schema, file
hashes, shapes, dtype, goal names, and the env fingerprint when given an env)
before returning anything: what the manifest says is as covered by a hash as
the arrays are, so no edit changes a bundle's meaning unnoticed. Version 1
bundles (label goals, no ``goal_kind``) still load when sealed; a manifest
without ``sha256``, of any version, is refused (:func:`read_manifest`). This
smc writes version 2.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import json
import lzma
import zipfile
from collections.abc import Callable, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from smc._version import __version__
from smc.documents import Fields, check_schema, kind_of, read_document
from smc.envs.model import model_of
from smc.envs.registry import SHORT_NAMES, short_name_of
from smc.errors import FormatError, InputError
from smc.fileio import atomic_directory, check_directory_target
from smc.limits import MAX_CONSTRAINTS, MAX_TABLE_BYTES
from smc.skills.goals import PENALTY, R_MAX, R_MIN, ConstraintSpace, Goal
from smc.skills.primitives import ARRAY_NAMES, METHODS, Primitives
from smc.skills.protocol import EnvFingerprint, SkillPrimitives, fingerprint_of

__all__ = [
    "ARRAYS",
    "BUNDLE_KINDS",
    "LEARNER",
    "MANIFEST",
    "SCHEMA",
    "array_digest",
    "check_bundle_target",
    "common_manifest",
    "default_bundle",
    "file_entry",
    "load_bundle",
    "manifest_digest",
    "npz_bytes",
    "read_common",
    "read_file",
    "read_learner_state",
    "read_manifest",
    "save_bundle",
    "shipped_bundles",
    "write_bundle",
]

#: The schema name and version of tabular bundles this smc writes (it also reads version 1).
SCHEMA = "smc.wvf-bundle/2"

MANIFEST = "manifest.json"
ARRAYS = "arrays.npz"
LEARNER = "learner.npz"

#: Bundle kinds: manifest schema family -> ``"module:function"`` reading
#: ``(root, manifest fields, env fingerprint)`` into primitives.
BUNDLE_KINDS: dict[str, str] = {
    SCHEMA.split("/")[0]: "smc.skills.bundle:read_tabular",
    "smc.wvf-network": "smc.skills.netbundle:read_network",
    "smc.wvf-actor-critic": "smc.skills.td3_bundle:read_actor_critic",
}


def _is_bundle(path: Path) -> bool:
    return (path / MANIFEST).is_file()


def check_bundle_target(path: str | Path) -> Path:
    """Refuse a bundle path :func:`write_bundle` could not write, before any work is done.

    The parent directory must exist, and ``path`` must be absent or a bundle
    (a directory with a ``manifest.json``), which is then replaced.
    """
    return check_directory_target(path, replaceable=_is_bundle, what=f"WVF bundle (no {MANIFEST})")


# -- the parts every kind shares ------------------------------------------------


def file_entry(data: bytes) -> dict[str, Any]:
    """The manifest's ``files`` entry of a file's bytes: sha256 and size."""
    return {"sha256": "sha256:" + hashlib.sha256(data).hexdigest(), "bytes": len(data)}


def array_digest(array: np.ndarray) -> str:
    """``sha256:`` of an array's C-order bytes (what the manifest records per array)."""
    return "sha256:" + hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """An ``.npz`` whose bytes depend only on the arrays (fixed timestamps, fixed order, LZMA)."""
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_LZMA) as archive:
        for name in sorted(arrays):
            member = io.BytesIO()
            np.lib.format.write_array(member, np.asarray(arrays[name], order="C"), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_LZMA
            info.external_attr = 0o644 << 16
            archive.writestr(info, member.getvalue())
    return buffer.getvalue()


def _goal_fields(goals: tuple[Goal, ...], n_violated: int) -> dict[str, Any]:
    """``goal_kind`` and ``goals``, or for state goals ``goal_states`` (one entry per state, not per goal)."""
    if goals and goals[0].state is not None:
        states = [{"state": g.state, "labels": sorted(g.labels)} for g in goals[::n_violated]]
        return {"goal_kind": "states", "goal_states": states}
    return {"goal_kind": "labels", "goals": [g.to_json() for g in goals]}


def common_manifest(primitives: Any, schema: str) -> dict[str, Any]:
    """The manifest fields every kind shares, from primitives that carry them (see the module table)."""
    return {
        "schema": schema,
        "smc_version": __version__,
        "env": primitives.env.to_json(),
        "propositions": list(primitives.propositions),
        "constraints": list(primitives.constraints),
        **_goal_fields(tuple(primitives.goals), primitives.space.size),
        "gamma": primitives.gamma,
        "rewards": {"r_max": R_MAX, "r_min": R_MIN, "penalty": PENALTY},
        "method": primitives.method,
        "steps": int(primitives.steps),
        "steps_requested": int(primitives.steps_requested),
        "iterations": primitives.iterations,
        "seed": primitives.seed,
        "partial": bool(primitives.partial),
        "hyperparameters": dict(primitives.hyperparameters),
    }


def manifest_digest(manifest: Mapping[str, Any]) -> str:
    """``sha256:`` of a manifest's fields other than ``sha256`` itself, as canonical JSON (sorted keys)."""
    fields = {key: value for key, value in manifest.items() if key != "sha256"}
    text = json.dumps(fields, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return "sha256:" + hashlib.sha256(text.encode()).hexdigest()


def write_bundle(path: str | Path, manifest: Mapping[str, Any], files: Mapping[str, bytes]) -> Path:
    """Write a bundle directory atomically: ``files`` plus the manifest, which lists their hashes and its own.

    An existing ``path`` is replaced only if it is itself a bundle.
    """
    document = dict(manifest)
    document["files"] = {name: file_entry(data) for name, data in sorted(files.items())}
    document["sha256"] = manifest_digest(document)
    contents = dict(files)
    contents[MANIFEST] = (json.dumps(document, indent=2, sort_keys=False) + "\n").encode()
    return atomic_directory(path, contents, replaceable=_is_bundle, what=f"WVF bundle (no {MANIFEST})")


def read_file(root: Path, fields: Fields, name: str) -> bytes:
    """The bytes of a bundle file, checked against the manifest's ``files`` entry."""
    entry = fields.sub("files")
    if name not in entry.data:
        raise entry.fail(name, "missing")
    expected = entry.sub(name)
    path = root / name
    if not path.is_file():
        raise FormatError(f"{name} is missing", file=str(root))
    size = expected.data.get("bytes")
    if not isinstance(size, int) or path.stat().st_size != size:  # before reading: a huge file is never read
        raise FormatError(
            f"{name} does not match the manifest: it is {path.stat().st_size:,} bytes, the manifest says {size!r} "
            "(truncated or modified)",
            file=str(root),
            hint="regenerate the bundle with smc train",
        )
    data = path.read_bytes()
    if file_entry(data) != {"sha256": expected.data.get("sha256"), "bytes": expected.data.get("bytes")}:
        raise FormatError(
            f"{name} does not match its sha256 in the manifest (truncated or modified)",
            file=str(root),
            hint="regenerate the bundle with smc train",
        )
    return data


def _read_npz(
    data: bytes, name: str, where: str, shapes: Mapping[str, tuple[int, ...]] | None = None
) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz``, each header checked before its data is decompressed.

    An array larger than :data:`smc.limits.MAX_TABLE_BYTES`, or (with
    ``shapes``) of another shape than expected, is refused from its header,
    so a small file that would inflate to gigabytes is never inflated.
    """
    arrays = {}
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            for member in archive.namelist():
                key = member.removesuffix(".npy")
                with archive.open(member) as stream:
                    version = np.lib.format.read_magic(stream)
                    read_header = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
                    shape, _, dtype = read_header(stream)
                    if shapes is not None and key in shapes and tuple(shape) != shapes[key]:
                        raise FormatError(
                            f"array {key} has shape {tuple(shape)}, expected {shapes[key]} "
                            "(states, violated sets, goals, actions + terminate)",
                            file=where,
                        )
                    if int(np.prod(shape, dtype=object)) * dtype.itemsize > MAX_TABLE_BYTES:
                        raise FormatError(f"{name}: array {key} of shape {tuple(shape)} is too large to load", file=where)
                with archive.open(member) as stream:
                    arrays[key] = np.lib.format.read_array(stream, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, lzma.LZMAError) as error:
        raise FormatError(f"{name} is not a readable .npz archive: {error}", file=where) from None
    return arrays


def _fingerprint(fields: Fields) -> EnvFingerprint:
    env = fields.sub("env")
    fingerprint = EnvFingerprint(
        env.get("id", str), env.get("observation_space", str), env.get("action_space", str), env.names("propositions")
    )
    if fingerprint.digest != env.get("fingerprint", str):
        raise env.fail("fingerprint", "does not match its id, spaces and propositions (modified)")
    return fingerprint


def _read_goals(fields: Fields, constraints: tuple[str, ...]) -> tuple[Goal, ...]:
    """The goal list, from ``goals`` (label goals) or ``goal_states`` (state goals); see the module table."""
    kind = fields.get("goal_kind", str, optional=True) or "labels"
    if kind == "states":
        labelled: list[tuple[int, frozenset[str]]] = []
        for _, _, entry in fields.items("goal_states"):
            if entry is None or set(entry.data) != {"state", "labels"}:
                raise fields.fail("goal_states", "expected objects with exactly 'state' and 'labels'")
            state = entry.get("state", int)
            if state < 0 or (labelled and state <= labelled[-1][0]):
                raise entry.fail("state", "goal states must be non-negative and ascending")
            labelled.append((state, frozenset(entry.names("labels"))))
        return ConstraintSpace(constraints).state_goals_of(labelled)
    if kind != "labels":
        raise fields.fail("goal_kind", f"expected 'labels' or 'states', got {kind!r}")
    goals = []
    for index, value, _ in fields.items("goals"):
        try:
            goal = Goal.from_json(value, f"goals[{index}]")
        except FormatError as error:
            raise FormatError(error.message, file=fields.file) from None
        if goal.state is not None:
            raise fields.fail("goals", f"goal {index} names a state; state goals belong in goal_states")
        goals.append(goal)
    return tuple(goals)


def read_common(fields: Fields, fingerprint: EnvFingerprint) -> dict[str, Any]:
    """The shared manifest fields, checked, as keyword arguments for a primitives type."""
    if fields.names("propositions") != fingerprint.propositions:
        raise fields.fail("propositions", "differ from env.propositions")
    constraints = fields.names("constraints")
    if len(constraints) > MAX_CONSTRAINTS:
        raise fields.fail("constraints", f"at most {MAX_CONSTRAINTS} constraints are supported, got {len(constraints)}")
    goals = _read_goals(fields, constraints)
    rewards = fields.get("rewards", dict)
    if rewards != {"r_max": R_MAX, "r_min": R_MIN, "penalty": PENALTY}:
        raise fields.fail("rewards", f"{rewards} differ from this smc's r_max={R_MAX}, r_min={R_MIN}, penalty={PENALTY}")
    fields.get("smc_version", str)
    common: dict[str, Any] = {
        "goals": goals,
        "constraints": constraints,
        "gamma": fields.get("gamma", float),
        "env": fingerprint,
        "method": fields.get("method", str),
        "steps": fields.get("steps", int),
        "steps_requested": fields.get("steps_requested", int),
        "iterations": fields.get("iterations", int, optional=True),
        "seed": fields.get("seed", int, optional=True),
        "partial": fields.get("partial", bool),
        "hyperparameters": fields.get("hyperparameters", dict),
    }
    for name in ("steps", "steps_requested", "iterations"):  # counts: what --resume continues from
        if (common[name] or 0) < 0:
            raise fields.fail(name, "must be non-negative")
    return common


# -- the tabular kind -----------------------------------------------------------


def save_bundle(
    primitives: Primitives,
    path: str | Path,
    *,
    learner_state: Mapping[str, np.ndarray] | None = None,
) -> Path:
    """Write tabular ``primitives`` as the bundle directory ``path``, atomically.

    Readers see the old bundle or the new one, never a mix (see
    :func:`smc.fileio.atomic_directory`); an existing ``path`` is replaced
    only if it is itself a bundle.

    Args:
        primitives: what to write.
        path: the bundle directory (conventionally ``NAME.wvf``).
        learner_state: extra arrays for ``--resume`` (written as ``learner.npz``).
    """
    check_bundle_target(path)
    files = {ARRAYS: npz_bytes({"q_max": primitives.q_max, "q_min": primitives.q_min})}
    if learner_state is not None:
        files[LEARNER] = npz_bytes(learner_state)
    manifest = common_manifest(primitives, SCHEMA)
    manifest["actions"] = {"env": primitives.n_actions, "terminate": primitives.terminate_action}
    manifest["arrays"] = {
        name: {"shape": list(array.shape), "dtype": "float32", "sha256": array_digest(array)}
        for name, array in (("q_max", primitives.q_max), ("q_min", primitives.q_min))
    }
    return write_bundle(path, manifest, files)


def _discrete(space: str, fields: Fields) -> int:
    try:
        return int(space.removeprefix("Discrete(").removesuffix(")"))
    except ValueError:
        raise fields.fail("env", "a tabular bundle's spaces must both be Discrete(n)") from None


def read_tabular(root: Path, fields: Fields, fingerprint: EnvFingerprint) -> Primitives:
    """Read the tabular kind (``smc.wvf-bundle/1`` or ``/2``): arrays checked by hash, shape and dtype."""
    version = check_schema(fields, SCHEMA.split("/")[0], int(SCHEMA.split("/")[1]))
    if version == 1 and "goal_kind" in fields.data:
        raise fields.fail("goal_kind", "is not a field of smc.wvf-bundle/1 (label goals only)")
    if version >= 2:
        fields.get("goal_kind", str)
    common = read_common(fields, fingerprint)
    if common["method"] not in METHODS:
        raise fields.fail("method", f"must be one of {', '.join(METHODS)}, got {common['method']!r}")
    arrays_json = fields.sub("arrays")
    if set(arrays_json.data) != set(ARRAY_NAMES):
        raise fields.fail("arrays", f"must list exactly q_max and q_min in {ARRAYS}")
    where = str(root)
    n_states, n_env_actions = _discrete(fingerprint.observation_space, fields), _discrete(fingerprint.action_space, fields)
    expected_shape = (n_states, 1 << len(common["constraints"]), len(common["goals"]), n_env_actions + 1)
    if fields.get("actions", dict) != {"env": n_env_actions, "terminate": n_env_actions}:
        raise fields.fail("actions", f"must be {{'env': {n_env_actions}, 'terminate': {n_env_actions}}}")
    for name in ARRAY_NAMES:
        recorded = arrays_json.sub(name).data.get("shape")
        if recorded != list(expected_shape):
            raise arrays_json.fail(
                name, f"shape {recorded} differs from the {list(expected_shape)} its env, constraints and goals make"
            )
    arrays = _read_npz(
        read_file(root, fields, ARRAYS), ARRAYS, where, shapes=dict.fromkeys(ARRAY_NAMES, expected_shape)
    )
    if set(arrays) != set(ARRAY_NAMES):
        found = ", ".join(sorted(arrays)) or "nothing"
        raise FormatError(f"{ARRAYS} must hold exactly q_max and q_min, found {found}", file=where)
    for name in ARRAY_NAMES:
        array, entry = arrays[name], arrays_json.sub(name)
        if array.dtype != np.float32 or entry.data.get("dtype") != "float32":
            raise FormatError(f"array {name} has dtype {array.dtype}, expected float32", file=where)
        if array_digest(array) != entry.data.get("sha256"):
            raise FormatError(f"array {name} does not match its sha256 in the manifest (modified)", file=where)
        if not np.all(np.isfinite(array)):
            raise FormatError(f"array {name} has non-finite values", file=where)
    try:
        return Primitives(q_max=arrays["q_max"], q_min=arrays["q_min"], **common)
    except InputError as error:
        raise FormatError(error.message, file=where) from None


def read_manifest(root: Path) -> Fields:
    """A bundle directory's manifest, checked against its own ``sha256`` before any field is trusted.

    Every manifest must carry its seal, version 1 tabular ones included: a
    manifest without one could have any field edited unnoticed.

    Raises:
        FormatError: the manifest is missing, malformed, or was edited.
    """
    where = str(root)
    if not (root / MANIFEST).is_file():
        raise FormatError(f"{MANIFEST} is missing", file=where)
    fields = Fields(read_document(root / MANIFEST), where)
    if "sha256" not in fields.data:
        # Without its seal nothing shows whether method, steps, partial or gamma were edited,
        # so an unsealed manifest (version 1 as smc wrote it before the seal) is never read.
        raise FormatError(
            f"{MANIFEST} has no sha256: an unsealed manifest's fields cannot be checked for edits",
            file=where,
            hint="regenerate the bundle with smc train (this smc writes sealed manifests)",
        )
    recorded = fields.get("sha256", str)
    try:
        digest = manifest_digest(fields.data)
    except ValueError:  # NaN or infinity in a field: not something smc writes
        raise fields.fail("sha256", "does not match the manifest's fields (the manifest was edited)") from None
    if recorded != digest:
        raise FormatError(
            f"{MANIFEST} does not match its sha256: a field was edited (the manifest's meaning is covered by its hash)",
            file=where,
            hint="regenerate the bundle with smc train, or smc train --resume to continue it",
        )
    return fields


def read_learner_state(path: str | Path) -> dict[str, np.ndarray]:
    """The ``learner.npz`` arrays of a q-learning bundle, hash-checked (for ``--resume``)."""
    root = Path(path)
    manifest = read_manifest(root)
    if LEARNER not in manifest.sub("files").data:
        raise FormatError(f"{root} has no learner state to resume from (only q-learning bundles do)", file=str(root))
    return _read_npz(read_file(root, manifest, LEARNER), LEARNER, str(root))


# -- any kind -------------------------------------------------------------------


def _reader(family: str) -> Callable[[Path, Fields, EnvFingerprint], SkillPrimitives]:
    module, _, function = BUNDLE_KINDS[family].partition(":")
    reader: Callable[[Path, Fields, EnvFingerprint], SkillPrimitives] = getattr(importlib.import_module(module), function)
    return reader


def load_bundle(path: str | Path, env: gymnasium.Env | None = None) -> SkillPrimitives:
    """Read and validate the bundle directory ``path``, of whichever kind its manifest says.

    Args:
        path: a ``NAME.wvf`` directory written by :func:`save_bundle` (or
            another kind's writer).
        env: when given, the bundle's env fingerprint (id, spaces,
            propositions) must match this env's.

    Raises:
        FormatError: unknown schema, a missing or mistyped field, a file or
            array whose sha256 does not match (truncation, tampering), an
            array of the wrong shape or dtype, a bundle for another env, or
            state goals labelled otherwise than the env's model labels them.
        InputError: ``path`` does not exist.
    """
    root = Path(path)
    where = str(root)
    if not root.exists():
        raise InputError(f"bundle {root} does not exist")
    if not root.is_dir():
        raise FormatError(f"{root} is not a bundle directory (expected NAME.wvf/ with {MANIFEST})", file=where)
    fields = read_manifest(root)
    data = fields.data
    family = kind_of(data)
    if family not in BUNDLE_KINDS:
        known = ", ".join(f"{kind}/N" for kind in BUNDLE_KINDS)
        raise fields.fail("schema", f"unsupported bundle schema {data.get('schema')!r}; this smc reads {known}")
    fingerprint = _fingerprint(fields)
    if env is not None:
        actual = fingerprint_of(env)
        differences = fingerprint.differences(actual)
        if differences:
            raise FormatError(
                f"bundle was trained on another env: {'; '.join(differences)}",
                file=where,
                hint=f"train one for this env: smc train --env {actual.env_id} -o NAME.wvf",
            )
    primitives = _reader(family)(root, fields, fingerprint)
    if env is not None:
        _check_goal_labels(primitives.goals, env, where)
    return primitives


def _check_goal_labels(goals: Sequence[Goal], env: gymnasium.Env, where: str) -> None:
    """Refuse state goals whose labels are not what the env's model shows in those states.

    A skill machine picks a state goal by its labels, so a goal labelled
    otherwise than its state is never the one chosen (or is chosen where it
    does not help): the bundle would run at 0% success with nothing said.
    The fingerprint cannot show this (a labeller over the same propositions
    has the same one). Envs without a tabular model say nothing per state,
    and their bundles are not checked.
    """
    model = model_of(env) if goals and goals[0].state is not None else None
    if model is None:
        return
    for goal in goals:
        assert goal.state is not None  # state goals throughout (read_common's goal list)
        if not goal.state < model.n_states:
            raise FormatError(f"goal state {goal.state} is not a state of the env (it has {model.n_states})", file=where)
        shown = model.labels[goal.state]
        if goal.labels != shown:
            raise FormatError(
                f"goal state {goal.state} is labelled {sorted(goal.labels)} in the bundle, but the env labels it "
                f"{sorted(shown)}",
                file=where,
                hint="the bundle was made with another labelling: regenerate it with smc train --goals states",
            )


# -- the bundles smc ships ------------------------------------------------------


def _bundles_directory() -> Path:
    return Path(str(resources.files("smc").joinpath("bundles")))


def shipped_bundles() -> dict[str, Path]:
    """The bundles this installation ships: built-in env short name -> ``smc/bundles/NAME.wvf``.

    The names come from the env registry (:data:`smc.envs.SHORT_NAMES`): a
    built-in env ships a bundle when its directory is installed.
    """
    directory = _bundles_directory()
    return {name: directory / f"{name}.wvf" for name in SHORT_NAMES if _is_bundle(directory / f"{name}.wvf")}


def default_bundle(env: str) -> Path:
    """The shipped bundle for a built-in env, by short name or Gymnasium id.

    Raises:
        InputError: no bundle ships for ``env``.
    """
    shipped = shipped_bundles()
    short = short_name_of(env)
    if short is None or short not in shipped:
        raise InputError(
            f"no shipped bundle for env {env!r} (shipped: {', '.join(shipped)})",
            hint=f"train one: smc train --env {env} -o NAME.wvf, then pass --bundle NAME.wvf",
        )
    return shipped[short]
