"""Mutation testing of one part of smc at a time, with mutmut, against only the tests that cover it.

Run from the repository root, with the ``mutation`` extra installed::

    .venv/bin/python benchmarks/mutation.py smc/skills/compose.py tests/skills/test_compose.py
    .venv/bin/python benchmarks/mutation.py smc/baselines tests/baselines --jobs 2
    .venv/bin/python benchmarks/mutation.py smc/bench tests/bench --only 'smc.bench.results*'
    .venv/bin/python benchmarks/mutation.py smc/bench tests/bench --report    # summarise, run nothing
    # pytest options among the tests: options first, then -- (the Ray test starts a cluster: minutes)
    .venv/bin/python benchmarks/mutation.py --sample 80 --sample-seed 1 --timeout-multiplier 10 -- \
        smc/bench tests/bench tests/cli/test_bench.py --deselect=tests/bench/test_runner.py::test_ray_gives_the_same_numbers

The first argument is a module or a package under ``smc/``; the rest are
the test files or folders that cover it. Why a wrapper rather than a
``[tool.mutmut]`` table in pyproject.toml: mutmut 3 takes what to mutate
and which tests to collect from one fixed configuration, and running the
whole suite for a module is far too slow on two cores (mutmut's first,
unmutated pass alone would take the suite's nine minutes). So each target
gets its own work folder, ``.mutation/<target>/`` (git-ignored), holding
links to the checkout and a ``setup.cfg`` naming that target and its tests;
mutmut copies the tree into ``mutants/`` there, and its results stay there
between runs (a second run retests only what changed; ``--only`` reruns
mutants by name or glob, as ``mutmut run NAME`` does, ``--sample N`` tests
N mutants drawn uniformly (for an estimate where a whole run is too slow:
mutmut starts with the mutants it expects to be quickest), and ``--survivors``
the last run's survivors: mutmut retests a mutant by itself only when its
function changed, not when the tests did). Within those test
files, mutmut runs each mutant against just the tests that called the
mutated function in the unmutated pass.

``PYTHONPATH`` names the mutated copy, so a test that starts ``python -m
smc`` in a subprocess runs the mutant too (mutmut's selection only sees
in-process calls, so such a test kills a mutant only where an in-process
test of the same files also reaches it).

At the end it prints, per file: mutants, killed, survived, timeouts and
the others (no covering test, suspicious), and the survivors by name; show
one with ``mutmut show NAME`` run inside the work folder. Not part of CI's
run: a package takes minutes to an hour.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# What the tests read besides smc and tests/: the grammars, the shipped task
# files, the man pages and the README's figures (copied into mutants/ so the
# tests find them where they look, relative to the repository root).
ALSO_COPY = ("grammars", "tasks", "man", "docs", "README.md", "benchmarks")


def _slug(target: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "-", target.removesuffix(".py")).strip("-")


def _setup_cfg(target: str, tests: list[str], timeout_multiplier: float) -> str:
    """mutmut's configuration for one target (the setup.cfg form: pyproject.toml stays the checkout's own)."""
    pattern = target if target.endswith(".py") else target.rstrip("/") + "/*"
    lines = [
        "[mutmut]",
        "source_paths = smc",
        f"only_mutate = {pattern}",
        "pytest_add_cli_args_test_selection =",
        *(f"    {t}" for t in tests),
        # -p no:cacheprovider: the copies write no .pytest_cache; -x: a
        # mutant is killed by its first failing test.
        "pytest_add_cli_args =",
        "    -p",
        "    no:cacheprovider",
        "    -x",
        "    -q",
        "also_copy =",
        *(f"    {p}" for p in ALSO_COPY),
        # Non-Python changes are tracked by hashing here, not by git: the
        # work folder is inside the checkout but ignored by it.
        "use_git_change_detection = false",
        # A mutant that loops is stopped after 2 x multiplier times its tests'
        # measured time (mutmut's limit is (time + 1 s) x multiplier x 2 CPU
        # seconds; its default multiplier, 15, lets one looping planner mutant
        # cost 15 min; ours is 3 unless --timeout-multiplier says otherwise).
        # Caveat: a module-scoped fixture's cost is counted in one test's
        # time only, so a mutant run without that test can hit the limit while
        # building the fixture (tests/bench's learning runs, which want 10 or
        # more): such timeouts are inconclusive, not kills.
        f"timeout_multiplier = {timeout_multiplier:g}",
        # mutmut's default isolation runs the unmutated passes in its own
        # process and then reaps mutants with os.wait(), which also returns
        # the pid of any other child of that process; joblib's workers (a
        # test's jobs=2 grid) outlive the pass and exit when idle, and mutmut
        # stopped with a KeyError in wait_for_result. Its fork server runs
        # every pass in children and ignores pids it did not start.
        "process_isolation = forkserver",
        "",
    ]
    return "\n".join(lines)


def work_folder(target: str) -> Path:
    return ROOT / ".mutation" / _slug(target)


def prepare(target: str, tests: list[str], timeout_multiplier: float = 3.0) -> Path:
    """The target's work folder: links to the checkout, and its own setup.cfg."""
    work = work_folder(target)
    work.mkdir(parents=True, exist_ok=True)
    for name in ("smc", "tests", "pyproject.toml", *ALSO_COPY):
        link = work / name
        if not link.is_symlink():
            link.symlink_to(ROOT / name)
    (work / "setup.cfg").write_text(_setup_cfg(target, tests, timeout_multiplier))
    # Made before mutmut starts so that Python does not cache "no such
    # folder" for the PYTHONPATH entry that later holds the mutants.
    (work / "mutants").mkdir(exist_ok=True)
    return work


