"""Skill primitives in memory (:class:`Primitives`) and on disk (WVF bundles).

## Arrays

``q_max`` and ``q_min`` are float32 arrays of shape ``(S, K, G, A + 1)``:

* ``S``: the env's states (its ``Discrete`` observation is the index);
* ``K = 2**len(constraints)``: the violated-constraint index ``c`` (bit ``i``
  set: ``constraints[i]`` changed during the stage);
* ``G``: the goals, in the order of :attr:`Primitives.goals` (sorted by
  (sorted labels, sorted violated), see :func:`~smc.skills.goals.order_goals`);
* ``A + 1``: the env's ``A`` actions, then the terminate action (index ``A``).

``q_max[s, c, g, a]`` is the optimal extended-reward value of doing ``a`` in
``(s, c)`` when ending at goal ``g`` pays ``R_MAX`` = 1 and ending at any
other goal pays the penalty -1; ``q_min`` is the same with ``R_MIN`` = 0 at
``g``. float32 keeps bundles half the size of float64 and is exact enough:
values are sums of powers of gamma, and the comparisons that matter (which
action is greedy) are between values a factor gamma apart.

## Bundle directory ``NAME.wvf/``

``manifest.json`` (schema ``smc.wvf-bundle/1``) says what the arrays are and
where they came from; ``arrays.npz`` holds ``q_max`` and ``q_min`` (zip
members LZMA-compressed, with fixed timestamps so the same training run gives
the same bytes; read with ``allow_pickle=False``); q-learning bundles also carry
``learner.npz``, the learner's full state for ``smc train --resume``. The
manifest fields:

======================  ====================================================
``schema``              ``"smc.wvf-bundle/1"``
``smc_version``         the smc that wrote it
``env``                 ``id``, ``observation_space``, ``action_space``,
                        ``propositions`` and ``fingerprint`` (sha256 of those)
``propositions``        the env's propositions, in order
``constraints``         the constraints ``C``, in bit order
``goals``               the goal list: ``[{"labels": [...], "violated": [...]}]``
``gamma``               discount factor
``rewards``             ``r_max``, ``r_min``, ``penalty``
``actions``             ``env`` (``A``) and ``terminate`` (its index, ``A``)
``method``              ``"q-learning"`` or ``"value-iteration"``
``steps``               env steps of experience used (0 for value iteration)
``steps_requested``     the budget asked for (differs from ``steps`` if partial)
``iterations``          value-iteration sweeps (``null`` for q-learning)
``seed``                the learner's seed (``null`` for value iteration)
``partial``             true when training was interrupted or this is a
                        checkpoint; the values are valid but not final
``hyperparameters``     the learner's settings
``arrays``              per array: ``shape``, ``dtype``, ``sha256`` of its
                        C-order bytes
``files``               per file: ``sha256`` and ``bytes``
======================  ====================================================

:func:`load_bundle` checks all of it (schema, hashes, shapes, dtype, goal
names, and the env fingerprint when given an env) before returning anything.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import lzma
import os
import shutil
import tempfile
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from smc._version import __version__
from smc.errors import FormatError, InputError
from smc.skills.goals import PENALTY, R_MAX, R_MIN, ConstraintSpace, Goal, order_goals

__all__ = [
    "SCHEMA",
    "SHIPPED_BUNDLES",
    "EnvFingerprint",
    "Primitives",
    "default_bundle",
    "fingerprint_of",
    "load_bundle",
    "read_learner_state",
    "save_bundle",
]

#: The schema name and version this smc writes and reads.
SCHEMA = "smc.wvf-bundle/1"

MANIFEST = "manifest.json"
ARRAYS = "arrays.npz"
LEARNER = "learner.npz"
METHODS = ("q-learning", "value-iteration")
ARRAY_NAMES = ("q_max", "q_min")

#: Shipped bundles: short env name -> (env id, directory under smc/bundles).
SHIPPED_BUNDLES: dict[str, tuple[str, str]] = {
    "office": ("smc/Office-v0", "office.wvf"),
    "office-long": ("smc/OfficeLong-v0", "office-long.wvf"),
    "office-sink": ("smc/OfficeSink-v0", "office-sink.wvf"),
    "four-rooms": ("smc/FourRooms-v0", "four-rooms.wvf"),
    "frozen-lake": ("FrozenLake-v1", "frozen-lake.wvf"),
}


@dataclass(frozen=True)
class EnvFingerprint:
    """What identifies the env a bundle belongs to.

    Attributes:
        env_id: the Gymnasium id (``env.spec.id``), or the class name.
        observation_space: ``str`` of the observation space, e.g. ``Discrete(108)``.
        action_space: ``str`` of the action space, e.g. ``Discrete(4)``.
        propositions: the env's ordered propositions.
    """

    env_id: str
    observation_space: str
    action_space: str
    propositions: tuple[str, ...]

    @property
    def digest(self) -> str:
        """``sha256:`` of the canonical JSON of the four fields."""
        text = json.dumps(
            [self.env_id, self.observation_space, self.action_space, list(self.propositions)],
            separators=(",", ":"),
        )
        return "sha256:" + hashlib.sha256(text.encode()).hexdigest()

    def differences(self, other: EnvFingerprint) -> list[str]:
        """Human-readable ``field: mine != theirs`` lines, empty when equal."""
        lines = []
        for name in ("env_id", "observation_space", "action_space", "propositions"):
            mine, theirs = getattr(self, name), getattr(other, name)
            if mine != theirs:
                show = (lambda v: ",".join(v)) if name == "propositions" else str
                lines.append(f"{name.replace('_', ' ')} {show(mine)!s} (bundle) != {show(theirs)!s} (env)")
        return lines

    def to_json(self) -> dict[str, Any]:
        return {
            "id": self.env_id,
            "observation_space": self.observation_space,
            "action_space": self.action_space,
            "propositions": list(self.propositions),
            "fingerprint": self.digest,
        }


def fingerprint_of(env: gymnasium.Env) -> EnvFingerprint:
    """The :class:`EnvFingerprint` of a (possibly wrapped) labelled env."""
    from smc.envs.model import propositions_of

    propositions = propositions_of(env)
    if propositions is None:
        raise InputError(
            "the env declares no propositions",
            hint="wrap it with smc.envs.Labelled(env, labeller, propositions) or use --labeller",
        )
    spec = env.spec
    env_id = spec.id if spec is not None else type(env.unwrapped).__name__
    return EnvFingerprint(env_id, str(env.observation_space), str(env.action_space), tuple(propositions))


@dataclass(frozen=True, eq=False)
class Primitives:
    """The two world value functions every skill of an env is composed from.

    Attributes:
        q_max: float32 ``(S, K, G, A + 1)``, every goal desirable (see module docstring).
        q_min: float32, same shape, no goal desirable.
        goals: the goal list, in bundle order; index ``g`` of the arrays.
        constraints: the constraints ``C``, in bit order.
        gamma: discount factor the values were computed with.
        env: the fingerprint of the env they belong to.
        method: ``"q-learning"`` or ``"value-iteration"``.
        steps: env steps of experience used (0 for value iteration).
        steps_requested: the training budget asked for.
        iterations: value-iteration sweeps, if that made them.
        seed: the learner's seed, if any.
        partial: training stopped before ``steps_requested``, or a checkpoint.
        hyperparameters: the learner's settings, as plain JSON values.
    """

    q_max: np.ndarray
    q_min: np.ndarray
    goals: tuple[Goal, ...]
    constraints: tuple[str, ...]
    gamma: float
    env: EnvFingerprint
    method: str
    steps: int = 0
    steps_requested: int = 0
    iterations: int | None = None
    seed: int | None = None
    partial: bool = False
    hyperparameters: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = []
        for name in ARRAY_NAMES:
            array = np.ascontiguousarray(getattr(self, name), dtype=np.float32)
            if array is getattr(self, name) and array.flags.writeable:
                array = array.copy()
            array.setflags(write=False)
            arrays.append(array)
        q_max, q_min = arrays
        space = ConstraintSpace(tuple(self.constraints))
        if q_max.ndim != 4 or q_max.shape != q_min.shape:
            raise InputError(f"q_max and q_min must share a 4-d shape (S, K, G, A+1), got {q_max.shape} and {q_min.shape}")
        _, n_violated, n_goals, n_actions = q_max.shape
        if n_violated != space.size:
            raise InputError(f"{len(self.constraints)} constraints need {space.size} violated sets, arrays have {n_violated}")
        if n_goals != len(self.goals):
            raise InputError(f"arrays have {n_goals} goals, the goal list {len(self.goals)}")
        if order_goals(self.goals) != tuple(self.goals):
            raise InputError("goals must be distinct and in bundle order (sorted labels, then sorted violated)")
        known, chosen = frozenset(self.env.propositions), frozenset(self.constraints)
        for goal in self.goals:
            if not goal.labels <= known or not goal.violated <= chosen:
                raise InputError(f"goal {goal} names something that is not a proposition or constraint")
        if not chosen <= known:
            raise InputError(f"constraint {min(chosen - known)!r} is not a proposition of the env")
        if n_actions < 2:
            raise InputError("arrays need at least one env action plus the terminate action")
        if not 0.0 < self.gamma < 1.0:
            raise InputError(f"gamma must be strictly between 0 and 1, got {self.gamma}")
        if self.method not in METHODS:
            raise InputError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        object.__setattr__(self, "q_max", q_max)
        object.__setattr__(self, "q_min", q_min)
        object.__setattr__(self, "goals", tuple(self.goals))
        object.__setattr__(self, "constraints", tuple(self.constraints))
        object.__setattr__(self, "hyperparameters", dict(self.hyperparameters))

    # -- shape ----------------------------------------------------------------

    @property
    def propositions(self) -> tuple[str, ...]:
        """The env's propositions (goal labels are drawn from these)."""
        return self.env.propositions

    @property
    def space(self) -> ConstraintSpace:
        """The violated-set bit masks of :attr:`constraints`."""
        return ConstraintSpace(self.constraints)

    @property
    def n_states(self) -> int:
        return self.q_max.shape[0]

    @property
    def n_violated(self) -> int:
        return self.q_max.shape[1]

    @property
    def n_goals(self) -> int:
        return self.q_max.shape[2]

    @property
    def n_actions(self) -> int:
        """``A``: the env's actions (the arrays have one more column, terminate)."""
        return self.q_max.shape[3] - 1

    @property
    def terminate_action(self) -> int:
        """The column of the terminate action (``A``)."""
        return self.q_max.shape[3] - 1

    tabular = True
    """These primitives are tables indexed by the observation (the executor precomputes actions)."""

    def values(self, observation: int, violated: int) -> tuple[np.ndarray, np.ndarray]:
        """``(q_max, q_min)`` at ``(observation, violated)``, each of shape ``(G, A + 1)``."""
        return self.q_max[observation, violated], self.q_min[observation, violated]

    def replace(self, **changes: Any) -> Primitives:
        """A copy with some fields changed."""
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        fields.update(changes)
        return Primitives(**fields)

    def manifest(self) -> dict[str, Any]:
        """The manifest fields that describe these primitives (no file hashes)."""
        return {
            "schema": SCHEMA,
            "smc_version": __version__,
            "env": self.env.to_json(),
            "propositions": list(self.propositions),
            "constraints": list(self.constraints),
            "goals": [g.to_json() for g in self.goals],
            "gamma": self.gamma,
            "rewards": {"r_max": R_MAX, "r_min": R_MIN, "penalty": PENALTY},
            "actions": {"env": self.n_actions, "terminate": self.terminate_action},
            "method": self.method,
            "steps": int(self.steps),
            "steps_requested": int(self.steps_requested),
            "iterations": self.iterations,
            "seed": self.seed,
            "partial": bool(self.partial),
            "hyperparameters": dict(self.hyperparameters),
        }


