"""Which folders a benchmark writes into, and which run files it refuses before any run, checked in this process.

tests/cli/test_bad_inputs.py checks the same refusals through ``smc bench``
in a subprocess; these call the checks themselves, so a mutation tester
(benchmarks/mutation.py), which sees only in-process calls, runs them too.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from smc.bench.folder import SUMMARY_SCHEMA, check_results_directory, check_run_files, is_results_folder, run_path
from smc.errors import InputError


def _folder(root: Path, *names: str) -> Path:
    for name in names:
        path = root / name
        if name.endswith("/"):
            path.mkdir(parents=True)
        else:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text("")
    return root


@pytest.mark.parametrize(("names", "own"), [
    ((), True),
    (("runs/",), True),  # an unfinished benchmark: its runs, no summary yet
    (("runs/", "results.csv", ".results.csv.1a2b.tmp"), True),  # what a write killed half-way leaves
    (("runs/", ".notes.txt.1a2b.tmp"), False),  # a temporary file, but not of a file smc bench writes
    (("runs/", "notes.txt"), False),
    (("results.csv",), False),  # a name smc bench writes, but nothing of a benchmark: the user's
])
def test_a_folder_is_a_benchmarks_by_its_names(tmp_path: Path, names: tuple[str, ...], own: bool) -> None:
    assert is_results_folder(_folder(tmp_path / "out", *names) if names else tmp_path) is own


def test_a_finished_benchmark_is_known_by_its_summary_and_a_fifo_is_not_one(tmp_path: Path) -> None:
    done = tmp_path / "done"
    done.mkdir()
    (done / "summary.json").write_text(json.dumps({"schema": SUMMARY_SCHEMA}))
    assert is_results_folder(done)
    fifo = tmp_path / "fifo"
    fifo.mkdir()
    os.mkfifo(fifo / "summary.json")  # read as a summary it would block: refused unread
    assert not is_results_folder(fifo)
    with pytest.raises(InputError, match="is not a benchmark's folder"):
        check_results_directory(fifo)


def test_a_run_file_in_the_way_is_refused_before_any_run(tmp_path: Path) -> None:
    (tmp_path / "runs").mkdir()
    (tmp_path / "runs" / "1").write_text("")  # a file where the experiment's folder goes
    with pytest.raises(InputError, match=r"cannot write runs into .*runs/1/ql: .*runs/1 is not a directory"):
        check_run_files([run_path(tmp_path, "1", "ql", 0)])
    run = run_path(tmp_path, "2", "ql", 0)
    run.mkdir(parents=True)  # a folder where the run file goes
    with pytest.raises(InputError, match="it is a directory"):
        check_run_files([run])
    check_run_files([run_path(tmp_path, "3", "ql", seed) for seed in range(2)])  # folders not made yet: fine
    assert not (tmp_path / "runs" / "3").exists()


def test_run_files_whose_nearest_folder_cannot_be_written_in_are_refused(tmp_path: Path) -> None:
    if os.geteuid() == 0:
        unwritable = Path("/sys")  # permissions do not stop root; sysfs takes no new files (as tests/cli does)
    else:
        unwritable = tmp_path / "ro"
        unwritable.mkdir()
        unwritable.chmod(0o500)
    with pytest.raises(InputError, match="is not writable"):
        check_run_files([run_path(unwritable / "bench", "1", "ql", seed) for seed in range(2)])
