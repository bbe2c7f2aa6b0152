"""Running a benchmark grid: methods x experiments x seeds, resumable, on one machine or a Ray cluster.

The unit of work is one method on one experiment for a block of seeds
(:class:`Unit`): the block learns side by side, vectorised over its seeds
(:func:`smc.baselines.train`). Each seed's result depends only on its own
seed, so how the grid is cut into units and where the units run (in this
process, in ``--jobs`` worker processes via joblib, or on a Ray cluster)
never changes a number.

Every finished (method, experiment, seed) run is one file,
``OUT/runs/EXPERIMENT/METHOD/seed-N.json`` (:data:`RUN_SCHEMA`), written
atomically as soon as its unit returns. A later call skips the runs whose
file records the same settings, so an interrupted benchmark resumes where
it stopped; ``force`` runs everything again. A run file is read through the
document layer, without trust: one that does not add up (steps, rows and
tasks that disagree, a number that is not finite, a FIFO, a huge file) is
refused before any run, never summarised.

Everything a grid could be refused for is checked before its first unit
runs, so a bad folder, run file, ``jobs`` or Ray address never costs a run.
"""

from __future__ import annotations

import json
import math
import os
import socket
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, TypeVar, get_type_hints

import numpy as np

from smc.baselines import LearningConfig, fixed_curves, train
from smc.bench.folder import check_results_directory, check_run_files, run_path
from smc.bench.methods import experiment_context, method
from smc.bench.suites import suite
from smc.documents import Fields, check_schema, read_document
from smc.errors import FormatError, InputError
from smc.fileio import atomic_writer
from smc.limits import MAX_JOBS, check_range

__all__ = [
    "BACKENDS",
    "RAY_PROBE_SECONDS",
    "RUN_SCHEMA",
    "BenchConfig",
    "Run",
    "Unit",
    "load_runs",
    "pending_units",
    "ray_address",
    "run_grid",
    "run_unit",
    "skipped",
]

#: The schema of one run's file.
RUN_SCHEMA = "smc.bench-run/1"

#: Where units can run.
BACKENDS = ("local", "ray")

#: How long a Ray cluster's address gets to accept a connection before it is called unreachable.
RAY_PROBE_SECONDS = 3.0


@dataclass(frozen=True)
class BenchConfig:
    """A benchmark grid: which suite, experiments, methods and seeds, with which hyper-parameters."""

    suite: str
    experiments: tuple[str, ...]
    methods: tuple[str, ...]
    seeds: tuple[int, ...]
    learning: LearningConfig = LearningConfig()

    def __post_init__(self) -> None:
        chosen = suite(self.suite)
        for name in self.experiments:
            chosen.experiment(name)
        for name in self.methods:
            method(name)
        for what, values in (("experiments", self.experiments), ("methods", self.methods), ("seeds", self.seeds)):
            if not values:
                raise InputError(f"the benchmark needs at least one of its {what}")
            if len(set(values)) != len(values):
                raise InputError(f"{what} repeat a name: {', '.join(map(str, values))}")
        if any(s < 0 for s in self.seeds):
            raise InputError("seeds must be non-negative")


@dataclass(frozen=True)
class Unit:
    """One method on one experiment for a block of seeds: what a worker runs."""

    suite: str
    experiment: str
    method: str
    seeds: tuple[int, ...]
    learning: LearningConfig