# -- writing ------------------------------------------------------------------


def _array_digest(array: np.ndarray) -> str:
    return "sha256:" + hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def _npz_bytes(arrays: Mapping[str, np.ndarray]) -> bytes:
    """An ``.npz`` whose bytes depend only on the arrays (fixed timestamps, fixed order)."""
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


def _file_entry(data: bytes) -> dict[str, Any]:
    return {"sha256": "sha256:" + hashlib.sha256(data).hexdigest(), "bytes": len(data)}


def check_bundle_target(path: str | Path) -> Path:
    """Refuse a bundle path :func:`save_bundle` could not write, before any work is done.

    The parent directory must exist, and ``path`` must be absent or a bundle
    (a directory with a ``manifest.json``), which is then replaced.
    """
    target = Path(path)
    parent = target.parent if str(target.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"cannot write {target}: directory {parent} does not exist")
    if target.exists() and not (target.is_dir() and (target / MANIFEST).is_file()):
        raise InputError(f"cannot write {target}: it exists and is not a WVF bundle (no {MANIFEST})")
    return target


def save_bundle(
    primitives: Primitives,
    path: str | Path,
    *,
    learner_state: Mapping[str, np.ndarray] | None = None,
) -> Path:
    """Write ``primitives`` as the bundle directory ``path``, atomically.

    Everything is written into a temporary directory next to ``path`` and
    renamed into place, so readers see the old bundle or the new one, never a
    mix. An existing ``path`` is replaced only if it is itself a bundle (it
    has a ``manifest.json``); anything else there is refused.

    Args:
        primitives: what to write.
        path: the bundle directory (conventionally ``NAME.wvf``).
        learner_state: extra arrays for ``--resume`` (written as ``learner.npz``).
    """
    target = check_bundle_target(path)
    parent = target.parent
    files = {ARRAYS: _npz_bytes({"q_max": primitives.q_max, "q_min": primitives.q_min})}
    if learner_state is not None:
        files[LEARNER] = _npz_bytes(learner_state)
    manifest = primitives.manifest()
    manifest["arrays"] = {
        name: {
            "shape": list(getattr(primitives, name).shape),
            "dtype": "float32",
            "sha256": _array_digest(getattr(primitives, name)),
        }
        for name in ARRAY_NAMES
    }
    manifest["files"] = {name: _file_entry(data) for name, data in sorted(files.items())}
    files[MANIFEST] = (json.dumps(manifest, indent=2, sort_keys=False) + "\n").encode()

    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".tmp", dir=parent))
    old: Path | None = None
    try:
        for name, data in files.items():
            with open(staging / name, "wb") as handle:
                handle.write(data)
                handle.flush()
                os.fsync(handle.fileno())
        os.chmod(staging, 0o755)
        if target.exists():
            # A directory cannot be renamed over a non-empty one: move the old
            # bundle aside first; it is deleted only once the new one is in place.
            old = Path(tempfile.mkdtemp(prefix=f".{target.name}.", suffix=".old", dir=parent))
            os.rename(target, old / target.name)
        os.rename(staging, target)
    except BaseException:
        if old is not None and not target.exists():
            with contextlib.suppress(OSError):
                os.rename(old / target.name, target)
        shutil.rmtree(staging, ignore_errors=True)
        raise
    finally:
        # Never delete the previous bundle unless something valid is in place.
        if old is not None and target.exists():
            shutil.rmtree(old, ignore_errors=True)
    return target


