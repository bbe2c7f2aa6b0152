"""``smc bench``: the thesis' office experiments, smc against the reward-machine baselines."""

from __future__ import annotations

import json

import click
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from smc.baselines import LearningConfig
from smc.baselines.config import PRESETS
from smc.bench import METHODS, SUITES, BenchConfig, run_bench
from smc.bench.folder import check_results_directory
from smc.bench.methods import method
from smc.bench.results import AREA_STEPS, BANDS, TARGET
from smc.bench.runner import BACKENDS, Unit
from smc.cli.common import OutputDirectory, SmcCommand, stderr, warn_all
from smc.errors import InputError
from smc.limits import MAX_JOBS, MAX_SEEDS

__all__ = ["command"]

_DEFAULTS = LearningConfig()


def _names(text: str | None, known: tuple[str, ...], default: tuple[str, ...], option: str) -> tuple[str, ...]:
    if text is None:
        return default
    names = tuple(part.strip() for part in text.split(","))
    if len(set(names)) != len(names):
        raise InputError(f"{option}: a name is repeated in {text!r}")
    for name in names:
        if name not in known:
            raise InputError(f"{option}: unknown name {name!r} (known: {', '.join(known)})")
    return names


@click.command("bench", cls=SmcCommand)
@click.argument("suite_name", metavar="SUITE", type=click.Choice(sorted(SUITES)))
@click.option("--methods", "methods_text", metavar="LIST",
              help=f"Comma-separated methods (default all: {','.join(METHODS)}).")
@click.option("--tasks", "tasks_text", metavar="LIST",
              help="Comma-separated experiments (office: all,all3,1,2,3,4, default all,all3,1,3,4; office-sink: 1,2).")
@click.option("--seeds", type=click.IntRange(1, MAX_SEEDS), default=25, show_default=True,
              help="Seeds 0..N-1 per run (learned together, vectorised).")
@click.option("--preset", type=click.Choice(tuple(PRESETS)), default="smc", show_default=True,
              help="Hyper-parameters: smc's defaults, the thesis' Table B.1 (evaluation exploration 0.1), or "
                   "Toro Icarte et al.'s code (initial Q 2.0, rate 0.5, epsilon 0.1, start (2, 1), tasks in "
                   "turn); the options below override it.")
@click.option("--steps", type=click.IntRange(min=0), default=None,
              help=f"Learning steps per run (default {_DEFAULTS.steps}, the thesis' budget).")
@click.option("--eval-every", type=click.IntRange(min=1), default=_DEFAULTS.eval_every, show_default=True,
              help="Evaluate every K steps.")
@click.option("--epsilon", type=click.FloatRange(0, 1), default=None,
              help=f"Training exploration (default {_DEFAULTS.epsilon}, Table B.1).")
@click.option("--eval-epsilon", type=click.FloatRange(0, 1), default=None,
              help="Evaluation exploration (default 0: greedy; the thesis' Table B.1 says 0.1: --preset thesis).")
@click.option("--learning-rate", type=click.FloatRange(0, 1, min_open=True), default=None,
              help="Step size (default 1.0 on deterministic envs).")
@click.option("--controller-learning-rate", type=click.FloatRange(0, 1, min_open=True), default=None,
              help=f"HRM's controller step size (default {_DEFAULTS.controller_learning_rate}, the reference code's "
                   "hrm_lr default; --preset jair: 0.5, its office runs').")
@click.option("--jobs", "-j", type=click.IntRange(1, MAX_JOBS), default=1, show_default=True,
              help="Worker processes on this machine (never more than the units of work).")
@click.option("--backend", type=click.Choice(BACKENDS), default="local", show_default=True,
              help="Run here (joblib) or on a Ray cluster (needs smc[ray]).")
@click.option("--address", metavar="ADDRESS",
              help="Ray cluster: auto, HOST:PORT or ray://HOST:PORT (default: RAY_ADDRESS, else a local Ray); "
                   "one that does not answer within seconds is refused before any run.")
@click.option("--seeds-per-job", type=click.IntRange(min=1), default=None,
              help="Seeds per unit of work (default: all of a run's seeds together, vectorised).")
@click.option("-o", "--out", "out", metavar="DIR", default=None, type=OutputDirectory(check_results_directory),
              help="Results directory [default: bench-SUITE]: new, empty or an earlier benchmark's (its runs are "
                   "kept and skipped); a folder holding other files is refused.")