@dataclass(frozen=True)
class Run:
    """The learning curve of one (method, experiment, seed).

    Attributes:
        suite, experiment, method, seed: what ran.
        tasks: the experiment's task names.
        steps: ``(E,)`` the evaluated step counts.
        returns: ``(E, T)`` mean discounted return over the start states, per task.
        success: ``(E, T)`` success rate of the evaluation episodes.
        optimum: ``(T,)`` each task's optimal mean return.
        seconds: this run's share of its unit's wall time.
        learning: the hyper-parameters.
        bundle: the bundle the skill machines ran on.
        cpu_seconds: this run's share of its unit's CPU time (what a shared
            machine's load does not inflate); older files lack it.
    """

    suite: str
    experiment: str
    method: str
    seed: int
    tasks: tuple[str, ...]
    steps: tuple[int, ...]
    returns: tuple[tuple[float, ...], ...]
    success: tuple[tuple[float, ...], ...]
    optimum: tuple[float, ...]
    seconds: float
    learning: LearningConfig
    bundle: str
    cpu_seconds: float | None = None

    def normalised(self) -> np.ndarray:
        """``(E,)``: per evaluation, the mean over tasks of return / optimum (the curve that is plotted)."""
        returns, optimum = np.array(self.returns), np.array(self.optimum)
        ratio = np.divide(returns, optimum, out=np.zeros_like(returns), where=optimum > 0)
        return ratio.mean(axis=1)

    def settings(self) -> dict[str, Any]:
        """What must match for a stored run to count as this run."""
        return {"suite": self.suite, "experiment": self.experiment, "method": self.method, "seed": self.seed,
                "learning": asdict(self.learning)}

    def to_json(self) -> dict[str, Any]:
        return {"schema": RUN_SCHEMA, **self.settings(), "tasks": list(self.tasks), "steps": list(self.steps),
                "returns": [list(r) for r in self.returns], "success": [list(r) for r in self.success],
                "optimum": list(self.optimum), "seconds": self.seconds, "cpu_seconds": self.cpu_seconds,
                "bundle": self.bundle}

    @classmethod
    def from_json(cls, data: Any, file: str) -> Run:
        """Read a run file's document, refusing one whose numbers do not add up.

        Its steps must rise from 0, ``returns`` and ``success`` hold one row
        per step of one value per task, every number is finite (``NaN``,
        ``Infinity`` and ``1e999`` are not), success rates lie in [0, 1].

        Raises:
            FormatError: naming the file and the field.
        """
        fields = Fields(data, file)
        check_schema(fields, RUN_SCHEMA.split("/")[0], int(RUN_SCHEMA.split("/")[1]))
        tasks = fields.names("tasks")
        steps = fields.convert("steps", _step_counts)
        seed = fields.get("seed", int)
        if seed < 0:
            raise fields.fail("seed", f"expected a non-negative integer, got {seed}")
        return cls(
            suite=fields.get("suite", str), experiment=fields.get("experiment", str), method=fields.get("method", str),
            seed=seed, tasks=tasks, steps=steps,
            returns=fields.convert("returns", lambda v: _table(v, len(steps), len(tasks))),
            success=fields.convert("success", lambda v: _table(v, len(steps), len(tasks), low=0.0, high=1.0)),
            optimum=fields.convert("optimum", lambda v: _row(v, len(tasks))),
            seconds=fields.convert("seconds", lambda v: _finite(v, low=0.0)),
            learning=_learning(fields.sub("learning")), bundle=fields.get("bundle", str),
            cpu_seconds=fields.convert("cpu_seconds", lambda v: _finite(v, low=0.0), optional=True),
        )


def _finite(value: Any, *, low: float | None = None, high: float | None = None) -> float:
    """A JSON number that is finite (and within ``low .. high``), as a float (for :meth:`Fields.convert`)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected a number, got {type(value).__name__}")
    try:
        number = float(value)
    except OverflowError:  # an integer with hundreds of digits
        raise ValueError("expected a finite number, got an integer too large for one") from None
    if not math.isfinite(number):
        raise ValueError(f"expected a finite number, got {number}")
    if (low is not None and number < low) or (high is not None and number > high):
        bounds = f"at least {low}" if high is None else f"from {low} to {high}"
        raise ValueError(f"expected a number {bounds}, got {number}")
    return number


_Entry = TypeVar("_Entry")


def _each(value: Any, length: int, what: str, item: str, read: Callable[[Any], _Entry]) -> tuple[_Entry, ...]:
    """``length`` entries (``what``), each read by ``read``; an entry's error names it (``item`` and its index)."""
    if not isinstance(value, list) or len(value) != length:
        got = f"{len(value)}" if isinstance(value, list) else type(value).__name__
        raise ValueError(f"expected one {what} ({length}), got {got}")
    entries = []
    for index, entry in enumerate(value):
        try:
            entries.append(read(entry))
        except ValueError as error:
            raise ValueError(f"{item} {index}: {error}") from None
    return tuple(entries)


def _row(value: Any, length: int, *, low: float | None = None, high: float | None = None) -> tuple[float, ...]:
    """``length`` finite numbers (one per task), within ``low .. high``."""
    return _each(value, length, "number per task", "task", lambda number: _finite(number, low=low, high=high))


