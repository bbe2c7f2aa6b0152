"""The benchmark grid: the same numbers however it is cut and wherever it runs; resumable; rows and summaries."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from smc.baselines import LearningConfig
from smc.bench import BenchConfig, run_bench, run_grid
from smc.bench.results import COLUMNS, TARGET, rows, summarise
from smc.bench.runner import pending_units
from smc.errors import InputError

LEARNING = LearningConfig(steps=600, eval_every=200)
CONFIG = BenchConfig("office", ("1",), ("sm", "ql", "crm", "hrm", "rs", "ql-sm"), (0, 1, 2), LEARNING)


def _curves(out: Path) -> dict:
    found = {}
    for path in sorted((out / "runs").rglob("*.json")):
        data = json.loads(path.read_text())
        data.pop("seconds")
        data.pop("cpu_seconds")
        found[str(path.relative_to(out))] = data
    return found


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("serial")
    run_grid(CONFIG, out)
    return out


def test_two_jobs_and_one_seed_per_unit_give_the_same_numbers(serial: Path, tmp_path: Path) -> None:
    run_grid(CONFIG, tmp_path / "jobs", jobs=2)
    run_grid(CONFIG, tmp_path / "split", seeds_per_unit=1)
    assert _curves(tmp_path / "jobs") == _curves(serial) == _curves(tmp_path / "split")
    assert len(_curves(serial)) == 6 * 3


def test_ray_gives_the_same_numbers(serial: Path, tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")  # the test extra installs it
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        config = BenchConfig("office", ("1",), ("ql", "hrm"), (0, 1, 2), LEARNING)
        run_grid(config, tmp_path, backend="ray", seeds_per_unit=2)
    finally:
        ray.shutdown()
    ours = _curves(tmp_path)
    assert ours and all(ours[name] == _curves(serial)[name] for name in ours)


def test_finished_runs_are_skipped_unless_forced_or_changed(serial: Path) -> None:
    assert pending_units(CONFIG, serial) == []
    assert sum(len(u.seeds) for u in pending_units(CONFIG, serial, force=True)) == 18
    more = BenchConfig("office", ("1",), ("ql",), (0, 1, 2, 3), LEARNING)
    assert [u.seeds for u in pending_units(more, serial)] == [(3,)]
    longer = BenchConfig("office", ("1",), ("ql",), (0,), LearningConfig(steps=800, eval_every=200))
    assert [u.seeds for u in pending_units(longer, serial)] == [(0,)]


def test_rows_and_summaries_agree_with_the_runs(serial: Path) -> None:
    runs = run_grid(CONFIG, serial)
    table = rows(runs)
    assert len(table) == 6 * 3 * 4  # methods x seeds x evaluations (0, 200, 400, 600), one task
    assert all(r["normalised_return"] == pytest.approx(r["return"] / r["optimal_return"]) for r in table)
    for summary in summarise(runs):
        mine = [r for r in table if r["method"] == summary.method]
        by_step = {}
        for r in mine:
            by_step.setdefault(r["step"], []).append(r["normalised_return"])
        means = [np.mean(by_step[s]) for s in sorted(by_step)]
        assert summary.mean == pytest.approx(means)
        reached = [s for s, m in zip(sorted(by_step), means) if m >= TARGET]
        assert summary.steps_to_target == (reached[0] if reached else None)
    zero_shot = next(s for s in summarise(runs) if s.method == "sm")
    assert zero_shot.half_width == pytest.approx(0.0) and zero_shot.steps_per_second is None


def test_run_bench_writes_the_data_table_and_figure(tmp_path: Path) -> None:
    config = BenchConfig("office-sink", ("1", "2"), ("sm", "ql-sm"), (0, 1), LearningConfig(steps=400, eval_every=200))
    report = run_bench(config, tmp_path)
    names = sorted(p.name for p in report.files)
    assert names == ["office-sink.png", "office-sink.svg", "results.csv", "results.jsonl", "summary.json", "table.md"]
    with open(tmp_path / "results.csv", newline="") as handle:
        lines = list(csv.DictReader(handle))
    assert tuple(lines[0]) == COLUMNS and len(lines) == 2 * 2 * 2 * 3
    assert [json.loads(line) for line in (tmp_path / "results.jsonl").read_text().splitlines()][0]["schema"] == \
        "smc.bench/1"
    assert (tmp_path / "office-sink.png").read_bytes()[:4] == b"\x89PNG"
    assert "| 2 | SM |" in (tmp_path / "table.md").read_text()


def test_without_matplotlib_the_data_is_still_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(__import__("sys").modules, "matplotlib", None)
    config = BenchConfig("office", ("1",), ("sm",), (0,), LearningConfig(steps=0))
    report = run_bench(config, tmp_path)
    assert not (tmp_path / "office.png").exists() and (tmp_path / "results.csv").exists()
    assert report.warnings and "smc[plot]" in report.warnings[0]


@pytest.mark.parametrize(("change", "message"), [
    ({"methods": ("ql", "ql")}, "repeat"),
    ({"methods": ("nope",)}, "no method"),
    ({"experiments": ("9",)}, "no experiment"),
    ({"seeds": ()}, "at least one"),
])
def test_bad_grids_are_refused(change, message) -> None:
    fields = {"suite": "office", "experiments": ("1",), "methods": ("ql",), "seeds": (0,)} | change
    with pytest.raises(InputError, match=message):
        BenchConfig(**fields)


def test_the_planner_runs_where_the_bundle_has_state_goals(tmp_path: Path) -> None:
    config = BenchConfig("office", ("all", "1"), ("planner",), (0, 1), LearningConfig(steps=0))
    report = run_bench(config, tmp_path, plot=False)
    assert [(r.experiment, r.method) for r in report.runs] == [("1", "planner"), ("1", "planner")]
    assert report.summaries[0].initial == pytest.approx(1.0)  # in the office the global plan is the optimum
    assert any("planner does not run on experiment all" in w for w in report.warnings)
