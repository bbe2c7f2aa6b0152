"""``smc train``: learn (or solve for) an env's skill primitives and write a WVF bundle."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import click
from rich.progress import (
    BarColumn,
    Progress,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
)

from smc.cli.common import DISCOUNT, SEED, OutputDirectory, SmcCommand, interruptible, stderr, warn, warn_all
from smc.errors import INTERRUPTED, InputError
from smc.limits import MAX_REPLAY
from smc.pipeline import parse_constraints, parse_names
from smc.skills.bundle import check_bundle_target
from smc.skills.deep import DQNConfig
from smc.skills.learn import QLearningConfig
from smc.skills.td3 import TD3Config
from smc.skills.train import DEFAULT_STEPS, TrainOptions, TrainProgress, default_learner, train_bundle

__all__ = ["command"]

_DEFAULTS = QLearningConfig()
_HYPERPARAMETERS = {
    "gamma": "gamma",
    "epsilon": "epsilon",
    "learning_rate": "learning_rate",
    "episode_length": "episode_length",
    "replay": "replay",
    "seed": "seed",  # the saved generator state continues; a new seed would be silently unused
    "goals": "goals",  # the saved learner keeps its goal axis
    "network": "network",  # ... and its architecture
}


def _default_output(env: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", env).strip("-") + ".wvf"


@click.command("train", cls=SmcCommand)
@click.option("--env", "env_name", required=True, metavar="ENV", help="Short name (office) or Gymnasium id.")
@click.option("-o", "--output", metavar="PATH", type=OutputDirectory(check_bundle_target),
              help="Bundle directory to write (default: ENV.wvf); an existing bundle there is replaced.")
@click.option("--method", type=click.Choice(["q-learning", "value-iteration"]), default="q-learning", show_default=True,
              help="Learn from experience, or solve exactly (envs with a tabular model).")
@click.option("--steps", type=click.IntRange(min=1), default=None, metavar="N",
              help=f"Total env steps of q-learning (default {DEFAULT_STEPS}).")
@click.option("--constraints", metavar="A,B", default=None,
              help="Constraint propositions (default: the env's suggestion; '' for none).")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the learner (same seed, same bundle bytes).")
@click.option("--resume", is_flag=True, help="Continue the q-learning bundle at -o PATH up to --steps (default: its own budget).")
@click.option("--gamma", type=DISCOUNT, default=_DEFAULTS.gamma, show_default=True,
              help="Discount factor.")
@click.option("--epsilon", type=click.FloatRange(0, 1), default=_DEFAULTS.epsilon, show_default=True,
              help="Exploration: probability of a random action.")
@click.option("--learning-rate", type=click.FloatRange(0, 1, min_open=True), default=_DEFAULTS.learning_rate,
              show_default=True, help="Step size (1 for deterministic envs; 0.1-0.3 for stochastic ones).")
@click.option("--episode-length", type=click.IntRange(min=1), default=_DEFAULTS.episode_length, show_default=True,
              help="Exploration steps between resets.")
@click.option("--replay", type=click.IntRange(0, MAX_REPLAY), default=_DEFAULTS.replay, show_default=True,
              help="Past transitions replayed per step.")
@click.option("--goals", type=click.Choice(["labels", "states"]), default="labels", show_default=True,
              help="Goal per label set (skill machines), or per state (also the global planner of smc run).")
@click.option("--checkpoint-every", type=click.IntRange(min=1), default=None, metavar="N",
              help="Write a partial bundle every N steps (default: a tenth of --steps, at least 10000).")
@click.option("--learner", type=click.Choice(["table", "dqn", "td3"]), default=None,
              help="q-learning with tables (Discrete observations), deep q-learning (images, vectors; needs "
                   "smc[deep]) or TD3 actors and critics (a Box of actions; needs smc[deep]). Default: td3 for "
                   "a Box of actions, else table for Discrete observations, else dqn.")
@click.option("--device", type=click.Choice(["cpu", "cuda", "auto"]), default="cpu", show_default=True,
              help="Where deep q-learning and TD3 run.")
@click.option("--network", type=click.Choice(["cnn", "vin"]), default=None,
              help="Deep q-learning's network for images: a CNN, or a value-iteration network (envs that declare "
                   "their view geometry, e.g. moving-targets). Default: vin where the env declares one, else cnn.")
@click.option("--labeller", metavar="MODULE:FUNCTION", help="Labelling function for an env without labels.")
@click.option("--propositions", metavar="A,B", help="The labeller's propositions (default: its attribute).")
@click.pass_context
def command(
    ctx: click.Context,
    env_name: str,
    output: str | None,
    method: str,
    steps: int | None,
    constraints: str | None,
    seed: int,
    resume: bool,
    gamma: float,
    epsilon: float,
    learning_rate: float,
    episode_length: int,
    replay: int,
    goals: str,
    checkpoint_every: int | None,
    learner: str | None,
    device: str,
    network: str | None,
    labeller: str | None,
    propositions: str | None,
) -> None:
    """Make the skill primitives of ENV and write them as a bundle.

    \b
    q-learning (default) learns Q_MAX and Q_MIN for every goal from one
    stream of experience (Algorithm 9, vectorised over goals), with a
    progress bar, a partial bundle every --checkpoint-every steps, and a
    valid partial bundle on Ctrl-C (resume it with --resume).
    value-iteration solves them exactly from the env's tabular model.

    \b
    The progress line's "primitives N/M near optimal" is the learner's own
    evaluation, on envs with a tabular model: of the M single-proposition
    primitives (one per proposition), N reach their proposition within 200
    steps nearly as often (within 2 points) as the exact primitives do,
    computed exactly on the model from the start states. A bundle that ends
    with primitives far from that gets a warning.

    \b
    Examples:
      smc train --env office -o office.wvf
      smc train --env office --method value-iteration -o office.wvf
      smc train --env office --goals states --steps 10000 -o office-states.wvf
      smc train --env FrozenLake-v1 --labeller smc.envs.frozenlake:frozenlake_labeller \\
                --learning-rate 0.1 --steps 200000
    See man smc-train(1) for the bundle format.
    """
    from smc.envs import make_env

    prop_names = None if propositions is None else parse_names(propositions, what="proposition", option="--propositions")
    env = make_env(env_name, labeller=labeller, propositions=prop_names)
    target = Path(output or _default_output(env_name))
    if resume:
        given = [name for name in _HYPERPARAMETERS if ctx.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE]
        if given:
            warn(f"--resume keeps the bundle's hyper-parameters; ignoring --{', --'.join(n.replace('_', '-') for n in given)}")
    on_line = {name for name in ("epsilon", "learning_rate", "replay", "gamma", "episode_length")
               if ctx.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE}
    chosen = learner or default_learner(env)
    deep = chosen in ("dqn", "td3")
    tables_only = sorted(on_line & {"epsilon", "learning_rate", "replay"})
    if network is not None and chosen != "dqn":
        raise InputError("--network applies to deep q-learning only (--learner dqn)")
    if deep and tables_only:
        raise InputError(f"--{tables_only[0].replace('_', '-')} applies to --learner table only "
                         f"({'TD3' if chosen == 'td3' else 'deep q-learning'}'s settings are in man smc-train)")
    defaults, td3_defaults = DQNConfig(), TD3Config()
    deep_config = DQNConfig(
        gamma=gamma if "gamma" in on_line else defaults.gamma,
        episode_length=episode_length if "episode_length" in on_line else defaults.episode_length,
        network=network,
    )
    td3_config = TD3Config(
        gamma=gamma if "gamma" in on_line else td3_defaults.gamma,
        episode_length=episode_length if "episode_length" in on_line else td3_defaults.episode_length,
    )
    options = TrainOptions(
        method=method,
        steps=steps,
        constraints=None if constraints is None else parse_constraints(constraints),
        seed=seed,
        resume=resume,
        config=QLearningConfig(
            gamma=gamma, epsilon=epsilon, learning_rate=learning_rate, episode_length=episode_length, replay=replay
        ),
        checkpoint_every=checkpoint_every,
        learner=learner,
        device=device,
        deep_config=deep_config,
        goals=goals,
        td3_config=td3_config,
    )
    if method == "value-iteration":
        result = train_bundle(env, target, options)
        stderr.print(
            f"smc: solved {result.primitives.n_goals} goals exactly in {result.primitives.iterations} sweeps "
            f"({result.seconds * 1000:.0f} ms); wrote {target}"
        )
        return

    columns = (
        TextColumn("[bold]training[/bold]"),
        BarColumn(),
        TaskProgressColumn(),
        TextColumn("{task.completed:,.0f}/{task.total:,.0f} steps"),
        TextColumn("{task.fields[rate]}"),
        TextColumn("{task.fields[goals]} goals"),
        TextColumn("{task.fields[primitives]}"),
        TimeElapsedColumn(),
    )
    # The bar appears with the first episode, so a refusal (a bundle that
    # cannot be resumed) is the only thing on the terminal.
    progress = Progress(*columns, console=stderr, transient=False)
    bars: list[Any] = []

    def on_progress(status: TrainProgress) -> None:
        if not bars:
            progress.start()
            bars.append(progress.add_task("train", total=status.total, rate="", goals=0, primitives=""))
        progress.update(
            bars[0], completed=status.steps, rate=f"{status.steps_per_second:,.0f} steps/s",
            goals=status.goals, primitives=status.primitives,
        )

    with interruptible() as interrupted:
        try:
            result = train_bundle(env, target, options, on_progress=on_progress, should_stop=lambda: interrupted[0])
            if bars:
                progress.update(bars[0], completed=result.steps, goals=result.primitives.n_goals)
        finally:
            if bars:
                progress.stop()
    if result.interrupted:
        stderr.print(
            f"smc: interrupted after {result.steps:,} of {result.total:,} steps; wrote a partial bundle to {target} "
            f"(resume with: smc train --env {env_name} -o {target} --steps {result.total} --resume)"
        )
        ctx.exit(INTERRUPTED)
    spec = getattr(result.primitives, "spec", None)
    stderr.print(
        f"smc: learned {result.primitives.n_goals} goals{f' ({spec.describe()})' if spec else ''} "
        f"from {result.steps:,} steps{'; ' + result.report if result.report else ''}; wrote {target}"
    )
    warn_all(result.warnings)
