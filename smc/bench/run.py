"""``smc bench`` as one call: run the grid, write the data, the table and the figure.

:func:`run_bench` runs what is missing of a :class:`~smc.bench.runner.BenchConfig`
(resuming from ``OUT/runs``), then writes, atomically:

* ``OUT/results.jsonl`` and ``OUT/results.csv``: one row per (method,
  experiment, task, seed, step) (:data:`~smc.bench.results.ROW_SCHEMA`);
* ``OUT/summary.json``: per (experiment, method) the first and final mean
  normalised return, the steps to 95% of the optimum, the area under the
  curve over the first 50,000 steps, the seeds that get there, the
  learning steps per second, the band shaded and whose method it is
  (the thesis' or smc's own);
* ``OUT/table.md``: the same as a Markdown table, with the experiments'
  notes under it (``all``: task 4 caps every baseline at 0.75);
* ``OUT/SUITE.png`` and ``OUT/SUITE.svg``: the learning curves (needs the
  ``plot`` extra; without it a warning says what to install).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from smc.bench.folder import SUMMARY_SCHEMA, check_results_directory
from smc.bench.methods import method
from smc.bench.results import AREA_STEPS, TARGET, Summary, check_band, csv_text, jsonl_text, rows, summarise
from smc.bench.runner import BenchConfig, Run, Unit, run_grid, skipped
from smc.bench.suites import suite
from smc.errors import InputError
from smc.fileio import atomic_writer

__all__ = ["BenchReport", "experiment_notes", "markdown_table", "run_bench"]


@dataclass(frozen=True)
class BenchReport:
    """What a benchmark produced: its runs, their summaries, the files written, and warnings.

    ``notes`` are its experiments' notes (:attr:`~smc.bench.suites.Experiment.note`): what a
    reader of the numbers must know, printed under the table.
    """

    config: BenchConfig
    runs: tuple[Run, ...]
    summaries: tuple[Summary, ...]
    files: tuple[Path, ...]
    warnings: tuple[str, ...] = field(default=())

    @property
    def notes(self) -> tuple[str, ...]:
        return experiment_notes(self.config)

    def to_json(self) -> dict:
        return {"schema": SUMMARY_SCHEMA, "suite": self.config.suite, "seeds": len(self.config.seeds),
                "steps": self.config.learning.steps, "eval_every": self.config.learning.eval_every,
                "summaries": [s.to_json() for s in self.summaries], "notes": list(self.notes)}


def experiment_notes(config: BenchConfig) -> tuple[str, ...]:
    """The notes of the grid's experiments, in the suite's order."""
    return tuple(e.note for e in suite(config.suite).experiments if e.name in config.experiments and e.note)


def _shown(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def markdown_table(summaries: Sequence[Summary], notes: Sequence[str] = ()) -> str:
    """The summary table in Markdown (what the README shows), then ``notes``; ``from`` says whose method it is."""
    lines = [
        f"| experiment | method | from | seeds | first evaluation | final | steps to {TARGET:.0%} | "
        f"area, first {AREA_STEPS // 1000}k steps | seeds reaching {TARGET:.0%} | steps/s | steps/CPU-s |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        reached = "never" if s.steps_to_target is None else f"{s.steps_to_target:,}"
        lines.append(
            f"| {s.experiment} | {method(s.method).label} | {method(s.method).origin} | {s.seeds} | {s.initial:.3f} | "
            f"{s.final:.3f} | {reached} | {s.area:.3f} | {s.seeds_reaching}/{s.seeds} | "
            f"{_shown(s.steps_per_second, ',.0f')} | {_shown(s.steps_per_cpu_second, ',.0f')} |"
        )
    lines.extend(["", *(f"Note: {note}." for note in notes)] if notes else [])
    return "\n".join(lines) + "\n"


def run_bench(
    config: BenchConfig,
    out: str | Path,
    *,
    jobs: int = 1,
    backend: str = "local",
    address: str | None = None,
    force: bool = False,
    seeds_per_unit: int | None = None,
    plot: bool = True,
    band: str = "ci95",
    on_unit: Callable[[Unit, int], None] | None = None,
) -> BenchReport:
    """Run ``config`` into ``out`` and write its data, summary, table and figure (see the module docstring).

    ``out`` is checked (:func:`~smc.bench.folder.check_results_directory`)
    and made only once every check of :func:`~smc.bench.runner.run_grid`
    has passed, so a refused benchmark leaves no folder behind. ``band`` is
    what the summary and figure shade (:data:`~smc.bench.results.BANDS`).
    """
    out = check_results_directory(out)
    check_band(band)  # refused before any run
    runs = run_grid(config, out, jobs=jobs, backend=backend, address=address, force=force,
                    seeds_per_unit=seeds_per_unit, on_unit=on_unit)
    out.mkdir(exist_ok=True)
    summaries = summarise(runs, band)
    table = rows(runs)
    report = BenchReport(config, tuple(runs), tuple(summaries), ())
    texts = {
        "results.jsonl": jsonl_text(table),
        "results.csv": csv_text(table),
        "summary.json": json.dumps(report.to_json(), indent=2, allow_nan=False) + "\n",
        "table.md": markdown_table(summaries, experiment_notes(config)),
    }
    files = []
    for name, text in texts.items():
        with atomic_writer(out / name) as handle:
            handle.write(text)
        files.append(out / name)
    warnings = [f"{name} does not run on experiment {experiment}: {why}" for experiment, name, why in skipped(config)]
    if plot:
        from smc.bench.plot import plot_summaries

        pictures = [out / f"{config.suite}.png", out / f"{config.suite}.svg"]
        try:
            plot_summaries(summaries, config.suite, pictures)
            files.extend(pictures)
        except InputError as error:
            warnings.append(f"no figure: {error.message}" + (f" ({error.hint})" if error.hint else ""))
    return BenchReport(config, tuple(runs), tuple(summaries), tuple(files), tuple(warnings))
