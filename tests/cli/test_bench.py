"""``smc bench`` as a user meets it: the table, JSON, resume, and bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from smc.cli.main import cli

SMC = str(Path(sys.executable).with_name("smc"))
TINY = ["--tasks", "1", "--seeds", "2", "--steps", "400", "--eval-every", "200", "--no-plot"]


def bench(*args: str):
    return CliRunner().invoke(cli, ["bench", *args], catch_exceptions=False)


def test_a_tiny_benchmark_prints_the_table_and_json(tmp_path: Path) -> None:
    result = bench("office", *TINY, "--methods", "sm,ql-sm,ql", "-o", str(tmp_path), "--json")
    assert result.exit_code == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["schema"] == "smc.bench-summary/1"
    assert [(s["experiment"], s["method"]) for s in summary["summaries"]] == [("1", "sm"), ("1", "ql-sm"), ("1", "ql")]
    zero_shot, few_shot, plain = summary["summaries"]
    assert few_shot["initial"] >= plain["initial"]
    assert zero_shot["steps_per_second"] is None and plain["steps_per_second"] > 0
    assert "95%" in result.stderr and "QL-SM" in result.stderr
    assert (tmp_path / "results.csv").is_file() and (tmp_path / "table.md").is_file()


def test_a_second_run_resumes_instead_of_learning_again(tmp_path: Path) -> None:
    first = bench("office-sink", *TINY, "--methods", "ql", "-o", str(tmp_path))
    assert first.exit_code == 0, first.stderr
    stored = tmp_path / "runs" / "1" / "ql" / "seed-0.json"
    before = stored.stat().st_mtime_ns
    again = bench("office-sink", *TINY, "--methods", "ql", "-o", str(tmp_path))
    assert again.exit_code == 0 and stored.stat().st_mtime_ns == before
    forced = bench("office-sink", *TINY, "--methods", "ql", "-o", str(tmp_path), "--force")
    assert forced.exit_code == 0 and stored.stat().st_mtime_ns != before


def test_bad_input_is_one_line_and_status_2(tmp_path: Path) -> None:
    file = tmp_path / "file"
    file.write_text("x")
    for args, message in (
        (["office", "--methods", "ql,dqn"], "unknown name 'dqn'"),
        (["office", "--tasks", "5"], "unknown name '5'"),
        (["office", "--methods", "ql,ql"], "repeated"),
        (["office", *TINY, "-o", str(file)], "not a directory"),
        (["office", "--eval-epsilon", "2"], "--eval-epsilon': 2.0 is not in the range 0<=x<=1"),
        (["office", "--band", "sem"], "'sem' is not one of 'ci95', 'std'"),
        (["kitchen"], "Invalid value"),
    ):
        result = bench(*args)
        assert result.exit_code == 2, (args, result.stderr)
        assert message in result.stderr, (args, result.stderr)
        assert "Traceback" not in result.stderr


def test_ray_auto_without_a_cluster_is_one_line_within_seconds(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")  # the test extra installs it
    from ray._private.services import canonicalize_bootstrap_address

    environment = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    try:
        found = canonicalize_bootstrap_address("auto")
    except ConnectionError:
        found = None
    if found is not None or ray.is_initialized():
        pytest.skip(f"a Ray cluster runs on this machine ({found}): auto would find it")
    began = time.monotonic()
    done = subprocess.run([SMC, "bench", "office", "--tasks", "1", "--methods", "sm", "--seeds", "1", "--steps", "0",
                           "--backend", "ray", "--address", "auto", "-o", "out"],
                          cwd=tmp_path, env=environment, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith("smc: error: Ray address auto: no Ray cluster is running on this machine")
    assert len(done.stderr.splitlines()) == 2 and "Traceback" not in done.stderr  # the error and its hint
    assert time.monotonic() - began < 60
    assert list(tmp_path.iterdir()) == [], "no results folder left behind"


def test_the_thesis_evaluation_runs_every_method(tmp_path: Path) -> None:
    result = bench("office", "--tasks", "1", "--seeds", "2", "--steps", "0", "--eval-epsilon", "0.1", "--no-plot",
                   "-o", str(tmp_path), "--json")
    assert result.exit_code == 0, result.stderr
    final = {s["method"]: s["final"] for s in json.loads(result.stdout)["summaries"]}
    assert set(final) == {"sm", "sm-paper", "planner", "ql-sm", "ql", "crm", "hrm", "rs"}
    assert final["planner"] < 0.95 and final["sm"] == pytest.approx(final["ql-sm"])


def test_a_preset_sets_the_runs_settings_and_options_override_it(tmp_path: Path) -> None:
    result = bench("office", "--tasks", "1", "--methods", "ql", "--seeds", "1", "--steps", "200", "--eval-every", "100",
                   "--preset", "jair", "--epsilon", "0.2", "--no-plot", "-o", str(tmp_path))
    assert result.exit_code == 0, result.stderr
    learning = json.loads((tmp_path / "runs" / "1" / "ql" / "seed-0.json").read_text())["learning"]
    assert (learning["initial_q"], learning["learning_rate"], learning["start"], learning["task_order"]) == \
        (2.0, 0.5, "classic", "cycle")
    assert learning["epsilon"] == 0.2
