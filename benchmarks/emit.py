"""The whole written path of ``smc compile --emit``, against Spot's translate-and-print and MONA's DFA output.

Run from the repository root (on a shared machine, under ``nice -n 10``; not under
``taskset`` to one core: a worker sharing its core with the driver reads
about half as much CPU time again, or-G-9 155 ms against 104 ms)::

    .venv/bin/python benchmarks/emit.py --cases                      # the headline formulas (F p1 & ... & F p10, ...)
    .venv/bin/python benchmarks/emit.py --quick                      # every family at sizes 2, 4 and 6
    .venv/bin/python benchmarks/emit.py --families and-F,U-right --sizes 2-16 --process
    .venv/bin/python benchmarks/emit.py --families all --sizes 2-16 --json out.json   # the full run (long)

``benchmarks/compile.py`` stops at a runnable automaton; this one times
what a user waits for: formula text parsed, translated, checked, every
edge labelled and the file written (to a string, in process; to
``/dev/null``, as a process). Tools, each timed in its own worker process
after a warm-up (imports excluded), best of several runs within
``--budget``, CPU seconds from 50 ms on and wall-clock seconds below (as in
``compile.py``, whose workers these are):

* ``dfa``: ``smc compile --emit dfa --format json`` in process
  (:func:`smc.pipeline.build` and the command's own writer);
* ``hoa``: the same written as HOA (``--format hoa``), Spot's format;
* ``rm``: ``--emit rm`` (the reward machine, JSON);
* ``sm``: ``--emit sm`` (the skill machine: planning included, JSON);
  a task no trace satisfies has none (``-``);
* ``spot``: ``to_finite(translate(from_ltlf(f), "deterministic", "sbacc"))``
  and its HOA text (``to_str("hoa")``);
* ``mona``: ltlf2dfa's MONA program and ``mona -q -u -w``, which prints
  the whole DFA (MONA's DFA output; ltlf2dfa's DOT conversion left out).

With ``--process``, also as a user runs them, each a child process whose
CPU time (user + system) is taken, best of three: ``dfa cmd`` is
``python -m smc compile -e TEXT --emit dfa --format json -o /dev/null``
(``rm cmd`` and ``sm cmd`` the same with ``--emit rm`` and ``--emit sm``);
``spot cmd`` a Python process that imports Spot, translates and prints
the HOA to ``/dev/null``; ``mona cmd`` the ``mona`` binary on the program
ltlf2dfa wrote (so without ltlf2dfa's Python start).

Ratios are peer time over smc time (above 1: smc is faster): ``spot/dfa``
and ``spot/hoa`` must be at least 1 wherever Spot finishes and
``mona/dfa`` at least 0.5 wherever MONA does (the targets the written path is held to); a
row missing one says so.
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
from dataclasses import asdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.compile import Result, Worker, _run_mona, families, serve  # noqa: E402

IN_PROCESS = ("dfa", "hoa", "rm", "sm", "spot", "mona")
AS_PROCESS = ("dfa cmd", "rm cmd", "sm cmd", "spot cmd", "mona cmd")

#: Automata with tens of thousands of edges (F p1 & ... & F p10 first), and a few more kept factored.
CASES = {
    "F p1 & ... & F p10": " & ".join(f"F p{i}" for i in range(1, 11)),
    "G p1 & F p2 & ... & F p10": "G p1 & " + " & ".join(f"F p{i}" for i in range(2, 11)),
    "G (a_i -> F b_i), i = 1..6": " & ".join(f"G (a{i} -> F b{i})" for i in range(1, 7)),
    "F p1 | ... | F p10": " | ".join(f"F p{i}" for i in range(1, 11)),
    "G F p1 & ... & G F p12": " & ".join(f"G F p{i}" for i in range(1, 13)),
}


# ------------------------------------------------------------------ tools (run inside workers)


def _smc(kind: str, format_name: str):
    def run(text: str) -> int:
        from smc.cli.compile import EMITS
        from smc.pipeline import CompileOptions, build, text_compile_input

        built, given = build(kind, text_compile_input(text), CompileOptions(max_states=1_000_000))
        EMITS[kind].writers[format_name](built, given.source)
        return int(built.states)

    return run


def _spot_hoa(text: str) -> int:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import spot

    from smc.automata.peer_syntax import to_spot
    from smc.logic.parser import parse_formula

    automaton = spot.to_finite(spot.translate(spot.from_ltlf(to_spot(parse_formula(text))), "deterministic", "sbacc"))
    automaton.to_str("hoa")
    return int(automaton.num_states())


RUNNERS = {
    "dfa": _smc("dfa", "json"), "hoa": _smc("dfa", "hoa"), "rm": _smc("rm", "json"), "sm": _smc("sm", "json"),
    "spot": _spot_hoa, "mona": _run_mona,
}


# ------------------------------------------------------------------ as processes (run from the driver)

_SPOT_SCRIPT = """
import sys, warnings
warnings.simplefilter("ignore", DeprecationWarning)
import spot
a = spot.to_finite(spot.translate(spot.from_ltlf(sys.argv[1]), "deterministic", "sbacc"))
sys.stdout.write(a.to_str("hoa"))
"""


def _mona_program(text: str, path: Path) -> None:
    from ltlf2dfa.base import MonaProgram
    from ltlf2dfa.parser.ltlf import LTLfParser

    from smc.automata.peer_syntax import to_ltlf2dfa
    from smc.logic.parser import parse_formula

    path.write_text(MonaProgram(LTLfParser()(to_ltlf2dfa(parse_formula(text)))).mona_program())


def _command(tool: str, text: str, scratch: Path) -> list[str]:
    if tool in ("dfa cmd", "rm cmd", "sm cmd"):
        emit = tool.split()[0]
        return [sys.executable, "-m", "smc", "compile", "-e", text, "--emit", emit, "--format", "json", "-o", os.devnull]
    if tool == "spot cmd":
        from smc.automata.peer_syntax import to_spot
        from smc.logic.parser import parse_formula

        return [sys.executable, "-c", _SPOT_SCRIPT, to_spot(parse_formula(text))]
    program = scratch / "f.mona"
    _mona_program(text, program)
    return ["mona", "-q", "-u", "-w", str(program)]


def measure_process(tool: str, text: str, timeout: float, scratch: Path, repeat: int = 3) -> Result:
    """The least CPU time (user + system) of ``repeat`` runs of the tool's command, as a child process."""
    try:
        command = _command(tool, text, scratch)
    except Exception:  # noqa: BLE001 - ltlf2dfa refusing a formula: no MONA command to time
        return Result(None, None, failure="failed")
    # As a user's shell runs them: bytecode caches written and read (a PYTHONDONTWRITEBYTECODE=1 inherited
    # from the caller made every smc run compile its ~100 modules from source, about 0.13 s of CPU each).
    env = {name: value for name, value in os.environ.items() if name != "PYTHONDONTWRITEBYTECODE"}
    best = None
    for _ in range(repeat):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        try:
            done = subprocess.run(command, capture_output=True, timeout=timeout, cwd=ROOT, check=False,
                                  env={**env, "PYTHONPATH": str(ROOT)})
        except subprocess.TimeoutExpired:
            return Result(None, None, failure=f"timeout>{timeout:g}s")
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            return Result(None, None, failure="failed")
        cpu = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
        best = cpu if best is None else min(best, cpu)
    return Result(best, None)