# -- reading ------------------------------------------------------------------


def _field(manifest: Mapping[str, Any], name: str, kind: type | tuple[type, ...], where: str) -> Any:
    if name not in manifest:
        raise FormatError(f"manifest field {name!r} is missing", file=where)
    value = manifest[name]
    if isinstance(value, bool) and kind in (int, float, (int, float)):
        raise FormatError(f"manifest field {name!r} has the wrong type (expected a number)", file=where)
    if not isinstance(value, kind):
        expected = kind.__name__ if isinstance(kind, type) else " or ".join(k.__name__ for k in kind)
        raise FormatError(f"manifest field {name!r} has the wrong type (expected {expected})", file=where)
    return value


def _names(manifest: Mapping[str, Any], name: str, where: str) -> tuple[str, ...]:
    value = _field(manifest, name, list, where)
    if not all(isinstance(v, str) and v for v in value) or len(set(value)) != len(value):
        raise FormatError(f"manifest field {name!r} must be a list of distinct names", file=where)
    return tuple(value)


def _read_npz(path: Path, expected: Mapping[str, Any], where: str) -> dict[str, np.ndarray]:
    data = path.read_bytes()
    entry = expected
    if not isinstance(entry, Mapping):
        raise FormatError(f"manifest field 'files.{path.name}' must be an object with sha256 and bytes", file=where)
    if len(data) != entry.get("bytes") or "sha256:" + hashlib.sha256(data).hexdigest() != entry.get("sha256"):
        raise FormatError(
            f"{path.name} does not match its sha256 in the manifest (truncated or modified)",
            file=where,
            hint="regenerate the bundle with smc train",
        )
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as archive:
            return {name: archive[name] for name in archive.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, lzma.LZMAError) as error:
        raise FormatError(f"{path.name} is not a readable .npz archive: {error}", file=where) from None


