"""The benchmark grid: the same numbers however it is cut and wherever it runs; resumable; rows and summaries."""

from __future__ import annotations

import csv
import json
import re
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from smc.baselines import LearningConfig
from smc.bench import BenchConfig, run_bench, run_grid
from smc.bench.results import COLUMNS, TARGET, rows, summarise
from smc.bench.runner import Run, _local, pending_units, ray_address, run_unit
from smc.errors import InputError, LimitError
from smc.fileio import MAX_INPUT_BYTES
from smc.limits import MAX_JOBS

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
    assert report.warnings == ("no figure: the plot needs matplotlib (pip install 'smc[plot]')",)
    # The summary written is the report's own, figure or none.
    assert json.loads((tmp_path / "summary.json").read_text()) == json.loads(json.dumps(report.to_json()))


def test_a_figure_refused_without_a_hint_is_warned_of_without_one(tmp_path: Path,
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    import smc.bench.plot

    def refuse(*args, **kwargs):
        raise InputError("no room for the figure")

    monkeypatch.setattr(smc.bench.plot, "plot_summaries", refuse)
    report = run_bench(BenchConfig("office", ("1",), ("sm",), (0,), LearningConfig(steps=0)), tmp_path)
    assert report.warnings == ("no figure: no room for the figure",)


def test_a_task_whose_optimum_is_zero_counts_as_zero_in_the_normalised_curve() -> None:
    both = Run("office", "1", "ql", 0, tasks=("won", "unwinnable"), steps=(0, 100), returns=((0.5, 0.0), (1.0, 0.0)),
               success=((0.0, 0.0),) * 2, optimum=(1.0, 0.0), seconds=1.0, learning=LEARNING, bundle="")
    np.testing.assert_array_equal(both.normalised(), [0.25, 0.5])  # the mean over both tasks, 0 for the second
    assert [r["normalised_return"] for r in rows([both]) if r["task"] == "unwinnable"] == [0.0, 0.0]  # as the rows say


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


def _zero_shot_units(count: int) -> list:
    config = BenchConfig("office", ("1",), ("sm",), tuple(range(count)), LearningConfig(steps=0))
    return pending_units(config, Path("absent"), seeds_per_unit=1)


@pytest.mark.parametrize(("units", "jobs", "workers"), [(1, 32, None), (2, 32, 2), (3, 2, 2)])
def test_never_more_workers_than_units(units: int, jobs: int, workers: int | None,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    import joblib

    started: list[int] = []

    class Recording:
        """joblib.Parallel that records its worker count and runs the units here."""

        def __init__(self, n_jobs: int, **_: object) -> None:
            started.append(n_jobs)

        def __call__(self, calls):
            return (function(*args, **kwargs) for function, args, kwargs in calls)

    monkeypatch.setattr(joblib, "Parallel", Recording)
    done = list(_local(_zero_shot_units(units), jobs))
    assert len(done) == units
    assert started == ([] if workers is None else [workers])  # one unit runs here: no worker at all


def test_jobs_are_bounded(tmp_path: Path) -> None:
    with pytest.raises(LimitError, match=f"jobs must be an integer from 1 to {MAX_JOBS}"):
        run_grid(CONFIG, tmp_path, jobs=MAX_JOBS + 1)
    with pytest.raises(LimitError, match="jobs must be"):
        run_grid(CONFIG, tmp_path, jobs=0)


def test_a_huge_run_file_is_refused_unread(tmp_path: Path) -> None:
    config = BenchConfig("office", ("1",), ("sm",), (0,), LearningConfig(steps=0))
    path = tmp_path / "runs" / "1" / "sm" / "seed-0.json"
    path.parent.mkdir(parents=True)
    with open(path, "wb") as handle:  # sparse: nothing is written, and nothing may be read
        handle.truncate(MAX_INPUT_BYTES + 1)
    with pytest.raises(LimitError, match="the most smc reads"):
        pending_units(config, tmp_path)


def test_overflowing_numbers_are_null_in_the_summary_never_infinity() -> None:
    runs = run_unit(_zero_shot_units(1)[0]) * 2
    huge = [replace(run, seed=seed, returns=((1e308,),), optimum=(1e-300,), seconds=5e-324)
            for seed, run in enumerate(runs)]
    table = rows(huge)
    assert table[0]["normalised_return"] is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the overflow is expected there: no numpy warning reaches the terminal
        summary = summarise(huge)[0].to_json()
    assert summary["initial"] is None and summary["final"] is None
    json.dumps(summary, allow_nan=False)  # strict JSON: raises on NaN or infinity
    json.dumps(table, allow_nan=False)


@pytest.mark.parametrize(("address", "message"), [
    ("127.0.0.1:abc", "the port must be a number from 1 to 65535, got 'abc'"),
    ("127.0.0.1:0", "the port must be"),
    ("127.0.0.1:65536", "the port must be"),
    ("ray://127.0.0.1:abc", "the port must be"),
    ("127.0.0.1:\u00b2", "the port must be"),  # a digit to str.isdigit, not to int
    ("head", "is not auto, local, HOST:PORT or ray://HOST:PORT"),
    (":6379", "is not auto, local"),
    ("http://head:6379", "is not auto, local"),
])
def test_bad_ray_addresses_are_refused_before_anything(address: str, message: str) -> None:
    with pytest.raises(InputError, match=re.escape(message)):
        ray_address(address)


def test_the_ray_backend_without_ray_says_what_to_install(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(__import__("sys").modules, "ray", None)
    config = BenchConfig("office", ("1",), ("sm",), (0,), LearningConfig(steps=0))
    with pytest.raises(InputError) as refused:
        run_grid(config, tmp_path / "out", backend="ray")
    assert (refused.value.message, refused.value.hint) == ("--backend ray needs Ray", "pip install 'smc[ray]'")


def test_good_ray_addresses_and_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    for address in ("auto", "local", "head:6379", "ray://head:10001", "[::1]:6379"):
        assert ray_address(address) == address
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    assert ray_address(None) is None
    monkeypatch.setenv("RAY_ADDRESS", "head:abc")
    with pytest.raises(InputError, match="the port must be"):
        ray_address(None)


def _unit_returns(method_name: str, learning: LearningConfig, experiment: str = "3") -> np.ndarray:
    (unit,) = pending_units(BenchConfig("office", (experiment,), (method_name,), (0, 1), learning), Path("absent"))
    return np.array([run.returns for run in run_unit(unit)])  # (seeds, E, T)


def test_zero_shot_methods_and_learners_are_measured_by_one_rule() -> None:
    exploring = LearningConfig(steps=0, eval_epsilon=0.3)
    greedy = LearningConfig(steps=0)
    sm, ql_sm = _unit_returns("sm", exploring), _unit_returns("ql-sm", exploring)
    # QL-SM has learned nothing at step 0: it is the skill machine, and meets the same exploration draws.
    assert np.array_equal(sm, ql_sm)
    for name in ("sm", "planner"):
        explored, exact = _unit_returns(name, exploring), _unit_returns(name, greedy)
        assert explored[0, 0, 0] != explored[1, 0, 0]  # each seed its own draws
        assert (explored < exact).all()  # exploring is worth less than the greedy policy, planner included


@pytest.mark.parametrize("experiment", ["1", "3"])
def test_the_planner_is_measured_as_the_executor_runs_it(experiment: str) -> None:
    from smc.bench.methods import experiment_context
    from smc.runtime.execute import execute

    context = experiment_context("office", experiment)
    starts = list(context.product.starts)
    episodes = execute(context.machines[0], context.primitives, context.env, episodes=len(starts),
                       start_states=starts, max_steps=1000, planner="global")
    measured = _unit_returns("planner", LearningConfig(steps=0), experiment)
    assert measured[:, 0, 0] == pytest.approx([np.mean([e.discounted_return for e in episodes])] * 2, abs=1e-12)


def test_a_run_made_before_a_setting_existed_runs_again(tmp_path: Path) -> None:
    config = BenchConfig("office", ("1",), ("hrm",), (0, 1), LearningConfig(steps=200, eval_every=100))
    run_grid(config, tmp_path)
    path = tmp_path / "runs" / "1" / "hrm" / "seed-1.json"
    data = json.loads(path.read_text())
    del data["learning"]["controller_learning_rate"]  # made when HRM's controller had the options' rate
    path.write_text(json.dumps(data))
    assert [u.seeds for u in pending_units(config, tmp_path)] == [(1,)]


def test_force_runs_stored_runs_again_and_each_unit_is_reported_as_it_finishes(tmp_path: Path) -> None:
    config = BenchConfig("office", ("1",), ("sm",), (0, 1), LearningConfig(steps=0))
    seen: list = []

    def report(unit, left: int) -> None:
        seen.append(((unit.experiment, unit.method, unit.seeds), left))

    for force, ran in ((False, True), (False, False), (True, True)):  # first run; all stored; forced
        seen.clear()
        run_grid(config, tmp_path, force=force, on_unit=report)
        assert seen == ([(("1", "sm", (0, 1)), 0)] if ran else [])


def test_a_stored_run_of_other_tasks_is_refused_naming_them(tmp_path: Path) -> None:
    config = BenchConfig("office", ("1",), ("sm",), (0,), LearningConfig(steps=0))
    run_grid(config, tmp_path)
    path = tmp_path / "runs" / "1" / "sm" / "seed-0.json"
    data = json.loads(path.read_text())
    data["tasks"] = ["coffee", "mail"]
    for name in ("returns", "success"):
        data[name] = [row * 2 for row in data[name]]
    data["optimum"] = data["optimum"] * 2
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match="tasks: coffee, mail are not experiment 1's tasks"):
        pending_units(config, tmp_path)
