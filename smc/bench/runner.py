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
it stopped; ``force`` runs everything again.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from smc.baselines import LearningConfig, train
from smc.bench.methods import experiment_context, method
from smc.bench.suites import suite
from smc.errors import FormatError, InputError
from smc.fileio import atomic_writer, check_directory_target

__all__ = [
    "BACKENDS",
    "RUN_SCHEMA",
    "BenchConfig",
    "Run",
    "Unit",
    "load_runs",
    "pending_units",
    "run_grid",
    "run_unit",
    "skipped",
]

#: The schema of one run's file.
RUN_SCHEMA = "smc.bench-run/1"

#: Where units can run.
BACKENDS = ("local", "ray")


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
        try:
            if data["schema"] != RUN_SCHEMA:
                raise FormatError(f"schema: expected {RUN_SCHEMA}, got {data['schema']!r}", file=file)
            return cls(
                suite=str(data["suite"]), experiment=str(data["experiment"]), method=str(data["method"]),
                seed=int(data["seed"]), tasks=tuple(data["tasks"]), steps=tuple(int(s) for s in data["steps"]),
                returns=tuple(tuple(float(x) for x in r) for r in data["returns"]),
                success=tuple(tuple(float(x) for x in r) for r in data["success"]),
                optimum=tuple(float(x) for x in data["optimum"]), seconds=float(data["seconds"]),
                learning=LearningConfig(**data["learning"]), bundle=str(data["bundle"]),
                cpu_seconds=None if data.get("cpu_seconds") is None else float(data["cpu_seconds"]),
            )
        except (KeyError, TypeError, ValueError) as error:
            raise FormatError(f"not a benchmark run file ({error})", file=file) from None


def run_path(out: Path, experiment: str, method_name: str, seed: int) -> Path:
    return out / "runs" / experiment / method_name / f"seed-{seed}.json"


def run_unit(unit: Unit) -> list[Run]:
    """Run one unit and return one :class:`Run` per seed (what workers execute)."""
    context = experiment_context(unit.suite, unit.experiment)
    product = context.product
    chosen = method(unit.method)
    began, began_cpu = time.perf_counter(), time.process_time()
    if chosen.measure is not None:
        # A zero-shot method learns nothing and is the same for every seed:
        # measure it once and repeat it along the evaluation schedule.
        points = unit.learning.evaluation_steps()
        returns, success = chosen.measure(context, unit.learning)
        steps = np.array(points)
        returns = np.broadcast_to(returns[:, None], (len(unit.seeds), len(points), product.n_tasks))
        success = np.broadcast_to(success[:, None], returns.shape)
    else:
        assert chosen.build is not None
        learner = chosen.build(context, len(unit.seeds), unit.learning)
        curves = train(learner, product, unit.seeds, unit.learning)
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


def _stored(path: Path) -> Run | None:
    try:
        return Run.from_json(json.loads(path.read_text(encoding="utf-8")), str(path))
    except (OSError, ValueError, FormatError):
        return None


#: Rough cost of one seed-step by method, to start the slow units first.
_COST = {"hrm": 4.0, "crm": 2.5, "rs": 1.2, "ql-sm": 1.3, "ql": 1.0, "sm": 0.01, "planner": 0.05}


def skipped(config: BenchConfig) -> list[tuple[str, str, str]]:
    """The (experiment, method, why) pairs of the grid a method cannot run on (the planner without state goals)."""
    found = []
    for experiment in config.experiments:
        for method_name in config.methods:
            reason = method(method_name).unavailable(experiment_context(config.suite, experiment))
            if reason is not None:
                found.append((experiment, method_name, reason))
    return found


def _pairs(config: BenchConfig) -> list[tuple[str, str]]:
    """The (experiment, method) pairs that run, in grid order."""
    left_out = {(e, m) for e, m, _ in skipped(config)}
    return [(e, m) for e in config.experiments for m in config.methods if (e, m) not in left_out]


def pending_units(config: BenchConfig, out: Path, *, force: bool = False, seeds_per_unit: int | None = None) -> list[Unit]:
    """The units still to run: every (method, experiment) with the seeds whose run file is missing or stale."""
    units = []
    for experiment, method_name in _pairs(config):
        missing = []
        for seed in config.seeds:
            stored = None if force else _stored(run_path(out, experiment, method_name, seed))
            wanted = {"suite": config.suite, "experiment": experiment, "method": method_name, "seed": seed,
                      "learning": asdict(config.learning)}
            if stored is None or stored.settings() != wanted:
                missing.append(seed)
        block = seeds_per_unit or len(missing) or 1
        for start in range(0, len(missing), block):
            units.append(Unit(config.suite, experiment, method_name, tuple(missing[start:start + block]),
                              config.learning))
    env_size = {e.name: (2 if e.env == "office-long" else 1) for e in suite(config.suite).experiments}
    units.sort(key=lambda u: -_COST.get(u.method, 1.0) * env_size[u.experiment] * len(u.seeds))
    return units


def _local(units: Sequence[Unit], jobs: int) -> Iterator[list[Run]]:
    if jobs == 1:
        for unit in units:
            yield run_unit(unit)
        return
    from joblib import Parallel, delayed

    yield from Parallel(n_jobs=jobs, return_as="generator_unordered")(delayed(run_unit)(unit) for unit in units)


def _ray(units: Sequence[Unit], address: str | None) -> Iterator[list[Run]]:
    try:
        import ray
    except ImportError:
        raise InputError("--backend ray needs Ray", hint="pip install 'smc[ray]'") from None
    if not ray.is_initialized():
        ray.init(address=address or os.environ.get("RAY_ADDRESS"), log_to_driver=False)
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

    Raises:
        InputError: a bad backend, jobs below 1, a results path that is not a directory, or Ray missing.
    """
    if backend not in BACKENDS:
        raise InputError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if jobs < 1:
        raise InputError(f"jobs must be at least 1, got {jobs}")
    if seeds_per_unit is not None and seeds_per_unit < 1:
        raise InputError(f"seeds per unit must be at least 1, got {seeds_per_unit}")
    out = check_directory_target(out, replaceable=lambda _: True, what="directory")
    units = pending_units(config, out, force=force, seeds_per_unit=seeds_per_unit)
    results = _ray(units, address) if backend == "ray" else _local(units, jobs)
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
        FormatError: a run of the grid is missing or stale.
    """
    runs = []
    for experiment, method_name in _pairs(config):
        for seed in config.seeds:
            path = run_path(Path(out), experiment, method_name, seed)
            stored = _stored(path)
            if stored is None or stored.learning != config.learning:
                raise FormatError("the run is missing or was made with other settings", file=str(path))
            runs.append(stored)
    return runs