def load_bundle(path: str | Path, env: gymnasium.Env | None = None) -> Primitives:
    """Read and validate the bundle directory ``path``.

    Args:
        path: a ``NAME.wvf`` directory written by :func:`save_bundle`.
        env: when given, the bundle's env fingerprint (id, spaces,
            propositions) must match this env's.

    Raises:
        FormatError: unknown schema, a missing or mistyped field, a file or
            array whose sha256 does not match (truncation, tampering), an
            array of the wrong shape or dtype, or a bundle for another env.
        InputError: ``path`` does not exist or is not a directory.
    """
    root = Path(path)
    where = str(root)
    if not root.exists():
        raise InputError(f"bundle {root} does not exist")
    if not root.is_dir():
        raise FormatError(f"{root} is not a bundle directory (expected NAME.wvf/ with {MANIFEST})", file=where)
    manifest_path = root / MANIFEST
    if not manifest_path.is_file():
        raise FormatError(f"{MANIFEST} is missing", file=where)
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        line = getattr(error, "lineno", None)
        raise FormatError(f"{MANIFEST} is not valid JSON: {getattr(error, 'msg', error)}", file=str(manifest_path), line=line) from None
    if not isinstance(manifest, dict):
        raise FormatError(f"{MANIFEST} must be a JSON object", file=where)
    schema = manifest.get("schema")
    if schema != SCHEMA:
        raise FormatError(
            f"unsupported bundle schema {schema!r}; this smc reads {SCHEMA!r}",
            file=where,
            hint="retrain with this version: smc train --env ENV -o PATH",
        )

    env_json = _field(manifest, "env", dict, where)
    for key, kind in (("id", str), ("observation_space", str), ("action_space", str), ("propositions", list), ("fingerprint", str)):
        if not isinstance(env_json.get(key), kind):
            raise FormatError(f"manifest field 'env.{key}' is missing or has the wrong type", file=where)
    fingerprint = EnvFingerprint(
        env_json["id"], env_json["observation_space"], env_json["action_space"], _names(env_json, "propositions", where)
    )
    if fingerprint.digest != env_json["fingerprint"]:
        raise FormatError("manifest env fingerprint does not match its id, spaces and propositions (modified)", file=where)
    propositions = _names(manifest, "propositions", where)
    if propositions != fingerprint.propositions:
        raise FormatError("manifest 'propositions' differ from 'env.propositions'", file=where)
    constraints = _names(manifest, "constraints", where)
    goals_json = _field(manifest, "goals", list, where)
    goals = tuple(Goal.from_json(g, f"goals[{i}]") for i, g in enumerate(goals_json))
    gamma = float(_field(manifest, "gamma", (int, float), where))
    rewards = _field(manifest, "rewards", dict, where)
    if rewards != {"r_max": R_MAX, "r_min": R_MIN, "penalty": PENALTY}:
        raise FormatError(f"manifest 'rewards' {rewards} differ from this smc's r_max={R_MAX}, r_min={R_MIN}, penalty={PENALTY}", file=where)
    method = _field(manifest, "method", str, where)
    steps = _field(manifest, "steps", int, where)
    steps_requested = _field(manifest, "steps_requested", int, where)
    partial = _field(manifest, "partial", bool, where)
    iterations = manifest.get("iterations")
    seed = manifest.get("seed")
    for name, value in (("iterations", iterations), ("seed", seed)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)):
            raise FormatError(f"manifest field {name!r} must be an integer or null", file=where)
    hyperparameters = _field(manifest, "hyperparameters", dict, where)
    actions = _field(manifest, "actions", dict, where)
    files = _field(manifest, "files", dict, where)
    arrays_json = _field(manifest, "arrays", dict, where)
    if set(arrays_json) != set(ARRAY_NAMES) or ARRAYS not in files:
        raise FormatError(f"manifest must list arrays q_max and q_min in {ARRAYS}", file=where)

    array_path = root / ARRAYS
    if not array_path.is_file():
        raise FormatError(f"{ARRAYS} is missing", file=where)
    arrays = _read_npz(array_path, files[ARRAYS], where)
    if set(arrays) != set(ARRAY_NAMES):
        raise FormatError(f"{ARRAYS} must hold exactly q_max and q_min, found {', '.join(sorted(arrays)) or 'nothing'}", file=where)
    n_violated = 1 << len(constraints)
    try:
        n_states = int(fingerprint.observation_space.removeprefix("Discrete(").removesuffix(")"))
        n_env_actions = int(fingerprint.action_space.removeprefix("Discrete(").removesuffix(")"))
    except ValueError:
        raise FormatError("bundle env spaces must both be Discrete(n)", file=where) from None
    expected_shape = (n_states, n_violated, len(goals), n_env_actions + 1)
    if actions != {"env": n_env_actions, "terminate": n_env_actions}:
        raise FormatError(f"manifest 'actions' must be {{'env': {n_env_actions}, 'terminate': {n_env_actions}}}", file=where)
    for name in ARRAY_NAMES:
        array, entry = arrays[name], arrays_json[name]
        if not isinstance(entry, dict):
            raise FormatError(f"manifest field 'arrays.{name}' must be an object", file=where)
        if array.dtype != np.float32 or entry.get("dtype") != "float32":
            raise FormatError(f"array {name} has dtype {array.dtype}, expected float32", file=where)
        if tuple(array.shape) != expected_shape or entry.get("shape") != list(expected_shape):
            raise FormatError(
                f"array {name} has shape {tuple(array.shape)}, expected {expected_shape} "
                "(states, violated sets, goals, actions + terminate)",
                file=where,
            )
        if _array_digest(array) != entry.get("sha256"):
            raise FormatError(f"array {name} does not match its sha256 in the manifest (modified)", file=where)
        if not np.all(np.isfinite(array)):
            raise FormatError(f"array {name} has non-finite values", file=where)
    if env is not None:
        actual = fingerprint_of(env)
        differences = fingerprint.differences(actual)
        if differences:
            raise FormatError(
                f"bundle was trained on another env: {'; '.join(differences)}",
                file=where,
                hint=f"train one for this env: smc train --env {actual.env_id} -o NAME.wvf",
            )
    try:
        return Primitives(
            q_max=arrays["q_max"],
            q_min=arrays["q_min"],
            goals=goals,
            constraints=constraints,
            gamma=gamma,
            env=fingerprint,
            method=method,
            steps=steps,
            steps_requested=steps_requested,
            iterations=iterations,
            seed=seed,
            partial=partial,
            hyperparameters=hyperparameters,
        )
    except InputError as error:
        raise FormatError(error.message, file=where) from None


