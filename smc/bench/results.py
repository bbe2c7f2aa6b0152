"""Benchmark results as data: one row per (method, experiment, task, seed, step), and their summary.

Rows (:data:`ROW_SCHEMA`, written as JSON lines and CSV with the same
columns) carry the raw discounted return, the task's optimum and their
ratio, so any other aggregate can be computed from them. The summary of a
(experiment, method) pair is over seeds of the *normalised curve*: per
evaluation, the mean over the experiment's tasks of return / optimum. Its
band (:data:`BANDS`) is Student's 95% t interval of the mean over seeds
(``ci95``, the default) or one standard deviation of the seeds either side
(``std``, what the thesis' Figure 9.8 shades). Next to the steps to 95% of
the optimum, the area under the mean curve over the first
:data:`AREA_STEPS` steps, divided by that span (1.0: optimal from the first
step), says how much was earned while learning, which one threshold does
not.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from smc.bench.methods import method
from smc.bench.runner import Run
from smc.errors import InputError

__all__ = [
    "AREA_STEPS", "BANDS", "COLUMNS", "ROW_SCHEMA", "TARGET", "Summary", "area_under", "check_band", "csv_text", "finite", "jsonl_text",
    "rows", "summarise", "t_quantile",
]

#: The schema every row names.
ROW_SCHEMA = "smc.bench/1"

#: A row's fields, in order.
COLUMNS = (
    "schema", "suite", "experiment", "method", "task", "seed", "step",
    "return", "optimal_return", "normalised_return", "success_rate",
)

#: The fraction of the optimum "solved" means in the table.
TARGET = 0.95

#: The learning steps the area under the curve covers (the thesis' figures' early phase).
AREA_STEPS = 50_000

#: The bands a summary can shade: a 95% t interval of the mean, or one standard deviation of the seeds.
BANDS = ("ci95", "std")

# Student's t, 0.975 quantile, by degrees of freedom (1..30); 1.96 beyond.
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
         2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def t_quantile(degrees: int) -> float:
    """The 0.975 quantile of Student's t with ``degrees`` degrees of freedom (0 gives 0: no interval)."""
    if degrees < 1:
        return 0.0
    return _T975[degrees - 1] if degrees <= len(_T975) else 1.96


def finite(value: float | None) -> float | None:
    """``value`` where it is a finite number, else None (``null``): JSON has no NaN or infinity.

    Run files hold only finite numbers, but a ratio or a mean of extreme
    ones can still overflow; the rows and the summary stay strict JSON.
    """
    return None if value is None or not math.isfinite(value) else float(value)


def rows(runs: Sequence[Run]) -> list[dict]:
    """The rows of ``runs``, in run order, then step, then task."""
    out = []
    for run in runs:
        for index, step in enumerate(run.steps):
            for task_index, task in enumerate(run.tasks):
                value, optimum = run.returns[index][task_index], run.optimum[task_index]
                out.append({
                    "schema": ROW_SCHEMA, "suite": run.suite, "experiment": run.experiment, "method": run.method,
                    "task": task, "seed": run.seed, "step": step, "return": value, "optimal_return": optimum,
                    "normalised_return": finite(value / optimum) if optimum > 0 else 0.0,
                    "success_rate": run.success[index][task_index],
                })
    return out


def jsonl_text(table: Sequence[dict]) -> str:
    return "".join(json.dumps(row, allow_nan=False) + "\n" for row in table)


