"""``smc check``: parse a task, print its canonical form, propositions and class."""

from __future__ import annotations

import gc
import json
import sys

import click

from smc.cli.common import SmcCommand, syntax_option, warn_all, write_output
from smc.errors import InputError
from smc.logic.report import check_report
from smc.logic.syntaxes import SyntaxName
from smc.logic.taskfile import decode_task, parse_task, read_task

__all__ = ["command"]


@click.command("check", cls=SmcCommand)
@click.argument("task", required=False, type=click.Path(dir_okay=False, allow_dash=True))
@click.option("-e", "--formula", "formula_text", metavar="LTL", help="Check this formula text instead of a file.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (schema smc.check/1) on stdout.")
@syntax_option
def command(task: str | None, formula_text: str | None, as_json: bool, syntax: SyntaxName | None) -> None:
    """Parse TASK (an .ltl file, or - for stdin) and report what it means.

    Prints the canonical formula, its propositions, and its class:
    syntactically co-safe (a goal), syntactically safe (an obligation), or
    neither, with what each top-level conjunct means for an episode.
    Warns, on stderr, about text that Spot or ltlf2dfa read differently.
    """
    if (task is None) == (formula_text is None):
        raise InputError("give exactly one of TASK or --formula")
    if formula_text is not None:
        parsed = parse_task(formula_text, "<formula>", syntax=syntax)
    elif task == "-":
        parsed = parse_task(decode_task(sys.stdin.buffer.read(), "<stdin>"), "<stdin>", syntax=syntax)
    else:
        assert task is not None
        parsed = read_task(task, syntax=syntax)
    warn_all(str(warning) for warning in parsed.warnings)
    # The formula lives as long as the command: no collection need walk its
    # nodes again while the report is made (a megabyte of formula is
    # hundreds of thousands of them).
    gc.freeze()
    report = check_report(parsed)
    if as_json:
        write_output(json.dumps(report, indent=2, ensure_ascii=False) + "\n", None)
        return
    rows = [("task", report["name"])] if report["name"] else []
    rows += [
        ("formula", report["formula"]),
        ("propositions", ", ".join(report["propositions"]) or "(none)"),
    ]
    if report["constraints"]:
        rows.append(("constraints", ", ".join(report["constraints"])))
    rows.append(("class", report["class"]))
    width = max(len(key) for key, _ in rows)
    for key, value in rows:
        click.echo(f"{key.ljust(width)}  {value}")
    for conjunct in report["conjuncts"]:
        click.echo(f"  {conjunct['formula']}: {conjunct['class']}; it {conjunct['meaning']}.")