def _table(
    value: Any, rows: int, columns: int, *, low: float | None = None, high: float | None = None
) -> tuple[tuple[float, ...], ...]:
    """``rows`` rows (one per evaluated step) of ``columns`` finite numbers (one per task)."""
    return _each(value, rows, "row per evaluated step", "row", lambda row: _row(row, columns, low=low, high=high))


def _step_counts(value: Any) -> tuple[int, ...]:
    """The evaluated step counts: non-negative integers, rising, starting at 0."""
    if not isinstance(value, list) or not value:
        raise ValueError("expected a non-empty list of step counts")
    if not all(isinstance(s, int) and not isinstance(s, bool) for s in value):
        raise ValueError("expected integers")
    if value[0] != 0 or any(b <= a for a, b in zip(value, value[1:])):
        raise ValueError("expected step counts rising from 0")
    return tuple(value)


def _learning(fields: Fields) -> LearningConfig:
    """The hyper-parameters of a run file: every :class:`LearningConfig` field, of its type, nothing else."""
    hints = get_type_hints(LearningConfig)
    unknown = sorted(set(fields.data) - set(hints))
    if unknown:
        raise fields.fail(unknown[0], "not a learning setting")
    values: dict[str, Any] = {
        name: fields.get(name, hint) if hint in (int, float, str) else fields.get(name, float, optional=True)
        for name, hint in hints.items()
    }
    try:
        return LearningConfig(**values)
    except InputError as error:
        raise FormatError(f"{fields.path}: {error.message}", file=fields.file) from None


def run_unit(unit: Unit) -> list[Run]:
    """Run one unit and return one :class:`Run` per seed (what workers execute)."""
    context = experiment_context(unit.suite, unit.experiment, unit.learning.start)
    product = context.product
    chosen = method(unit.method)
    began, began_cpu = time.perf_counter(), time.process_time()
    if chosen.policy is not None:
        curves = fixed_curves(chosen.policy(context), product, unit.seeds, unit.learning)
    else:
        assert chosen.build is not None
        curves = train(chosen.build(context, len(unit.seeds), unit.learning), product, unit.seeds, unit.learning)
    steps, returns, success = curves.steps, curves.returns, curves.success
    seconds = (time.perf_counter() - began) / len(unit.seeds)
    cpu_seconds = (time.process_time() - began_cpu) / len(unit.seeds)
    return [
        Run(
            suite=unit.suite, experiment=unit.experiment, method=unit.method, seed=seed, tasks=product.names,
            steps=tuple(int(s) for s in steps), returns=tuple(tuple(map(float, r)) for r in returns[i]),
            success=tuple(tuple(map(float, r)) for r in success[i]), optimum=tuple(map(float, product.optimum)),
            seconds=seconds, learning=unit.learning, bundle=context.bundle, cpu_seconds=cpu_seconds,
        )
        for i, seed in enumerate(unit.seeds)
    ]


def _older_settings(document: Any) -> bool:
    """Whether a run file predates a learning setting (it lacks one): stale, whatever the setting's default now."""
    learning = document.get("learning") if isinstance(document, dict) else None
    return isinstance(learning, dict) and not set(get_type_hints(LearningConfig)) <= set(learning)


def _stored(config: BenchConfig, out: Path, experiment: str, method_name: str, seed: int) -> Run | None:
    """The stored run of one (experiment, method, seed) of ``config``: None when there is none, or it has other settings.

    A run made with other settings, or before one of today's settings
    existed, is stale and runs again; a run file that is not one (not a
    regular file, too large, malformed, or whose tasks or steps are not its
    experiment's and settings') is refused, never summarised.

    Raises:
        InputError: the run file is refused, naming it and the field.
    """
    path = run_path(out, experiment, method_name, seed)
    if not os.path.lexists(path):
        return None
    try:
        document = read_document(path, regular=True)
        if _older_settings(document):
            return None
        stored = Run.from_json(document, str(path))
        wanted = {"suite": config.suite, "experiment": experiment, "method": method_name, "seed": seed,
                  "learning": asdict(config.learning)}
        if stored.settings() != wanted:
            return None
        tasks = tuple(task.name for task in suite(config.suite).experiment(experiment).tasks)
        if stored.tasks != tasks:
            raise FormatError(f"tasks: {', '.join(stored.tasks)} are not experiment {experiment}'s tasks "
                              f"({', '.join(tasks)})", file=str(path))
        if stored.steps != config.learning.evaluation_steps():
            raise FormatError(f"steps: not the evaluations of its settings (0 to {config.learning.steps:,} every "
                              f"{config.learning.eval_every:,} steps)", file=str(path))
    except InputError as error:
        error.hint = error.hint or "remove it to run it again"
        raise
    return stored