# ------------------------------------------------------------------ driver


def _ratio(ours: Result | None, other: Result | None) -> float | None:
    if ours is not None and other is not None and ours.seconds and other.seconds:
        return other.seconds / ours.seconds
    return None


#: (ratio name, peer, smc tool, least acceptable ratio)
RATIOS = (
    ("spot/dfa", "spot", "dfa", 1.0), ("spot/hoa", "spot", "hoa", 1.0), ("mona/dfa", "mona", "dfa", 0.5),
    ("spot/dfa cmd", "spot cmd", "dfa cmd", 1.0), ("mona/dfa cmd", "mona cmd", "dfa cmd", 0.5),
)


def measure_row(
    text: str, tools: list[str], workers: dict[str, Worker], args: argparse.Namespace, scratch: Path,
    given_up: set[str],
) -> dict[str, Result]:
    results: dict[str, Result] = {}
    for tool in tools:
        if tool in given_up:
            results[tool] = Result(None, None, failure="skipped")
        elif tool in AS_PROCESS:
            results[tool] = measure_process(tool, text, args.timeout, scratch)
        else:
            results[tool] = workers[tool].measure(text, args.timeout, args.budget)
        if results[tool].failure and tool not in ("sm", "sm cmd"):  # sm fails on unachievable tasks, not on size
            given_up.add(tool)
    return results


