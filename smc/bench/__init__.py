"""Benchmarks against the reward-machine baselines: the thesis' office experiments as a command.

:func:`~smc.bench.run.run_bench` runs a grid of methods x experiments x
seeds (:class:`~smc.bench.runner.BenchConfig`), resumably, in parallel
(joblib) or on a Ray cluster, with results identical bit for bit wherever
they run, and writes the rows, a summary table and the learning curves.
``smc bench`` is its command line.
"""

from __future__ import annotations

from smc.bench.methods import METHODS
from smc.bench.run import BenchReport, run_bench
from smc.bench.runner import BenchConfig, Run, load_runs, run_grid
from smc.bench.suites import SUITES

__all__ = ["METHODS", "SUITES", "BenchConfig", "BenchReport", "Run", "load_runs", "run_bench", "run_grid"]