#: Rough cost of one seed-step by method, to start the slow units first.
_COST = {"hrm": 4.0, "crm": 2.5, "rs": 1.2, "ql-sm": 1.3, "ql": 1.0, "sm": 0.01, "sm-paper": 0.01, "planner": 0.05}


def skipped(config: BenchConfig) -> list[tuple[str, str, str]]:
    """The (experiment, method, why) pairs of the grid a method cannot run on (the planner without state goals)."""
    found = []
    for experiment in config.experiments:
        for method_name in config.methods:
            reason = method(method_name).unavailable(experiment_context(config.suite, experiment,
                                                                        config.learning.start))
            if reason is not None:
                found.append((experiment, method_name, reason))
    return found


def _pairs(config: BenchConfig) -> list[tuple[str, str]]:
    """The (experiment, method) pairs that run, in grid order."""
    left_out = {(e, m) for e, m, _ in skipped(config)}
    return [(e, m) for e in config.experiments for m in config.methods if (e, m) not in left_out]


def pending_units(config: BenchConfig, out: Path, *, force: bool = False, seeds_per_unit: int | None = None) -> list[Unit]:
    """The units still to run: every (method, experiment) with the seeds whose run file is missing or stale.

    Raises:
        InputError: a stored run file is refused (see :func:`_stored`); ``force`` reads none.
    """
    units = []
    for experiment, method_name in _pairs(config):
        missing = [seed for seed in config.seeds
                   if force or _stored(config, out, experiment, method_name, seed) is None]
        block = seeds_per_unit or len(missing) or 1
        for start in range(0, len(missing), block):
            units.append(Unit(config.suite, experiment, method_name, tuple(missing[start:start + block]),
                              config.learning))
    env_size = {e.name: (2 if e.env == "office-long" else 1) for e in suite(config.suite).experiments}
    units.sort(key=lambda u: -_COST.get(u.method, 1.0) * env_size[u.experiment] * len(u.seeds))
    return units


def _local(units: Sequence[Unit], jobs: int) -> Iterator[list[Run]]:
    """Run ``units`` here: in this process, or in at most ``jobs`` workers, never more workers than units."""
    workers = min(jobs, len(units))
    if workers <= 1:
        for unit in units:
            yield run_unit(unit)
        return
    from joblib import Parallel, delayed

    yield from Parallel(n_jobs=workers, return_as="generator_unordered")(delayed(run_unit)(unit) for unit in units)


def ray_address(address: str | None) -> str | None:
    """The Ray cluster to use: ``address``, else ``RAY_ADDRESS``, checked; None (or ``local``) starts a Ray here.

    An address is ``auto`` (the cluster running on this machine),
    ``local``, ``HOST:PORT`` or ``ray://HOST:PORT`` (Ray Client).

    Raises:
        InputError: it is none of these.
    """
    address = address or os.environ.get("RAY_ADDRESS") or None
    if address is not None and address not in ("auto", "local"):
        _endpoint(address)
    return address


def _endpoint(address: str) -> tuple[str, int]:
    """The host and port of ``HOST:PORT`` or ``ray://HOST:PORT`` (``[::1]:6379`` for IPv6)."""
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    host = host.removeprefix("[").removesuffix("]")
    if not colon or not host or any(c.isspace() or c in "/@?#[]" for c in host):
        raise InputError(f"Ray address {address!r} is not auto, local, HOST:PORT or ray://HOST:PORT")
    if not (port.isascii() and port.isdigit() and 0 < int(port) < 65536):
        raise InputError(f"Ray address {address!r}: the port must be a number from 1 to 65535, got {port!r}")
    return host, int(port)