def show_row(label: str, results: dict[str, Result], misses: list[str], ratios: dict[str, list[float]]) -> str:
    states = next((r.states for t, r in results.items() if t == "dfa" and r.states is not None), None)
    line = f"{label:>30} {states if states is not None else '-':>7} " + " ".join(
        f"{t} {r.time_text():>10}" for t, r in results.items() if r.failure != "skipped"
    )
    for name, peer, ours, least in RATIOS:
        if peer not in results or ours not in results:
            continue
        ratio = _ratio(results[ours], results[peer])
        if ratio is not None:
            ratios[name].append(ratio)
            line += f"  {name} {ratio:.2f}"
            if ratio < least:
                misses.append(f"{label} ({name} {ratio:.2f})")
                line += " MISS"
        elif results[peer].seconds and not results[ours].seconds:
            misses.append(f"{label} ({ours} fails where {peer} finishes)")
            line += f"  {ours} MISSES"
    return line


def _sizes(text: str) -> list[int]:
    if "," in text:
        return [int(part) for part in text.split(",")]
    low, _, high = text.partition("-")
    return list(range(int(low), int(high or low) + 1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", action="store_true", help="the headline formulas (large automata, kept factored)")
    parser.add_argument("--families", metavar="NAMES", help="comma-separated family names, or 'all'")
    parser.add_argument("--sizes", default="2-16", help="family sizes: 2-16, or a list such as 2,4,6 (default 2-16)")
    parser.add_argument("--quick", action="store_true", help="the cases, then every family at sizes 2, 4 and 6")
    parser.add_argument("--process", action="store_true", help="also time smc, Spot and MONA as child processes")
    parser.add_argument("--tools", help=f"comma-separated subset of {','.join(IN_PROCESS + AS_PROCESS)}")
    parser.add_argument("--timeout", type=float, default=20.0, help="CPU seconds per tool and formula (default 20)")
    parser.add_argument("--memory", type=int, default=4096, help="MB of address space per worker (default 4096)")
    parser.add_argument("--budget", type=float, default=0.5, help="seconds of repeated runs per measurement")
    parser.add_argument("--json", metavar="PATH", help="write every measurement to this JSON file")
    parser.add_argument("--serve", metavar="TOOL", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        serve(args.serve, RUNNERS)
        return
    if args.quick:
        args.cases, args.families, args.sizes = True, args.families or "all", "2,4,6"
    if not (args.cases or args.families):
        args.cases = True
    tools = [t for t in (args.tools.split(",") if args.tools else IN_PROCESS + (AS_PROCESS if args.process else ()))]
    unknown = [t for t in tools if t not in IN_PROCESS + AS_PROCESS]
    if unknown:
        parser.error(f"unknown tools: {', '.join(unknown)}")
    workers = {t: Worker(t, args.memory, script=__file__) for t in tools if t in IN_PROCESS}
    misses: list[str] = []
    ratios: dict[str, list[float]] = {name: [] for name, *_ in RATIOS}
    record: list[dict] = []
    started = time.monotonic()
    try:
        with tempfile.TemporaryDirectory() as scratch:
            rows: list[tuple[str, str]] = []
            if args.cases:
                rows += list(CASES.items())
            table = families()
            names = (list(table) if args.families == "all" else args.families.split(",")) if args.families else []
            print(f"{'formula':>30} {'states':>7} tools (CPU s; peer/smc ratios, above 1: smc faster)")
            for label, text in rows:
                results = measure_row(text, tools, workers, args, Path(scratch), set())
                record.append({"case": label, "formula": text, **{t: asdict(r) for t, r in results.items()}})
                print(show_row(label, results, misses, ratios), flush=True)
            for name in names:
                given_up: set[str] = set()
                for n in _sizes(args.sizes):
                    text = table[name](n)
                    results = measure_row(text, tools, workers, args, Path(scratch), given_up)
                    record.append({"family": name, "size": n, "formula": text,
                                   **{t: asdict(r) for t, r in results.items()}})
                    print(show_row(f"{name}-{n}", results, misses, ratios), flush=True)
                    if all(t in given_up for t in tools):
                        break
    finally:
        for worker in workers.values():
            worker.stop()
    print()
    for name, values in ratios.items():
        if values:
            print(f"{name:>13}: median {statistics.median(values):.2f}, min {min(values):.2f}, "
                  f"max {max(values):.2f} over {len(values)} rows")
    print(f"rows missing a target: {len(misses)}" + "".join(f"\n    {miss}" for miss in misses))
    print(f"({time.monotonic() - started:.0f} s)")
    if args.json:
        Path(args.json).write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
