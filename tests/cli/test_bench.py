"""``smc bench`` as a user meets it: the table, JSON, resume, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from smc.cli.main import cli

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
        (["kitchen"], "Invalid value"),
    ):
        result = bench(*args)
        assert result.exit_code == 2, (args, result.stderr)
        assert message in result.stderr, (args, result.stderr)
        assert "Traceback" not in result.stderr
