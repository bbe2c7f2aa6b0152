"""Compile times of smc against ltlf2dfa (with MONA) and Spot, side by side, with ratios.

Run from the repository root::

    .venv/bin/python benchmarks/compile.py            # everything (a few minutes)
    .venv/bin/python benchmarks/compile.py --quick    # paper tasks and small families only

Every measurement runs in a fresh worker process with a wall-clock timeout
and an address-space limit, so a peer that blows up (MONA on long
sequences, Spot on many propositions) is reported as ``timeout`` or
``memory`` instead of hanging the benchmark. Inside a worker, each tool is
timed *in process* after one warm-up call (imports, sympy and the like are
not counted): smc from formula text to minimal DFA (parse included),
ltlf2dfa from text to DOT (parse, MONA program, MONA run, its output
parsing), Spot from text to ``to_finite(translate(from_ltlf(f),
"deterministic", "sbacc"))``. The time shown is the median of several
runs. Peak memory is the worker's peak resident set (the larger of the
worker and its children, i.e. MONA), which includes the Python interpreter.

States: smc counts its complete minimal DFA (with the rejecting sink);
ltlf2dfa's DFA is complete too; Spot's finite automaton omits the sink.
"""

from __future__ import annotations

import argparse
import json
import re
import resource
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TOOLS = ("smc", "ltlf2dfa", "spot")


def sequence(n: int) -> str:
    """``F (p1 & X F (p2 & X F (... pn)))``: visit n places in order."""
    text = f"p{n}"
    for i in range(n - 1, 0, -1):
        text = f"p{i} & X F ({text})"
    return f"F ({text})"


def conjunction(n: int) -> str:
    """``F p1 & ... & F pn``: visit n places in any order (2**n states)."""
    return " & ".join(f"F p{i}" for i in range(1, n + 1))


def paper_tasks() -> list[tuple[str, str]]:
    sys.path.insert(0, str(ROOT))
    from smc.logic.formula import to_string
    from smc.logic.taskfile import read_task

    tasks = []
    for path in sorted((ROOT / "tasks").rglob("*.ltl")):
        tasks.append((f"{path.parent.name}/{path.stem}", to_string(read_task(path).formula)))
    return tasks


# ------------------------------------------------------------------ worker


def _run_smc(text: str) -> int:
    from smc.automata import translate
    from smc.logic.parser import parse_formula

    return translate(parse_formula(text), max_states=1_000_000).states


def _run_ltlf2dfa(text: str) -> int:
    from ltlf2dfa.parser.ltlf import LTLfParser

    from smc.automata.peer_syntax import to_ltlf2dfa
    from smc.logic.parser import parse_formula

    try:
        dot = LTLfParser()(to_ltlf2dfa(parse_formula(text))).to_dfa()
    except TypeError:  # ltlf2dfa's own 30 s MONA timeout, or MONA dying, surfaces as this
        raise RuntimeError("no DFA from MONA") from None
    return len({int(n) for n in re.findall(r"(\d+) -> (\d+)", dot) for n in n})


def _run_spot(text: str) -> int:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import spot

    from smc.automata.peer_syntax import to_spot
    from smc.logic.parser import parse_formula

    formula = spot.from_ltlf(to_spot(parse_formula(text)))
    return spot.to_finite(spot.translate(formula, "deterministic", "sbacc")).num_states()


def worker(tool: str, text: str, budget: float) -> None:
    """Time one tool on one formula; print one JSON line."""
    sys.path.insert(0, str(ROOT))
    run = {"smc": _run_smc, "ltlf2dfa": _run_ltlf2dfa, "spot": _run_spot}[tool]
    run("F a")  # warm up: imports, parsers, sympy for ltlf2dfa
    times = []
    states = 0
    started = time.perf_counter()
    while len(times) < 25 and (not times or time.perf_counter() - started < budget):
        t0 = time.perf_counter()
        states = run(text)
        times.append(time.perf_counter() - t0)
    peak = max(
        resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
        resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss,
    )
    print(json.dumps({"seconds": statistics.median(times), "runs": len(times), "states": states, "peak_kb": peak}))


# ------------------------------------------------------------------ driver


@dataclass
class Result:
    seconds: float | None
    states: int | None
    peak_mb: float | None
    failure: str | None = None

    def time_text(self) -> str:
        if self.failure:
            return self.failure
        assert self.seconds is not None
        return f"{self.seconds * 1e3:.2f} ms" if self.seconds < 1 else f"{self.seconds:.2f} s"


