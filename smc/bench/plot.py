"""Learning curves in the thesis' layout: one panel per experiment, one line per method.

Each line is the mean normalised return over seeds (return / optimum, the
mean over the experiment's tasks) with its band shaded: a 95% interval of
the mean by default, or one standard deviation as Figure 9.8 shades it
(``--band std``). smc's own methods (the global planner) are marked so in
the legend, apart from the thesis' methods. matplotlib is an
optional extra (``pip install 'smc[plot]'``): the benchmark's data and table
do not need it, and the core install stays small.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from smc.bench.methods import method
from smc.bench.results import TARGET, Summary
from smc.bench.suites import suite
from smc.errors import InputError
from smc.fileio import atomic_writer

__all__ = ["COLOURS", "plot_summaries"]

#: One colour per method, the same in every figure.
COLOURS = {"sm": "#1f77b4", "sm-paper": "#17becf", "ql-sm": "#d62728", "ql": "#7f7f7f", "crm": "#2ca02c", "hrm": "#9467bd",
           "rs": "#ff7f0e", "planner": "#8c564b"}


def plot_summaries(summaries: Sequence[Summary], suite_name: str, paths: Sequence[str | Path]) -> None:
    """Draw ``summaries`` and write the figure to each of ``paths`` (``.png`` or ``.svg``), atomically.

    Raises:
        InputError: matplotlib is not installed, or a path has another suffix.
    """
    formats = []
    for path in paths:
        suffix = Path(path).suffix.lower().lstrip(".")
        if suffix not in ("png", "svg"):
            raise InputError(f"cannot draw {path}: the figure is written as .png or .svg")
        formats.append(suffix)
    try:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib import pyplot
    except ImportError:
        raise InputError("the plot needs matplotlib", hint="pip install 'smc[plot]'") from None
    chosen = suite(suite_name)
    experiments = [e for e in chosen.experiments if any(s.experiment == e.name for s in summaries)]
    figure, axes = pyplot.subplots(1, len(experiments), figsize=(4.2 * len(experiments), 3.6), squeeze=False,
                                   sharey=True)
    for axis, experiment in zip(axes[0], experiments):
        for summary in (s for s in summaries if s.experiment == experiment.name):
            colour = COLOURS.get(summary.method)
            label = method(summary.method).label + (" (smc)" if method(summary.method).origin == "smc" else "")
            zero_shot = method(summary.method).build is None  # flat: dashed, on top of what starts from it
            axis.plot(summary.steps, summary.mean, color=colour, label=label, linewidth=1.4,
                      linestyle="--" if zero_shot else "-", zorder=3 if zero_shot else 2)
            axis.fill_between(summary.steps, summary.mean - summary.half_width, summary.mean + summary.half_width,
                              color=colour, alpha=0.2, linewidth=0)
        axis.axhline(TARGET, color="black", linestyle=":", linewidth=0.8)
        axis.set_title(experiment.title, fontsize=10)
        axis.set_xlabel("steps")
        axis.ticklabel_format(axis="x", style="sci", scilimits=(0, 0))
        axis.set_ylim(-0.05, 1.08)
        axis.grid(alpha=0.3)
    bands = {s.band for s in summaries}
    shaded = "1 std" if bands == {"std"} else "95% CI"
    axes[0][0].set_ylabel(f"return / optimal (band: {shaded})")
    legend: dict[str, Any] = {}  # every method once, whichever panel drew it (the planner skips some)
    for axis in axes[0]:
        for handle, label in zip(*axis.get_legend_handles_labels()):
            legend.setdefault(label, handle)
    figure.legend(list(legend.values()), list(legend), loc="lower center", ncol=len(legend), frameon=False)
    figure.suptitle(f"smc bench {suite_name} ({chosen.figure} of the thesis)", fontsize=11)
    figure.tight_layout(rect=(0, 0.08, 1, 0.95))
    for path, fmt in zip(paths, formats):
        with atomic_writer(path, "wb") as handle:
            figure.savefig(handle, format=fmt, dpi=110)
    pyplot.close(figure)