def csv_text(table: Sequence[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(table)
    return buffer.getvalue()


@dataclass(frozen=True)
class Summary:
    """One method on one experiment, over its seeds.

    Attributes:
        experiment, method: what it summarises.
        seeds: how many seeds.
        steps: ``(E,)`` the evaluated step counts.
        mean: ``(E,)`` the mean normalised return.
        half_width: ``(E,)`` half the width of the band (:data:`BANDS`) around that mean.
        steps_to_target: the first evaluated step whose mean reaches
            :data:`TARGET`, or None.
        seeds_reaching: how many seeds' own curves reach it within the budget.
        steps_per_second: learning steps per second of wall time (all seeds),
            None for a method that does not learn.
        steps_per_cpu_second: the same per second of CPU time (where the
            runs recorded it): what a loaded machine does not change.
        area: the area under the mean curve over the first
            :data:`AREA_STEPS` steps (or the whole budget, if shorter),
            divided by that span (:func:`area_under`).
        band: which band ``half_width`` is.
    """

    experiment: str
    method: str
    seeds: int
    steps: np.ndarray
    mean: np.ndarray
    half_width: np.ndarray
    steps_to_target: int | None
    seeds_reaching: int
    steps_per_second: float | None
    steps_per_cpu_second: float | None = None
    area: float = 0.0
    band: str = "ci95"

    @property
    def initial(self) -> float:
        return float(self.mean[0])

    @property
    def final(self) -> float:
        return float(self.mean[-1])

    def to_json(self) -> dict:
        """The summary as strict JSON: a value that overflowed is ``null`` (see :func:`finite`)."""
        return {"experiment": self.experiment, "method": self.method, "seeds": self.seeds,
                "initial": finite(self.initial), "final": finite(self.final),
                "steps_to_95_percent": self.steps_to_target, "seeds_reaching_95_percent": self.seeds_reaching,
                "area_first_50k_steps": finite(self.area), "band": self.band,
                "origin": method(self.method).origin,
                "steps_per_second": finite(self.steps_per_second),
                "steps_per_cpu_second": finite(self.steps_per_cpu_second)}


def check_band(band: str) -> str:
    """``band``, if it is one of :data:`BANDS`.

    Raises:
        InputError: it is not.
    """
    if band not in BANDS:
        raise InputError(f"band must be one of {', '.join(BANDS)}, got {band!r}")
    return band


def area_under(steps: np.ndarray, mean: np.ndarray, span: int = AREA_STEPS) -> float:
    """The trapezoid area under ``mean`` from step 0 to ``span`` (or the last step, if sooner), divided by that span.

    A curve measured only before learning (no steps) is its one value.
    """
    end = min(span, int(steps[-1]))
    if end == 0:
        return float(mean[0])
    inside = steps <= end
    xs, ys = steps[inside].astype(float), mean[inside]
    if xs[-1] < end:  # the span ends between two evaluations: interpolate there
        xs, ys = np.append(xs, end), np.append(ys, np.interp(end, steps, mean))
    return float(np.sum((xs[1:] - xs[:-1]) * (ys[1:] + ys[:-1]) / 2) / end)


def summarise(runs: Sequence[Run], band: str = "ci95") -> list[Summary]:
    """One :class:`Summary` per (experiment, method), in the order they first appear in ``runs``.

    Raises:
        InputError: ``band`` is not one of :data:`BANDS`.
    """
    check_band(band)
    groups: dict[tuple[str, str], list[Run]] = {}
    for run in runs:
        groups.setdefault((run.experiment, run.method), []).append(run)
    summaries = []
    for (experiment, method_name), members in groups.items():
        with np.errstate(over="ignore", invalid="ignore"):  # extreme returns overflow to inf: null in the JSON
            curves = np.array([run.normalised() for run in members])  # (seeds, E)
            n = len(members)
            mean = curves.mean(axis=0)
            spread = curves.std(axis=0, ddof=1) if n > 1 else np.zeros_like(mean)
            half_width = spread if band == "std" else t_quantile(n - 1) * spread / np.sqrt(n)
            area = area_under(np.array(members[0].steps), mean)
        steps = np.array(members[0].steps)
        reached = np.flatnonzero(mean >= TARGET)
        seconds = sum(run.seconds for run in members)
        cpu = [run.cpu_seconds for run in members]
        cpu_seconds = sum(c for c in cpu if c is not None) if all(c is not None for c in cpu) else 0.0
        learns = method(method_name).build is not None
        summaries.append(Summary(
            experiment=experiment, method=method_name, seeds=n, steps=steps, mean=mean, half_width=half_width,
            steps_to_target=int(steps[reached[0]]) if len(reached) else None,
            seeds_reaching=int((curves >= TARGET).any(axis=1).sum()),
            steps_per_second=n * int(steps[-1]) / seconds if learns and seconds > 0 else None,
            steps_per_cpu_second=n * int(steps[-1]) / cpu_seconds if learns and cpu_seconds > 0 else None,
            area=area, band=band,
        ))
    return summaries