def measure(tool: str, text: str, timeout: float, memory_mb: int, budget: float) -> Result:
    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))

    try:
        done = subprocess.run(
            [sys.executable, __file__, "--worker", tool, text, "--budget", str(budget)],
            capture_output=True, text=True, timeout=timeout, preexec_fn=limit, cwd=ROOT,
        )
    except subprocess.TimeoutExpired:
        return Result(None, None, None, f"timeout>{timeout:g}s")
    lines = [line for line in done.stdout.splitlines() if line.startswith("{")]
    if done.returncode != 0 or not lines:
        if "MemoryError" in done.stderr or "bad_alloc" in done.stderr:
            return Result(None, None, None, f"memory>{memory_mb}MB")
        if "no DFA from MONA" in done.stderr:
            return Result(None, None, None, "no DFA")
        last = done.stderr.strip().splitlines()[-1:] or [f"exit status {done.returncode}"]
        print(f"{tool} failed: {last[0]}", file=sys.stderr)
        return Result(None, None, None, "failed")
    data = json.loads(lines[-1])
    return Result(data["seconds"], data["states"], data["peak_kb"] / 1024)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="paper tasks and small families only")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per tool and formula (default 60)")
    parser.add_argument("--memory", type=int, default=4096, help="MB of address space per worker (default 4096)")
    parser.add_argument("--budget", type=float, default=2.0, help="seconds of repeated runs per measurement")
    parser.add_argument("--tools", default=",".join(TOOLS), help="comma-separated subset of smc,ltlf2dfa,spot")
    parser.add_argument("--worker", nargs=2, metavar=("TOOL", "FORMULA"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.worker[0], args.worker[1], args.budget)
        return
    tools = [t for t in args.tools.split(",") if t in TOOLS]
    cases = [(name, text, "paper") for name, text in paper_tasks()]
    sizes = (10, 16) if args.quick else (10, 16, 20, 30)
    cases += [(f"sequence-{n}", sequence(n), "family") for n in sizes]
    cases += [(f"F-conjunction-{n}", conjunction(n), "family") for n in ((6,) if args.quick else (6, 10))]

    header = f"{'formula':34} " + " ".join(f"{t:>14} {'states':>6} {'MB':>6}" for t in tools)
    header += "".join(f" {'x ' + t:>10}" for t in tools if t != "smc")
    print(header)
    print("-" * len(header))
    ratios: dict[str, list[float]] = {t: [] for t in tools}
    rows = []
    for name, text, group in cases:
        results = {t: measure(t, text, args.timeout, args.memory, args.budget) for t in tools}
        line = f"{name:34} " + " ".join(
            f"{r.time_text():>14} {r.states if r.states is not None else '-':>6} "
            f"{f'{r.peak_mb:.0f}' if r.peak_mb else '-':>6}"
            for r in results.values()
        )
        ours = results.get("smc")
        for tool in tools:
            if tool == "smc":
                continue
            other = results[tool]
            if ours and ours.seconds and other.seconds:
                ratio = other.seconds / ours.seconds
                line += f" {ratio:>9.1f}x"
                if group == "paper":
                    ratios[tool].append(ratio)
            else:
                line += f" {'-':>10}"
        print(line, flush=True)
        rows.append((name, results))
    print()
    for tool, values in ratios.items():
        if values:
            print(
                f"paper tasks, {tool} time / smc time: median {statistics.median(values):.1f}x, "
                f"min {min(values):.1f}x, max {max(values):.1f}x over {len(values)} tasks"
            )
    if "smc" in tools:
        ours_paper = [r["smc"].seconds for name, r in rows if r["smc"].seconds and not name.startswith(("seq", "F-"))]
        print(f"paper tasks, smc median time: {statistics.median(ours_paper) * 1e3:.2f} ms")
        for name, results in rows:
            if name in ("sequence-30", "F-conjunction-10"):
                target = 1.0 if name == "sequence-30" else 10.0
                r = results["smc"]
                verdict = "meets" if r.seconds is not None and r.seconds < target else "MISSES"
                print(f"{name}: smc {r.time_text()} ({r.states} states) {verdict} the {target:g} s target")


if __name__ == "__main__":
    main()