def _results(work: Path, target: str) -> dict[str, dict[str, int | None]]:
    """mutmut's exit code per mutant, per mutated file of the target (from its .meta files)."""
    base = work / "mutants" / target
    metas = sorted(base.rglob("*.py.meta")) if base.is_dir() else [Path(str(base) + ".meta")]
    return {
        str(meta.relative_to(work / "mutants")).removesuffix(".meta"): json.loads(meta.read_text())["exit_code_by_key"]
        for meta in metas
        if meta.exists()
    }


def _status(work: Path, target: str, name: str) -> str:
    from mutmut.stats import status_by_exit_code

    codes = {n: code for per_file in _results(work, target).values() for n, code in per_file.items()}
    return str(status_by_exit_code[codes[name]])


def survivors(work: Path, target: str) -> list[str]:
    from mutmut.stats import status_by_exit_code

    return sorted(
        name
        for codes in _results(work, target).values()
        for name, code in codes.items()
        if status_by_exit_code[code] == "survived"
    )


def sample(work: Path, target: str, size: int, seed: int) -> list[str]:
    """``size`` of the target's mutants drawn uniformly (seeded): an unbiased estimate where all would take too long.

    mutmut runs the mutants it expects to be fastest first, so stopping a
    full run early measures the cheapest ones; a uniform draw does not.
    """
    names = sorted(name for codes in _results(work, target).values() for name in codes)
    return sorted(random.Random(seed).sample(names, min(size, len(names))))


def _count(codes: dict[str, int | None]) -> Counter[str]:
    from mutmut.stats import status_by_exit_code

    return Counter(status_by_exit_code[code] for code in codes.values())