def _connect_ray(address: str | None) -> Any:
    """Ray, connected to ``address`` (see :func:`ray_address`), or an InputError within seconds.

    Ray itself waits minutes for an address that does not answer, so a
    cluster's address is first tried with a plain TCP connection of
    :data:`RAY_PROBE_SECONDS`; ``auto`` with no cluster running here is
    said so at once.
    """
    try:
        import ray
    except ImportError:
        raise InputError("--backend ray needs Ray", hint="pip install 'smc[ray]'") from None
    if ray.is_initialized():
        return ray
    if address == "auto":
        from ray._private.services import canonicalize_bootstrap_address

        try:
            address = canonicalize_bootstrap_address("auto")
        except ConnectionError:
            raise InputError("Ray address auto: no Ray cluster is running on this machine",
                             hint="start one with `ray start --head`, or give its HOST:PORT") from None
    if address is not None and address != "local":
        try:
            socket.create_connection(_endpoint(address), timeout=RAY_PROBE_SECONDS).close()
        except OSError as error:
            reason = error.strerror or ("timed out" if isinstance(error, TimeoutError) else str(error))
            raise InputError(f"cannot reach the Ray cluster at {address}: {reason}") from None
    try:
        ray.init(address=address, log_to_driver=False)
    except (ConnectionError, ValueError) as error:  # ray:// without ray[client], a port that is not Ray's
        raise InputError(f"cannot connect to the Ray cluster at {address}: {error}") from None
    return ray


def _ray(units: Sequence[Unit], ray: Any) -> Iterator[list[Run]]:
    """Run ``units`` on the cluster ``ray`` is connected to, yielding each as it finishes."""
    remote = ray.remote(run_unit)
    waiting = [remote.remote(unit) for unit in units]
    while waiting:
        done, waiting = ray.wait(waiting, num_returns=1)
        yield ray.get(done[0])


def run_grid(
    config: BenchConfig,
    out: str | Path,
    *,
    jobs: int = 1,
    backend: str = "local",
    address: str | None = None,
    force: bool = False,
    seeds_per_unit: int | None = None,
    on_unit: Callable[[Unit, int], None] | None = None,
) -> list[Run]:
    """Run what is missing of ``config``'s grid, store each run in ``out``, and return every run of the grid.

    Args:
        config: the grid.
        out: the results directory (created if needed).
        jobs: worker processes on this machine (``backend="local"``).
        backend: ``"local"`` or ``"ray"``.
        address: the Ray cluster (default ``RAY_ADDRESS``, else a local Ray).
        force: run every run again, stored or not.
        seeds_per_unit: seeds per unit of work (default: all of a method's
            missing seeds in one unit, the fastest on one machine).
        on_unit: called with each unit as it finishes and the units left.

    Everything that can be refused is refused before the first unit runs
    (and before ``out`` is made): the arguments, the folder and every run
    file's place in it, the stored run files, the Ray cluster's address and
    whether it answers.

    Raises:
        InputError: a bad backend, jobs outside ``1 ..`` :data:`~smc.limits.MAX_JOBS`, a results folder that
            cannot or must not be written, a refused run file, Ray missing or its cluster unreachable.
    """
    if backend not in BACKENDS:
        raise InputError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    check_range("jobs", jobs, 1, MAX_JOBS)
    if seeds_per_unit is not None and seeds_per_unit < 1:
        raise InputError(f"seeds per unit must be at least 1, got {seeds_per_unit}")
    address = ray_address(address) if backend == "ray" else None
    out = check_results_directory(out)
    units = pending_units(config, out, force=force, seeds_per_unit=seeds_per_unit)
    check_run_files(run_path(out, u.experiment, u.method, seed) for u in units for seed in u.seeds)
    results = _ray(units, _connect_ray(address)) if backend == "ray" and units else _local(units, jobs)
    left = len(units)
    for runs in results:
        for run in runs:
            path = run_path(out, run.experiment, run.method, run.seed)
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_writer(path) as handle:
                json.dump(run.to_json(), handle)
        left -= 1
        if on_unit is not None:
            unit = runs[0]
            on_unit(Unit(unit.suite, unit.experiment, unit.method, tuple(r.seed for r in runs), unit.learning), left)
    return load_runs(config, out)


def load_runs(config: BenchConfig, out: str | Path) -> list[Run]:
    """Every stored run of ``config``'s grid, in (experiment, method, seed) order.

    Raises:
        FormatError: a run of the grid is missing or stale, or its file is refused (see :func:`_stored`).
    """
    runs = []
    for experiment, method_name in _pairs(config):
        for seed in config.seeds:
            stored = _stored(config, Path(out), experiment, method_name, seed)
            if stored is None:
                raise FormatError("the run is missing or was made with other settings",
                                  file=str(run_path(Path(out), experiment, method_name, seed)))
            runs.append(stored)
    return runs
