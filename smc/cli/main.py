"""The ``smc`` command group and the one place errors become exit statuses.

The console script is :func:`smc.cli.entry.main`, which takes charge of
Ctrl-C before this module's heavy imports load. Each command's module is
imported only when that command runs, so ``smc check`` and ``smc compile``
do not pay for numpy, Gymnasium and the learners that ``smc run``,
``train`` and ``bench`` load, and ``smc --help`` lists the commands from
their summaries here without importing any of them.
"""

from __future__ import annotations

import importlib
import sys

import click

from smc._version import __version__
from smc.cli.common import SmcClickError
from smc.errors import INTERRUPTED, OutputError, SmcError

__all__ = ["COMMAND_MODULES", "COMMAND_SUMMARIES", "cli"]


#: Each command's name and the module whose ``command`` it is, imported when the command is asked for.
COMMAND_MODULES: dict[str, str] = {
    "bench": "smc.cli.bench",
    "check": "smc.cli.check",
    "compile": "smc.cli.compile",
    "envs": "smc.cli.envs",
    "run": "smc.cli.run",
    "train": "smc.cli.train",
    "viz": "smc.cli.viz",
}

#: Each command's first sentence of help, which ``smc --help`` shortens and lists as click would from the
#: command itself. Importing every command to read it made ``smc --help`` cost 0.7 s of CPU instead of 0.1 s (numpy,
#: Gymnasium, rich, graphviz); a test holds each summary to its command's help.
COMMAND_SUMMARIES: dict[str, str] = {
    "bench": "Reproduce the thesis' office experiments: SM, its global planner, QL-SM and the baselines QL, CRM, HRM, RS.",
    "check": "Parse TASK (an .ltl file, or - for stdin) and report what it means.",
    "compile": "Compile TASK into a skill machine (default), reward machine or DFA.",
    "envs": "List the environments smc knows by short name.",
    "run": "Run TASK (.ltl, .sm.json, or a reward-machine file) in an env, zero-shot.",
    "train": "Make the skill primitives of ENV and write them as a bundle.",
    "viz": "Draw a task's machine, a skill-machine file, a bundle's value maps, or an env.",
}


class _Group(click.Group):
    """A group that turns every error into one clean line, never a traceback, and loads commands lazily.

    Library errors (:class:`SmcError`) keep their exit status (2 for bad
    input, 1 for failures); click's usage errors become
    ``smc: error: message`` plus a hint, with status 2.
    """

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMAND_MODULES)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        if cmd_name not in COMMAND_MODULES:
            return None
        if cmd_name not in self.commands:
            command: click.Command = importlib.import_module(COMMAND_MODULES[cmd_name]).command
            self.add_command(command, cmd_name)
        return self.commands[cmd_name]

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The commands section of ``smc --help``, laid out by click from the summaries, no command imported."""
        listed = [click.Command(name, help=COMMAND_SUMMARIES[name]) for name in self.list_commands(ctx)]
        click.Group(commands=listed).format_commands(ctx, formatter)

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            status = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except click.UsageError as error:
            where = error.ctx.command_path if error.ctx is not None else "smc"
            click.echo(f"smc: error: {error.format_message()}", err=True)
            click.echo(f"  hint: see '{where} --help'", err=True)
            sys.exit(2)
        except SmcClickError as error:
            error.show()
            sys.exit(error.error.exit_status)
        except click.ClickException as error:
            error.show()
            sys.exit(error.exit_code)
        except click.Abort:  # Ctrl-C while the command ran (click has ended the line)
            click.echo("smc: interrupted", err=True)
            sys.exit(INTERRUPTED)
        sys.exit(status if isinstance(status, int) else 0)

    def invoke(self, ctx: click.Context):
        try:
            return super().invoke(ctx)
        except SmcError as error:
            if ctx.obj and ctx.obj.get("debug"):
                raise
            raise SmcClickError(error.with_traceback(None)) from None
        except RecursionError:
            if ctx.obj and ctx.obj.get("debug"):
                raise
            raise SmcClickError(SmcError("input nested too deeply to process")) from None
        except OSError as error:  # stdout closed (`| head -1`) or full, or a file failing under us
            if ctx.obj and ctx.obj.get("debug"):
                raise
            if error.filename:
                message = f"{error.filename}: {error.strerror}"
            else:
                message = f"cannot write to standard output: {error.strerror}"
            raise SmcClickError(OutputError(message)) from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "--version", prog_name="smc", message="%(prog)s %(version)s")
@click.option("--debug", is_flag=True, help="Show Python tracebacks instead of one-line errors.")
@click.pass_context
def cli(ctx: click.Context, debug: bool) -> None:
    """smc: compile LTL tasks into skill machines and run them zero-shot.

    \b
    Pipeline: task.ltl -> DFA -> reward machine -> skill machine,
    executed against world value functions learned once per environment.
    See `man smc` or README.md for the task language and file formats.
    """
    ctx.ensure_object(dict)
    ctx.obj["debug"] = debug
