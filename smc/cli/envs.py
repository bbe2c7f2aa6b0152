"""``smc envs``: list the built-in environments, their propositions and spaces."""

from __future__ import annotations

import json

import click

from smc.cli.common import SmcCommand, write_output
from smc.envs import describe_envs

__all__ = ["command"]


@click.command("envs", cls=SmcCommand)
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list (one object per env) instead of text.")
def command(as_json: bool) -> None:
    """List the environments smc knows by short name.

    \b
    For each: the short name (what --env accepts), the Gymnasium id, the
    observation and action spaces, the propositions in order and the
    suggested constraints. Any other registered Gymnasium id works with
    --env too, given a labeller (--labeller module:function); MiniGrid's
    ids (MiniGrid-FourRooms-v0) and FrozenLake's label themselves (man 7
    smc-envs).
    """
    descriptions = describe_envs()
    if as_json:
        write_output(json.dumps(descriptions, indent=2) + "\n", None)
        return
    # A block per env rather than a table: proposition lists are long and a
    # table squeezed into 80 columns truncates the ids people copy from here.
    blocks = []
    for env in descriptions:
        lines = [
            f"{env['name']:<13} {env['id']:<19} {env['observation_space']} observations, {env['action_space']} actions",
            f"  {env['summary']}",
            f"  propositions: {' '.join(env['propositions'])}",
            f"  constraints:  {' '.join(env['constraints']) or '(none suggested)'}",
        ]
        if env["labeller"]:
            lines.append(f"  labeller:     {env['labeller']}")
        blocks.append("\n".join(lines))
    write_output("\n\n".join(blocks) + "\n", None)
