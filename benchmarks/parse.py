"""Reading big inputs: smc's parser against Spot's and ltlf2dfa's, side by side, with ratios.

Run from the repository root (on a shared machine, under ``nice -n 10``)::

    .venv/bin/python benchmarks/parse.py            # 0.1, 1 and 5 MB formulas, rm-txt files of 3k-12k names
    .venv/bin/python benchmarks/parse.py --quick    # 0.1 and 1 MB only

Against another checkout of smc (a parser being replaced, say, kept in a
git worktree: ``git worktree add /tmp/parse-old COMMIT``), side by side::

    .venv/bin/python benchmarks/parse.py --old /tmp/parse-old --quick --tools "smc parse"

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

Startup (always, first): each shipped task (``tasks/*/*.ltl``) parsed by
``parse_task`` after import (the slowest task's median, in ms, the least of
three fresh workers'), and the CPU time of the ``smc check`` process on a
shipped task (median of 15 runs).
With ``--old``, every smc row is also measured with the other checkout's
code, and a ratio (this checkout's time over the old one's) is printed.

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
                                      stdout=subprocess.DEVNULL, cwd=sys.path[0])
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


def worker(tool: str, megabytes: float, budget: float, kind: str, source: str) -> None:
    """Time one parser on one formula size with the smc of checkout ``source``; print one JSON line."""
    sys.path.insert(0, source)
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


def measure(tool: str, megabytes: float, timeout: float, memory_mb: int, budget: float, kind: str,
            source: Path = ROOT) -> dict | str:
    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))

    command = [sys.executable, __file__, "--worker", tool, str(megabytes), str(budget), kind, str(source)]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=timeout, preexec_fn=limit, cwd=ROOT)
    except subprocess.TimeoutExpired:
        return "timeout"
    if done.returncode != 0:
        tail = done.stderr.strip().splitlines()[-1:] or ["?"]
        return "memory" if "MemoryError" in tail[0] else f"failed ({tail[0][:40]})"
    return json.loads(done.stdout.strip().splitlines()[-1])


def task_worker(source: str) -> None:
    """The slowest shipped task's median ``parse_task`` time after import, with the smc of ``source``; one JSON line."""
    sys.path.insert(0, source)
    from smc.logic.taskfile import parse_task

    medians = {}
    for path in sorted((ROOT / "tasks").glob("*/*.ltl")):
        text = path.read_text(encoding="utf-8")
        parse_task(text, str(path))  # the first parse of a syntax loads its parser: part of import
        times = []
        for _ in range(50):
            t0 = time.process_time()
            parse_task(text, str(path))
            times.append(time.process_time() - t0)
        medians[path.relative_to(ROOT).as_posix()] = statistics.median(times)
    slowest = max(medians, key=medians.__getitem__)
    print(json.dumps({"tasks": len(medians), "slowest": slowest, "seconds": medians[slowest]}))


def check_process(source: Path, runs: int = 15) -> float:
    """Median CPU seconds (user + system) of the ``smc check`` process on a shipped task, imports included."""
    task = ROOT / "tasks" / "office" / "coffee-mail.ltl"
    # An installed smc has its bytecode compiled (pip does it), so the discarded first run may write it here too.
    env = {**{k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}, "PYTHONPATH": str(source)}
    times = []
    for _ in range(runs + 1):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        subprocess.run([sys.executable, "-m", "smc", "check", str(task)], check=True, stdout=subprocess.DEVNULL,
                       cwd=source, env=env)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        times.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return statistics.median(times[1:])  # the first run may write caches (bytecode, the parser's tables)


#: Fresh workers per checkout for the shipped tasks; the least of their medians is kept, since a burst of
#: other work on a shared machine inflates a sub-millisecond CPU time and nothing deflates it.
TASK_WORKERS = 3


def startup(sources: dict[str, Path]) -> None:
    print("startup: slowest shipped task's parse_task after import (median); smc check process CPU time (median)")
    rows: dict[str, tuple[float, float]] = {}
    for label, source in sources.items():
        workers = [
            json.loads(subprocess.run([sys.executable, __file__, "--task-worker", str(source)], capture_output=True,
                                      text=True, check=True, cwd=ROOT).stdout.strip().splitlines()[-1])
            for _ in range(TASK_WORKERS)
        ]
        task = min(workers, key=lambda worker: worker["seconds"])
        rows[label] = (task["seconds"], check_process(source))
        print(f"{label:>6}: {task['tasks']} tasks, slowest {task['slowest']} {task['seconds'] * 1e3:.3f} ms; "
              f"smc check {rows[label][1] * 1e3:.0f} ms CPU")
    if "old" in rows:
        (new_task, new_check), (old_task, old_check) = rows["new"], rows["old"]
        print(f" ratio: task x{new_task / old_task:.2f}; smc check x{new_check / old_check:.2f} "
              f"({(new_check - old_check) * 1e3:+.0f} ms)")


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
    parser.add_argument("--old", type=Path, help="another checkout of smc to measure side by side (its smc rows)")
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    parser.add_argument("--task-worker", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        tool, megabytes, budget, kind, source = args.worker
        worker(tool, float(megabytes), float(budget), kind, source)
        return
    if args.task_worker:
        task_worker(args.task_worker)
        return
    sources = {"new": ROOT, **({"old": args.old.resolve()} if args.old else {})}
    startup(sources)
    sizes = (0.1, 1.0) if args.quick else (0.1, 1.0, 5.0)
    tools = [tool for tool in PARSERS if tool in args.tools.split(",")]
    if args.old:  # every smc row again, with the other checkout's code
        tools = [variant for tool in tools for variant in ((tool, f"old {tool}") if tool.startswith("smc") else (tool,))]
    print("formula parsing, CPU seconds (MB/s, peak RSS); ratio = peer time / smc parse time; on an smc row "
          "with --old, this checkout's time / the old one's")
    print(f"{'size':>15}  " + "".join(f"{tool:>34}" for tool in tools))
    for kind, megabytes in ((kind, megabytes) for kind in args.kinds.split(",") for megabytes in sizes):
        results = {tool: measure(tool.removeprefix("old "), megabytes, args.timeout, args.memory, 5.0, kind,
                                 sources["old" if tool.startswith("old ") else "new"]) for tool in tools}
        base = results.get("smc parse")
        cells = []
        for tool in tools:
            result = results[tool]
            if isinstance(result, str):
                cells.append(result)
                continue
            rate = result["bytes"] / result["seconds"] / 1e6
            cell = f"{result['seconds']:.2f}s {rate:.1f}MB/s {result['peak_kb'] / 1024:.0f}MB"
            old = results.get(f"old {tool}")
            if not tool.startswith(("smc", "old ")) and isinstance(base, dict):
                cell += f" x{result['seconds'] / base['seconds']:.2f}"
            elif isinstance(old, dict):  # this checkout over the old one
                cell += f" x{result['seconds'] / old['seconds']:.2f}"
            cells.append(cell)
        print(f"{kind:>8} {megabytes:>5}M  " + "".join(f"{c:>34}" for c in cells))
    if not args.quick:
        rm_txt_scaling()


if __name__ == "__main__":
    main()
