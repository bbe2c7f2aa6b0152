"""Reading big inputs: smc's parser against Spot's and ltlf2dfa's, side by side, with ratios.

Run from the repository root (on a shared machine, under ``nice -n 10``)::

    .venv/bin/python benchmarks/parse.py            # 0.1, 1 and 5 MB formulas, rm-txt files of 3k-12k names
    .venv/bin/python benchmarks/parse.py --quick    # 0.1 and 1 MB only

Formulas, in the syntax every tool reads (``G (p1 -> F q2) & ...``), of two
kinds: *repeated*, a conjunction of safety/response/until clauses over 1,000
propositions (so clauses recur, as in big generated formulas), and
*distinct*, the same shapes with new propositions in every clause (every
node is new: the worst case for hash-consing). Each tool is timed in a
fresh worker process (imports and a warm-up excluded) with a timeout and an
address-space limit:

* ``smc parse``: :func:`smc.logic.parser.parse` (formula and warnings);
* ``smc check``: the whole of ``smc check`` in process: parse the task file,
  classify, print both canonical forms (:func:`smc.logic.report.check_report`);
* ``smc check cmd``: the ``smc check FILE`` command as a user runs it, a
  child process, imports and output included (its CPU time and peak memory);
* ``spot``: ``spot.formula(text)`` (Spot's C++ parser);
* ``ltlf2dfa``: its Lark parser and tree transformer, without MONA.

Times are CPU seconds (``time.process_time``, or the child's user + system
time), the median of a few runs, so that a machine shared with other work
disturbs them less; the ratio column is the peer's time over smc's parse
time (above 1: smc is faster). Peak memory is the worker's resident set,
interpreter included.

rm-txt: ``read_rm_txt`` on generated files of 3,000, 6,000 and 12,000
propositions in three shapes (one label of all literals; one line per
proposition into one target; a chain of states), with the ratio of each
time to the previous size's: about 2 for a doubling means linear.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PARSERS = ("smc parse", "smc check", "smc check cmd", "spot", "ltlf2dfa")
KINDS = ("repeated", "distinct")


def formula_text(megabytes: float, kind: str = "repeated") -> str:
    """About ``megabytes`` MB of formula text every tool reads the same way (``kind``: see the module's text)."""
    shapes = ("G (p{i} -> F q{j})", "(p{i} U q{j}) | X !p{i}", "F (p{i} & X F q{j})", "!p{i} | G (q{j} -> X p{i})")
    parts: list[str] = []
    size = 0
    i = 0
    while size < megabytes * 1_000_000:
        part = shapes[i % 4].format(i=i % 1000, j=(i * 7) % 1000) if kind == "repeated" else shapes[i % 4].format(
            i=i, j=i)
        parts.append(part)
        size += len(part) + 3
        i += 1
    return " & ".join(parts)


def _parse_with(tool: str):
    if tool == "smc parse":
        from smc.logic.parser import parse

        return parse
    if tool == "smc check":
        from smc.logic.formula import to_string, to_unicode
        from smc.logic.report import check_report
        from smc.logic.taskfile import parse_task

        def check(text: str) -> object:
            report = check_report(parse_task(text, "big.ltl"))
            return to_string, to_unicode, report  # (check_report prints both forms into the report)

        return check
    if tool == "smc check cmd":

        def command(text: str) -> object:
            with tempfile.NamedTemporaryFile("w", suffix=".ltl", delete=False) as handle:
                handle.write(text)
            try:
                return subprocess.run([sys.executable, "-m", "smc", "check", handle.name], check=True,
                                      stdout=subprocess.DEVNULL)
            finally:
                os.unlink(handle.name)

        return command
    if tool == "spot":
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            import spot

        return spot.formula
    from ltlf2dfa.parser.ltlf import LTLfParser

    return LTLfParser()


def _cpu_seconds() -> float:
    """This process's CPU time and its finished children's (``smc check cmd`` runs in a child)."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def worker(tool: str, megabytes: float, budget: float, kind: str) -> None:
    """Time one parser on one formula size; print one JSON line."""
    sys.path.insert(0, str(ROOT))
    sys.setrecursionlimit(100_000)  # ltlf2dfa's tree transformer recurses on the formula
    run = _parse_with(tool)
    text = formula_text(megabytes, kind)
    run("G (p1 -> F q2) & (p1 U q2)")  # warm up
    times: list[float] = []
    started = _cpu_seconds()
    while len(times) < 5 and (not times or _cpu_seconds() - started < budget):
        t0 = _cpu_seconds()
        run(text)
        times.append(_cpu_seconds() - t0)
    peak = max(resource.getrusage(who).ru_maxrss for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
    print(json.dumps({"seconds": statistics.median(times), "bytes": len(text), "peak_kb": peak}))


def measure(tool: str, megabytes: float, timeout: float, memory_mb: int, budget: float, kind: str) -> dict | str:
    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))

    command = [sys.executable, __file__, "--worker", tool, str(megabytes), str(budget), kind]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, preexec_fn=limit, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return "timeout"
    if done.returncode != 0:
        tail = done.stderr.strip().splitlines()[-1:] or ["?"]
        return "memory" if "MemoryError" in tail[0] else f"failed ({tail[0][:40]})"
    return json.loads(done.stdout.strip().splitlines()[-1])


def rm_txt_scaling() -> None:
    sys.path.insert(0, str(ROOT))
    from smc.machines.rmtxt import read_rm_txt

    def wide(n: int) -> str:
        label = "&".join(f"p{i}" for i in range(n))
        return f"0\n[1]\n(0,1,'{label}',ConstantRewardFunction(1))\n(0,0,'!p0',ConstantRewardFunction(0))\n"

    def lines_into_one(n: int) -> str:
        return "0\n[1]\n" + "\n".join(f"(0,1,'p{i}',ConstantRewardFunction(1))" for i in range(n)) + "\n"

    def chain(n: int) -> str:
        edges = [f"({i},{i + 1},'p{i}',ConstantRewardFunction({int(i == n - 1)}))\n({i},{i},'!p{i}',"
                 "ConstantRewardFunction(0))" for i in range(n)]
        return f"0\n[{n}]\n" + "\n".join(edges) + "\n"

    print("\nrm-txt import (read_rm_txt), CPU seconds; ratio to the previous size (2 = linear)")
    print(f"{'shape':<22}{'3000':>10}{'6000':>14}{'12000':>14}")
    for name, make in (("one wide label", wide), ("lines into one target", lines_into_one), ("chain of states", chain)):
        cells, previous = [], None
        for n in (3000, 6000, 12000):
            text = make(n)
            t0 = time.process_time()
            read_rm_txt(text)
            seconds = time.process_time() - t0
            cells.append(f"{seconds:.2f}s" + (f" x{seconds / previous:.1f}" if previous else ""))
            previous = seconds
        print(f"{name:<22}" + "".join(f"{c:>14}" if i else f"{c:>10}" for i, c in enumerate(cells)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="0.1 and 1 MB only, no rm-txt")
    parser.add_argument("--timeout", type=float, default=300.0, help="seconds per worker (default 300)")
    parser.add_argument("--memory", type=int, default=8000, help="MB of address space per worker (default 8000)")
    parser.add_argument("--kinds", default=",".join(KINDS), help="formula kinds, comma-separated (default: both)")
    parser.add_argument("--tools", default=",".join(PARSERS), help="tools, comma-separated (default: all)")
    parser.add_argument("--worker", nargs=4, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        tool, megabytes, budget, kind = args.worker
        worker(tool, float(megabytes), float(budget), kind)
        return
    sizes = (0.1, 1.0) if args.quick else (0.1, 1.0, 5.0)
    tools = [tool for tool in PARSERS if tool in args.tools.split(",")]
    print("formula parsing, CPU seconds (MB/s, peak RSS); ratio = peer time / smc parse time")
    print(f"{'size':>15}  " + "".join(f"{tool:>34}" for tool in tools))
    for kind, megabytes in ((kind, megabytes) for kind in args.kinds.split(",") for megabytes in sizes):
        results = {tool: measure(tool, megabytes, args.timeout, args.memory, 5.0, kind) for tool in tools}
        base = results.get("smc parse")
        cells = []
        for tool in tools:
            result = results[tool]
            if isinstance(result, str):
                cells.append(result)
                continue
            rate = result["bytes"] / result["seconds"] / 1e6
            cell = f"{result['seconds']:.2f}s {rate:.1f}MB/s {result['peak_kb'] / 1024:.0f}MB"
            if not tool.startswith("smc") and isinstance(base, dict):
                cell += f" x{result['seconds'] / base['seconds']:.2f}"
            cells.append(cell)
        print(f"{kind:>8} {megabytes:>5}M  " + "".join(f"{c:>34}" for c in cells))
    if not args.quick:
        rm_txt_scaling()


if __name__ == "__main__":
    main()