@click.option("--force", is_flag=True, help="Run everything again, even runs already stored in DIR.")
@click.option("--band", type=click.Choice(BANDS), default="ci95", show_default=True,
              help="What the summary and figure shade: a 95% t interval of the mean, or one standard deviation "
                   "of the seeds (Fig. 9.8).")
@click.option("--no-plot", is_flag=True, help="Do not draw the figure.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout.")
def command(
    suite_name: str, methods_text: str | None, tasks_text: str | None, seeds: int, preset: str, steps: int | None,
    eval_every: int, epsilon: float | None, eval_epsilon: float | None, learning_rate: float | None,
    controller_learning_rate: float | None, jobs: int,
    backend: str, address: str | None, seeds_per_job: int | None, out: str | None, force: bool, band: str,
    no_plot: bool, as_json: bool,
) -> None:
    """Reproduce the thesis' office experiments: SM, its global planner, QL-SM and the baselines QL, CRM, HRM, RS.

    \b
    smc bench office        Figure 9.8: tasks 1-4 together (one drawn per episode), tasks 1, 3, 4 alone
    smc bench office-sink   Figures 9.10 and 9.11: one coffee cell absorbing

    Every method learns with the same hyper-parameters (--preset smc, the
    default: thesis Table B.1's epsilon 0.5 and gamma 0.9; --preset thesis:
    Table B.1 with its evaluation exploration 0.1; --preset jair: Toro
    Icarte et al.'s code) and is measured the same way: every K steps,
    the greedy (or --eval-epsilon) policy's discounted return from every
    start state, divided by the optimum, for zero-shot methods and learners
    alike. Runs already stored in DIR are skipped (resume); the rows
    (results.jsonl, results.csv), summary.json, table.md and the figure
    (SUITE.png, SUITE.svg; needs smc[plot]) are written to DIR. See
    `man smc-bench`.
    """
    chosen = SUITES[suite_name]
    experiments = _names(tasks_text, tuple(e.name for e in chosen.experiments), chosen.default, "--tasks")
    methods = _names(methods_text, tuple(METHODS), tuple(METHODS), "--methods")
    given = {"steps": steps, "epsilon": epsilon, "eval_epsilon": eval_epsilon, "learning_rate": learning_rate,
             "controller_learning_rate": controller_learning_rate}
    learning = LearningConfig.preset(preset, eval_every=eval_every,
                                     **{name: value for name, value in given.items() if value is not None})
    config = BenchConfig(suite_name, experiments, methods, tuple(range(seeds)), learning)
    progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                        TextColumn("{task.fields[last]}"), console=stderr, transient=False)
    bar: list = []

    def on_unit(unit: Unit, left: int) -> None:
        if not bar:
            progress.start()
            bar.append(progress.add_task("runs", total=left + 1, last=""))
        progress.update(bar[0], advance=1, last=f"{unit.method} on {unit.experiment} ({len(unit.seeds)} seeds)")

    try:
        report = run_bench(config, out or f"bench-{suite_name}", jobs=jobs, backend=backend, address=address,
                           force=force, seeds_per_unit=seeds_per_job, plot=not no_plot, band=band,
                           on_unit=on_unit)
    finally:
        if bar:
            progress.stop()
    table = Table(title=f"smc bench {suite_name}: return / optimal over {seeds} seeds", title_justify="left")
    for heading in ("experiment", "method", "from", "first eval", "final", f"steps to {TARGET:.0%}",
                    f"area {AREA_STEPS // 1000}k", "seeds reaching", "steps/s", "steps/CPU-s"):
        table.add_column(heading, justify="left" if heading in ("experiment", "method", "from") else "right")
    for s in report.summaries:
        table.add_row(
            s.experiment, method(s.method).label, method(s.method).origin, f"{s.initial:.3f}", f"{s.final:.3f}",
            "never" if s.steps_to_target is None else f"{s.steps_to_target:,}", f"{s.area:.3f}",
            f"{s.seeds_reaching}/{s.seeds}",
            "-" if s.steps_per_second is None else f"{s.steps_per_second:,.0f}",
            "-" if s.steps_per_cpu_second is None else f"{s.steps_per_cpu_second:,.0f}",
        )
    stderr.print(table)
    for note in report.notes:
        stderr.print(f"note: {note}.")
    warn_all(report.warnings)
    stderr.print("wrote " + ", ".join(str(p) for p in report.files))
    if as_json:
        click.echo(json.dumps(report.to_json(), indent=2, allow_nan=False))