def summarise(work: Path, target: str, drawn: list[str] | None = None) -> None:
    """Print the counts per file (and over the sample, if one was drawn), then the survivors by name."""

    total: Counter[str] = Counter()
    print(f"{'file':<40} {'mutants':>8} {'killed':>7} {'survived':>9} {'timeout':>8} {'other':>6}")
    for name, codes in _results(work, target).items():
        counts = _count(codes)
        other = len(codes) - counts["killed"] - counts["survived"] - counts["timeout"]
        print(f"{name:<40} {len(codes):>8} {counts['killed']:>7} {counts['survived']:>9} {counts['timeout']:>8} {other:>6}")
        total.update(counts)
        total["all"] += len(codes)
    other = total["all"] - total["killed"] - total["survived"] - total["timeout"]
    print(f"{'total':<40} {total['all']:>8} {total['killed']:>7} {total['survived']:>9} {total['timeout']:>8} {other:>6}")
    for status in sorted(set(total) - {"all", "killed", "survived", "timeout"}):
        print(f"  {status}: {total[status]}")
    if drawn:
        codes = {name: code for per_file in _results(work, target).values() for name, code in per_file.items()}
        counts = _count({name: codes[name] for name in drawn})
        print(f"sample of {len(drawn)}: " + ", ".join(f"{status} {n}" for status, n in sorted(counts.items())))
    left = survivors(work, target)
    if left:
        print(f"survivors (`mutmut show NAME` in {work.relative_to(ROOT)}):")
        for name in left:
            print("  ", name)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("target", help="a module or package under smc/, e.g. smc/runtime/planner.py")
    parser.add_argument("tests", nargs="*", help="the test files or folders that cover it (not with --report)")
    parser.add_argument("--jobs", type=int, default=1, help="mutants tested at once (default 1: the box is shared)")
    parser.add_argument("--only", nargs="*", default=(), help="mutant names or globs to (re)run, as mutmut run takes")
    parser.add_argument(
        "--survivors", action="store_true",
        help="retest the last run's survivors (after changing the tests); with --sample, those drawn",
    )
    parser.add_argument("--sample", type=int, help="test only this many mutants, drawn uniformly (seeded)")
    parser.add_argument("--sample-seed", type=int, default=0, help="the draw's seed (default 0)")
    parser.add_argument("--report", action="store_true", help="summarise the last run's results, run nothing")
    parser.add_argument(
        "--timeout-multiplier", type=float, default=3.0,
        help="mutmut's timeout_multiplier (default 3; more where module fixtures learn, as tests/bench's do)",
    )
    args = parser.parse_args(argv)
    target = args.target.rstrip("/")
    if not target.startswith("smc") or not (ROOT / target).exists():
        parser.error(f"{target}: not a module or package of smc in {ROOT}")
    drawn = None
    if args.report:
        work = work_folder(target)
        if args.sample:
            drawn = sample(work, target, args.sample, args.sample_seed)
        summarise(work, target, drawn)
        return 0
    if not args.tests:
        parser.error("name the test files or folders that cover the target")
    work = prepare(target, args.tests, args.timeout_multiplier)
    env = dict(os.environ, PYTHONPATH=str(work / "mutants"), OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    started = time.monotonic()
    command = [sys.executable, "-m", "mutmut", "run", "--max-children", str(args.jobs)]
    names = [*args.only, *(survivors(work, target) if args.survivors and not args.sample else ())]
    if args.sample:
        if not _results(work, target):
            # mutmut names the mutants as it makes them: make them (and measure the tests) without running
            # any, by asking for a name none has (mutmut then stops with an assertion, after saving them).
            subprocess.run([*command, "smc.no-such-mutant*"], cwd=work, env=env, capture_output=True)
            if not _results(work, target):
                parser.error(f"mutmut made no mutants of {target} (run it without --sample to see why)")
        drawn = sample(work, target, args.sample, args.sample_seed)
        # With --survivors, the drawn mutants that survived or had no test are retested too.
        again = {"not checked", "survived", "no tests"} if args.survivors else {"not checked"}
        names += [name for name in drawn if _status(work, target, name) in again]
    if (args.survivors or args.sample) and not names:
        print("nothing left to test")
    else:
        status = subprocess.run([*command, *names], cwd=work, env=env).returncode
        print(f"mutmut exited {status} after {time.monotonic() - started:.0f} s wall time")
    summarise(work, target, drawn)
    return 0


if __name__ == "__main__":
    sys.exit(main())
