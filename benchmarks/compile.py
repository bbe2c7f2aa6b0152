"""Compile times of smc against ltlf2dfa (with MONA) and Spot, side by side, with ratios.

Run from the repository root::

    .venv/bin/python benchmarks/compile.py                 # paper tasks, then every family (long)
    .venv/bin/python benchmarks/compile.py --quick         # paper tasks and small family sizes
    .venv/bin/python benchmarks/compile.py --families U-right,and-F --sizes 2-16
    .venv/bin/python benchmarks/compile.py --sets          # published LTLf sets against MONA
    .venv/bin/python benchmarks/compile.py --families all --json out.json --plot out.png

Three modes, any combination:

- **Paper tasks** (the shipped ``tasks/``): each tool in a fresh worker
  process, so its peak memory can be shown.
- **Families** (``tests/automata/families.py``: chains and nestings of every
  operator, with and without Boolean context, at growing sizes): per family
  and size, the time of each tool and the ratio peer time / smc time, plus
  the verdict the compiler is held to: at every size where a peer finishes,
  smc at least as fast as the faster peer. A tool that times out at one
  size is not run at larger ones. ``--plot`` draws smc's time against the
  minimal DFA's size (matplotlib is needed for the picture only).
- **Sets** (``benchmarks/ltlf-sets.tsv.xz``, see ``collect_sets.py``):
  every published formula against MONA, per formula and per set.

Tools, all timed *in process* after a warm-up (imports excluded), best of
several runs within a time budget, in CPU seconds (the worker's and MONA's,
so that other work on a shared machine counts as little as it can) from
50 ms on and in wall-clock seconds below (CPU clocks can tick in 4 ms steps): ``smc`` from formula text to a minimal DFA
that can be run (parse included; numbered as MONA's is, in its own order:
a product kept factored is numbered in the order it is counted,
``translate(..., canonical_numbering=False)``, its edges made when read; every other
automaton is numbered canonically, with every edge's letters as a BDD); ``ltlf2dfa`` from text to its DOT output (parse, MONA
program, MONA run, guards simplified with sympy); ``mona`` the same without
the DOT conversion (parse, MONA program, MONA run: MONA's own time through
ltlf2dfa's translation); ``spot`` from text to ``to_finite(translate(
from_ltlf(f), "deterministic", "sbacc"))``. smc's DFA keeps each edge's
letters as a BDD and writes its labels when first read, as Spot's automaton
keeps BDD labels; ``--labels`` times smc with every label written too
(what ``smc compile --emit dfa`` needs). Each tool runs in its own worker
process with a wall-clock timeout and an address-space limit; a worker that
times out or runs out of memory is replaced.

States: smc counts its complete minimal DFA (with the rejecting sink);
ltlf2dfa's and MONA's DFAs are complete too, with MONA's extra initial
state; Spot's finite automaton omits the sink.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import select
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SETS_FILE = ROOT / "benchmarks" / "ltlf-sets.tsv.xz"
TOOLS = ("smc", "ltlf2dfa", "mona", "spot")
PEERS_OF_FAMILIES = ("ltlf2dfa", "spot")


def paper_tasks() -> list[tuple[str, str]]:
    from smc.logic.formula import to_string
    from smc.logic.taskfile import read_task

    return [
        (f"{path.parent.name}/{path.stem}", to_string(read_task(path).formula))
        for path in sorted((ROOT / "tasks").rglob("*.ltl"))
    ]


def families() -> dict:
    from tests.automata.families import FAMILIES

    return FAMILIES


def published_sets() -> list[tuple[str, str, str]]:
    import lzma

    text = lzma.decompress(SETS_FILE.read_bytes()).decode()
    return [tuple(line.split("\t", 2)) for line in text.splitlines()]  # type: ignore[misc]


# ------------------------------------------------------------------ tools (run inside workers)


def _run_smc(text: str) -> int:
    from smc.automata import translate
    from smc.logic.parser import parse_formula

    dfa = translate(parse_formula(text), max_states=1_000_000, canonical_numbering=False)
    _ = dfa.accepting  # numbered and runnable, as MONA's DFA is (a product kept factored is numbered when read)
    return dfa.states


def _run_smc_labels(text: str) -> int:
    from smc.automata import translate
    from smc.logic.parser import parse_formula

    dfa = translate(parse_formula(text), max_states=1_000_000)
    _ = dfa.edges  # every label written, as --emit dfa needs them
    return dfa.states


def _run_ltlf2dfa(text: str) -> int:
    from ltlf2dfa.parser.ltlf import LTLfParser

    from smc.automata.peer_syntax import to_ltlf2dfa
    from smc.logic.parser import parse_formula

    try:
        dot = LTLfParser()(to_ltlf2dfa(parse_formula(text))).to_dfa()
    except TypeError:  # ltlf2dfa's own 30 s MONA timeout, or MONA dying, surfaces as this
        raise RuntimeError("no DFA from MONA") from None
    return len({int(n) for n in re.findall(r"(\d+) -> (\d+)", dot) for n in n})


_MONA_FILE = Path(tempfile.gettempdir()) / f"smc-bench-{os.getpid()}.mona"


def _run_mona(text: str) -> int:
    from ltlf2dfa.base import MonaProgram
    from ltlf2dfa.parser.ltlf import LTLfParser

    from smc.automata.peer_syntax import to_ltlf2dfa
    from smc.logic.parser import parse_formula

    _MONA_FILE.write_text(MonaProgram(LTLfParser()(to_ltlf2dfa(parse_formula(text)))).mona_program())
    out = subprocess.run(["mona", "-q", "-u", "-w", str(_MONA_FILE)], capture_output=True, text=True).stdout
    found = re.search(r"Automaton has (\d+) states", out)
    if found is None:
        if "unsatisfiable" in out:
            return 1
        raise RuntimeError("no DFA from MONA")
    return int(found.group(1))


def _run_spot(text: str) -> int:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import spot

    from smc.automata.peer_syntax import to_spot
    from smc.logic.parser import parse_formula

    formula = spot.from_ltlf(to_spot(parse_formula(text)))
    return spot.to_finite(spot.translate(formula, "deterministic", "sbacc")).num_states()


#: CPU times are trusted from this many seconds on (the clock ticks at 250 Hz on some machines).
CPU_RESOLUTION = 0.05


def _cpu_seconds() -> float:
    """CPU time of this worker and its finished children (MONA): load from other processes does not count."""
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


RUNNERS = {
    "smc": _run_smc, "smc-labels": _run_smc_labels, "ltlf2dfa": _run_ltlf2dfa, "mona": _run_mona, "spot": _run_spot,
}


def _runner(tool: str, args: argparse.Namespace) -> str:
    """The worker's runner for ``tool``: smc's writes every label under ``--labels``."""
    return "smc-labels" if tool == "smc" and args.labels else tool


def serve(tool: str, runners: dict | None = None) -> None:
    """Worker loop: one JSON job per stdin line, one JSON result per stdout line (``runners``: default :data:`RUNNERS`).

    The results go to a copy of the original stdout and file descriptor 1
    becomes stderr: a peer that prints (in Python or in C) must not put a
    line the driver would read as a result (a family run once died on one).
    """
    results = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    sys.path.insert(0, str(ROOT))
    run = (runners or RUNNERS)[tool]
    run("F a")  # warm up: imports, parsers, sympy for ltlf2dfa
    for line in sys.stdin:
        job = json.loads(line)
        # The CPU budget is enforced by the kernel (SIGXCPU), the wall clock only by the driver.
        used = resource.getrusage(resource.RUSAGE_SELF)
        ceiling = int(used.ru_utime + used.ru_stime + job["timeout"]) + 2
        resource.setrlimit(resource.RLIMIT_CPU, (ceiling, resource.RLIM_INFINITY))
        walls: list[float] = []
        cpus: list[float] = []
        states = 0
        started = time.perf_counter()
        while len(walls) < job["repeat"] and (not walls or time.perf_counter() - started < job["budget"]):
            wall, cpu = time.perf_counter(), _cpu_seconds()
            states = run(job["formula"])
            walls.append(time.perf_counter() - wall)
            cpus.append(_cpu_seconds() - cpu)
        # CPU time ignores the rest of a shared machine but ticks in 4 ms steps
        # here; below CPU_RESOLUTION the best wall time of the runs is used.
        times = cpus if min(cpus) >= CPU_RESOLUTION else walls
        peak = max(
            resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
            resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss,
        )
        print(json.dumps({"seconds": min(times), "runs": len(walls), "states": states, "peak_kb": peak}), file=results, flush=True)


# ------------------------------------------------------------------ driver


@dataclass
class Result:
    seconds: float | None
    states: int | None
    peak_mb: float | None = None
    failure: str | None = None

    def time_text(self) -> str:
        if self.failure:
            return self.failure
        assert self.seconds is not None
        return f"{self.seconds * 1e3:.2f} ms" if self.seconds < 1 else f"{self.seconds:.2f} s"


class Worker:
    """One tool's worker process, replaced after a timeout or a crash (``script --serve TOOL``: this file's by default)."""

    def __init__(self, tool: str, memory_mb: int, script: str = __file__) -> None:
        self.tool = tool
        self.memory_mb = memory_mb
        self.script = script
        self.process: subprocess.Popen | None = None
        self.warming = False

    def _start(self) -> subprocess.Popen:
        limit = self.memory_mb * 2**20

        def restrict() -> None:
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

        return subprocess.Popen(
            [sys.executable, self.script, "--serve", self.tool],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            preexec_fn=restrict, start_new_session=True, cwd=ROOT,
        )

    def stop(self) -> None:
        if self.process is not None:
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            self.process.wait()
            self.process = None

    def measure(self, text: str, timeout: float, budget: float, repeat: int = 25) -> Result:
        if self.process is None:
            self.process, self.warming = self._start(), True
        process = self.process
        assert process.stdin is not None and process.stdout is not None and process.stderr is not None
        # Times are CPU seconds; the wall-clock guard only stops runaway workers,
        # so it allows for a loaded machine (and for a new worker's warm-up).
        deadline = time.monotonic() + 4 * timeout + (30 if self.warming else 0)
        self.warming = False
        try:
            job = {"formula": text, "budget": budget, "repeat": repeat, "timeout": timeout}
            process.stdin.write(json.dumps(job) + "\n")
            process.stdin.flush()
        except BrokenPipeError:
            pass
        ready, _, _ = select.select([process.stdout], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            self.stop()
            return Result(None, None, failure=f"timeout>{timeout:g}s")
        line = process.stdout.readline()
        if not line:
            error = process.stderr.read()
            self.stop()
            if process.returncode == -signal.SIGXCPU:
                return Result(None, None, failure=f"timeout>{timeout:g}s")
            if "MemoryError" in error or "bad_alloc" in error or "out of memory" in error:
                return Result(None, None, failure=f"memory>{self.memory_mb}MB")
            if "no DFA from MONA" in error:
                return Result(None, None, failure="no DFA")
            last = error.strip().splitlines()[-1:] or [f"exit status {process.returncode}"]
            print(f"{self.tool} failed: {last[0][:200]}", file=sys.stderr)
            return Result(None, None, failure="failed")
        data = json.loads(line)
        if data["seconds"] > timeout:
            return Result(None, None, failure=f"timeout>{timeout:g}s")
        return Result(data["seconds"], data["states"], data["peak_kb"] / 1024)


def measure_fresh(tool: str, text: str, timeout: float, memory_mb: int, budget: float) -> Result:
    """One measurement in a worker of its own (so that its peak memory is this formula's)."""
    worker = Worker(tool, memory_mb)
    try:
        return worker.measure(text, timeout, budget)
    finally:
        worker.stop()


def _ratio(ours: Result, other: Result) -> float | None:
    if ours.seconds and other.seconds:
        return other.seconds / ours.seconds
    return None


def run_paper(args: argparse.Namespace, tools: list[str]) -> None:
    cases = paper_tasks()
    peers = [t for t in tools if t != "smc"]
    header = f"{'task':28} " + " ".join(f"{t:>12} {'states':>6} {'MB':>5}" for t in tools)
    header += "".join(f" {'x ' + t:>10}" for t in peers)
    print(header)
    print("-" * len(header))
    ratios: dict[str, list[float]] = {t: [] for t in peers}
    ours_times = []
    for name, text in cases:
        results = {t: measure_fresh(_runner(t, args), text, args.timeout, args.memory, args.budget) for t in tools}
        line = f"{name:28} " + " ".join(
            f"{r.time_text():>12} {r.states if r.states is not None else '-':>6} "
            f"{f'{r.peak_mb:.0f}' if r.peak_mb else '-':>5}"
            for r in results.values()
        )
        for tool in peers:
            ratio = _ratio(results["smc"], results[tool]) if "smc" in results else None
            line += f" {ratio:>9.1f}x" if ratio else f" {'-':>10}"
            if ratio:
                ratios[tool].append(ratio)
        if "smc" in results and results["smc"].seconds:
            ours_times.append(results["smc"].seconds)
        print(line, flush=True)
    print()
    for tool, values in ratios.items():
        if values:
            print(
                f"paper tasks, {tool} time / smc time: median {statistics.median(values):.1f}x, "
                f"min {min(values):.1f}x, max {max(values):.1f}x over {len(values)} tasks"
            )
    if ours_times:
        print(f"paper tasks, smc median time: {statistics.median(ours_times) * 1e3:.2f} ms")
    print()


def _sizes(text: str) -> list[int]:
    low, _, high = text.partition("-")
    return list(range(int(low), int(high or low) + 1))


def run_families(args: argparse.Namespace, tools: list[str], record: list[dict]) -> None:
    table = families()
    names = list(table) if args.families == "all" else args.families.split(",")
    sizes = _sizes(args.sizes)
    workers = {t: Worker(_runner(t, args), args.memory) for t in tools}
    peers = [t for t in tools if t != "smc"]
    misses: list[str] = []
    worst: tuple[float, str, list] = (0.0, "", [])
    try:
        for name in names:
            given_up: set[str] = set()
            rows = []
            for n in sizes:
                text = table[name](n)
                results = {}
                for tool in tools:
                    if tool in given_up:
                        results[tool] = Result(None, None, failure="skipped")
                        continue
                    results[tool] = workers[tool].measure(text, args.timeout, args.budget)
                    if results[tool].failure:
                        given_up.add(tool)
                ours = results.get("smc")
                finished = [results[t].seconds for t in peers if results[t].seconds]
                verdict = ""
                if ours is not None:
                    if ours.seconds and finished and ours.seconds > min(finished):
                        verdict = f"SLOWER ({min(finished) / ours.seconds:.2f}x the faster peer)"
                        misses.append(f"{name}-{n}")
                    elif not ours.seconds and finished:
                        verdict = "MISSES (a peer finished)"
                        misses.append(f"{name}-{n}")
                rows.append((n, results, verdict))
                record.append({
                    "family": name, "size": n, "formula": text,
                    **{t: asdict(r) for t, r in results.items()},
                })
                if all(t in given_up for t in tools):
                    break
            print(f"{name}: {table[name](3)}  (size 3)")
            for n, results, verdict in rows:
                line = f"  {n:>3} " + " ".join(
                    f"{t} {r.time_text():>10} {r.states if r.states is not None else '-':>6}"
                    for t, r in results.items() if r.failure != "skipped"
                )
                for tool in peers:
                    ratio = _ratio(results["smc"], results[tool]) if "smc" in results else None
                    if ratio:
                        line += f"  x{tool} {ratio:.1f}"
                print(line + (f"  {verdict}" if verdict else ""), flush=True)
            if "smc" in tools:
                small = [(n, r["smc"]) for n, r, _ in rows if r["smc"].states is not None and r["smc"].states < 50]
                if small and max(n for n, _ in small) >= sizes[-1] and small[-1][1].seconds:
                    if small[-1][1].seconds > worst[0]:
                        worst = (small[-1][1].seconds, name, [(n, r.seconds, r.states) for n, r in small])
    finally:
        for worker in workers.values():
            worker.stop()
    print()
    if misses:
        print(f"families where smc is slower than the faster peer or fails where one finishes: {', '.join(misses)}")
    else:
        print("every family and size: smc at least as fast as the faster peer, and finishing wherever one does")
    if worst[1]:
        curve = ", ".join(f"{n}: {s * 1e3:.1f} ms ({k} states)" for n, s, k in worst[2])
        print(f"slowest family whose minimal DFA stays under 50 states at size {sizes[-1]}: {worst[1]} ({curve})")


def run_sets(args: argparse.Namespace, tools: list[str], record: list[dict]) -> None:
    rows = published_sets()
    if args.sets != "all":
        wanted = args.sets.split(",")
        rows = [r for r in rows if any(r[0].startswith(w) for w in wanted)]
    if args.limit:
        kept: dict[str, int] = {}
        limited = []
        for row in rows:
            if kept.get(row[0], 0) < args.limit:
                kept[row[0]] = kept.get(row[0], 0) + 1
                limited.append(row)
        rows = limited
    workers = {t: Worker(_runner(t, args), args.memory) for t in tools}
    summary: dict[str, dict[str, list]] = {}
    try:
        for set_name, source, text in rows:
            results = {t: workers[t].measure(text, args.timeout, args.budget, repeat=5) for t in tools}
            record.append({"set": set_name, "source": source, **{t: asdict(r) for t, r in results.items()}})
            line = f"{set_name:40} {source.rsplit('/', 1)[-1]:28} " + " ".join(
                f"{t} {r.time_text():>10} {r.states if r.states is not None else '-':>6}" for t, r in results.items()
            )
            entry = summary.setdefault(set_name, {"n": [], "ratios": [], "misses": []})
            entry["n"].append(source)
            if "smc" in results and "mona" in results:
                ours, mona = results["smc"], results["mona"]
                ratio = _ratio(ours, mona)
                if ratio:
                    entry["ratios"].append(ratio)
                    line += f"  x{ratio:.2f}"
                if mona.seconds and (not ours.seconds or ours.seconds > 2 * mona.seconds):
                    entry["misses"].append(source.rsplit(":", 1)[-1])
                    line += "  MISS"
            print(line, flush=True)
    finally:
        for worker in workers.values():
            worker.stop()
    print()
    print(f"{'set':40} {'formulas':>8} {'both':>5} {'median x':>9} {'min x':>7} {'misses':>6}")
    for set_name, entry in summary.items():
        ratios = entry["ratios"]
        print(
            f"{set_name:40} {len(entry['n']):>8} {len(ratios):>5} "
            f"{statistics.median(ratios) if ratios else float('nan'):>9.2f} "
            f"{min(ratios) if ratios else float('nan'):>7.2f} {len(entry['misses']):>6}"
        )
        for miss in entry["misses"]:
            print(f"    miss: {miss}")


def plot(record: list[dict], path: str) -> None:
    """smc's time against the minimal DFA's size, one line per family (matplotlib only here)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("--plot needs matplotlib (pip install matplotlib); the tables above are complete without it")
        return
    figure, axes = plt.subplots(figsize=(9, 6))
    by_family: dict[str, list[tuple[int, float]]] = {}
    for row in record:
        if "family" in row and row["smc"]["seconds"]:
            by_family.setdefault(row["family"], []).append((row["smc"]["states"], row["smc"]["seconds"]))
    for points in by_family.values():
        points.sort()
        axes.plot([p[0] for p in points], [p[1] for p in points], marker=".", linewidth=0.6, alpha=0.6)
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel("states of the minimal DFA")
    axes.set_ylabel("smc translation time (s)")
    axes.set_title(f"smc on {len(by_family)} formula families, sizes as measured")
    axes.grid(True, which="both", linewidth=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=120)
    print(f"plot written to {path}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="paper tasks and family sizes 2-6 only")
    parser.add_argument("--paper", action="store_true", help="the shipped tasks")
    parser.add_argument("--families", metavar="NAMES", help="comma-separated family names, or 'all'")
    parser.add_argument("--sizes", default="2-16", help="family sizes, e.g. 2-16 or 10 (default 2-16)")
    parser.add_argument("--sets", nargs="?", const="all", metavar="PREFIXES", help="published sets (all or prefixes)")
    parser.add_argument("--limit", type=int, default=0, help="at most this many formulas per set")
    parser.add_argument("--timeout", type=float, default=20.0, help="CPU seconds per tool and formula (default 20)")
    parser.add_argument("--memory", type=int, default=4096, help="MB of address space per worker (default 4096)")
    parser.add_argument("--budget", type=float, default=1.0, help="seconds of repeated runs per measurement")
    parser.add_argument("--tools", help="comma-separated subset of smc,ltlf2dfa,mona,spot")
    parser.add_argument("--labels", action="store_true", help="time smc with every edge label written")
    parser.add_argument("--json", metavar="PATH", help="write every measurement to this JSON file")
    parser.add_argument("--plot", metavar="PATH", help="draw smc time against minimal DFA size (needs matplotlib)")
    parser.add_argument("--serve", metavar="TOOL", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve(args.serve)
        return
    sys.path.insert(0, str(ROOT))
    chosen = [t for t in (args.tools or "").split(",") if t in TOOLS]
    if args.quick:
        args.paper, args.families, args.sizes = True, args.families or "all", "2-6"
    if not (args.paper or args.families or args.sets):
        args.paper, args.families = True, "all"
    record: list[dict] = []
    if args.paper:
        run_paper(args, chosen or ["smc", "ltlf2dfa", "spot"])
    if args.families:
        run_families(args, chosen or ["smc", *PEERS_OF_FAMILIES], record)
    if args.sets:
        run_sets(args, chosen or ["smc", "mona"], record)
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=1))
    if args.plot:
        plot(record, args.plot)


if __name__ == "__main__":
    main()