def read_learner_state(path: str | Path) -> dict[str, np.ndarray]:
    """The ``learner.npz`` arrays of a q-learning bundle, hash-checked (for ``--resume``)."""
    root = Path(path)
    where = str(root)
    try:
        manifest = json.loads((root / MANIFEST).read_text(encoding="utf-8"))
        entry = manifest["files"][LEARNER]
    except (OSError, ValueError, KeyError, TypeError):
        raise FormatError(f"{root} has no learner state to resume from (only q-learning bundles do)", file=where) from None
    if not (root / LEARNER).is_file():
        raise FormatError(f"{LEARNER} is missing", file=where)
    return _read_npz(root / LEARNER, entry, where)


def default_bundle(env: str) -> Path:
    """The shipped bundle for a built-in env, by short name or Gymnasium id.

    Raises:
        InputError: no bundle ships for ``env``.
    """
    for short, (env_id, directory) in SHIPPED_BUNDLES.items():
        if env in (short, env_id):
            path = Path(str(resources.files("smc").joinpath("bundles", directory)))
            if not (path / MANIFEST).is_file():
                raise InputError(f"the shipped bundle for {env} is missing from this installation ({path})")
            return path
    known = ", ".join(SHIPPED_BUNDLES)
    raise InputError(
        f"no shipped bundle for env {env!r} (shipped: {known})",
        hint=f"train one: smc train --env {env} -o NAME.wvf, then pass --bundle NAME.wvf",
    )
