"""``smc train``: learn (or solve for) an env's skill primitives and write a WVF bundle."""

from __future__ import annotations

import dataclasses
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
from smc.envs.model import model_of
from smc.errors import INTERRUPTED, InputError
from smc.limits import MAX_REPLAY
from smc.pipeline import parse_constraints, parse_names
from smc.skills.bundle import check_bundle_target
from smc.skills.deep import LEARNING_RATES, DQNConfig
from smc.skills.deep_train import DEFAULT_DQN_STEPS
from smc.skills.learn import QLearningConfig
from smc.skills.td3 import GOAL_DRAWS, TD3Config
from smc.skills.train import DEFAULT_STEPS, TrainOptions, TrainProgress, default_learner, train_bundle

__all__ = ["command"]

_DEFAULTS, _DQN, _TD3 = QLearningConfig(), DQNConfig(), TD3Config()


#: The tables' step size where the env's model is stochastic: a rate of 1 keeps only each value's last outcome
#: (slippery FrozenLake 8x8 at 1.0 reaches its goal 0% of the time where 78% is possible), a smaller one averages
#: them (the rate ``smc bench`` uses on stochastic envs).
STOCHASTIC_LEARNING_RATE = 0.1


def _stochastic(env: Any) -> bool:
    """Whether the env has a tabular model whose steps are random."""
    model = model_of(env)
    return model is not None and not model.successors.deterministic


#: What --resume ignores: the saved learner keeps its settings, its generator state (a new seed
#: would be silently unused), its goal axis and its architecture.
_HYPERPARAMETERS = (
    "gamma", "epsilon", "learning_rate", "episode_length", "replay", "seed", "goals", "network",
    "epsilon_start", "epsilon_end", "epsilon_decay", "batch_size", "buffer", "learning_starts", "train_every",
    "target_update", "goal_draw", "action_smoothness",
)
#: Each learner's settings on the command line: option name -> the config field it sets, per learner.
_FIELDS: dict[str, dict[str, str]] = {
    "table": {"gamma": "gamma", "epsilon": "epsilon", "learning_rate": "learning_rate",
              "episode_length": "episode_length", "replay": "replay"},
    "dqn": {"gamma": "gamma", "learning_rate": "learning_rate", "episode_length": "episode_length",
            "epsilon_start": "epsilon_start", "epsilon_end": "epsilon_end", "epsilon_decay": "epsilon_fraction",
            "batch_size": "batch_size", "buffer": "buffer_capacity", "learning_starts": "learning_starts",
            "train_every": "train_every", "target_update": "target_update_every"},
    "td3": {"gamma": "gamma", "episode_length": "episode_length", "batch_size": "batch_size",
            "buffer": "buffer_capacity", "learning_starts": "learning_starts", "train_every": "train_every",
            "goal_draw": "goal_draw", "action_smoothness": "action_smoothness"},
}
_LEARNER_NAMES = {"table": "tables", "dqn": "deep q-learning", "td3": "TD3"}


def _refuse_foreign(given: dict[str, Any], learner: str) -> None:
    """Refuse a setting the chosen learner does not have, naming the learners that do."""
    for name in given:
        if name not in _FIELDS[learner]:
            owners = [kind for kind, fields in _FIELDS.items() if name in fields]
            raise InputError(
                f"--{name.replace('_', '-')} applies to --learner {' and '.join(owners)} only, not "
                f"{_LEARNER_NAMES[learner]} (--learner {learner}); each learner's settings are in man smc-train"
            )


def _config(base: Any, learner: str, given: dict[str, Any]) -> Any:
    """``base`` with the settings given on the command line for ``learner``."""
    return dataclasses.replace(base, **{_FIELDS[learner][name]: value for name, value in given.items()})


def _default_output(env: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", env).strip("-") + ".wvf"


@click.command("train", cls=SmcCommand)
@click.option("--env", "env_name", required=True, metavar="ENV",
              help="Short name (office) or Gymnasium id (MiniGrid-* ids are labelled from their objects).")
@click.option("-o", "--output", metavar="PATH", type=OutputDirectory(check_bundle_target),
              help="Bundle directory to write (default: ENV.wvf); an existing bundle there is replaced.")
@click.option("--method", type=click.Choice(["q-learning", "value-iteration"]), default="q-learning", show_default=True,
              help="Learn from experience, or solve exactly (envs with a tabular model).")
@click.option("--steps", type=click.IntRange(min=1), default=None, metavar="N",
              help=f"Total env steps of q-learning (default {DEFAULT_STEPS} for tables, {DEFAULT_DQN_STEPS} for dqn "
                   "and td3).")
@click.option("--constraints", metavar="A,B", default=None,
              help="Constraint propositions (default: the env's suggestion; '' for none).")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seed of the learner (same seed, same bundle bytes).")
@click.option("--resume", is_flag=True, help="Continue the q-learning bundle at -o PATH up to --steps (default: its own budget).")
@click.option("--gamma", type=DISCOUNT, default=None,
              help=f"Discount factor (default {_DEFAULTS.gamma} for tables and dqn, {_TD3.gamma} for td3).")
@click.option("--epsilon", type=click.FloatRange(0, 1), default=None,
              help=f"Tables: probability of a random action (default {_DEFAULTS.epsilon}); dqn decays it instead "
                   "(--epsilon-start, --epsilon-end).")
@click.option("--learning-rate", type=click.FloatRange(0, 1, min_open=True), default=None,
              help=f"Tables: step size (default {_DEFAULTS.learning_rate:g}, {STOCHASTIC_LEARNING_RATE:g} on an env whose "
                   "model is stochastic). dqn: "
                   f"Adam's step size (default {LEARNING_RATES['cnn']:g}, {LEARNING_RATES['vin']:g} for a VIN), decayed "
                   f"to a tenth over the run.")
@click.option("--episode-length", type=click.IntRange(min=1), default=None,
              help=f"Exploration steps between resets (default {_DEFAULTS.episode_length} for tables, "
                   f"{_DQN.episode_length} for dqn, {_TD3.episode_length} for td3).")
@click.option("--replay", type=click.IntRange(0, MAX_REPLAY), default=None,
              help=f"Tables: past transitions replayed per step (default {_DEFAULTS.replay}).")
@click.option("--epsilon-start", type=click.FloatRange(0, 1), default=None,
              help=f"dqn: probability of a random action at the start (default {_DQN.epsilon_start:g}).")
@click.option("--epsilon-end", type=click.FloatRange(0, 1), default=None,
              help=f"dqn: ... at the end of the decay (default {_DQN.epsilon_end:g}).")
@click.option("--epsilon-decay", type=click.FloatRange(0, 1, min_open=True), default=None, metavar="SHARE",
              help=f"dqn: share of the run over which it decays linearly (default {_DQN.epsilon_fraction:g}).")
@click.option("--batch-size", type=click.IntRange(min=1), default=None, metavar="N",
              help=f"dqn, td3: transitions per update (default {_DQN.batch_size}; td3 {_TD3.batch_size}).")
@click.option("--buffer", type=click.IntRange(min=1), default=None, metavar="N",
              help=f"dqn, td3: transitions the replay buffer keeps (default {_DQN.buffer_capacity}; td3 "
                   f"{_TD3.buffer_capacity}).")
@click.option("--learning-starts", type=click.IntRange(min=0), default=None, metavar="N",
              help=f"dqn, td3: steps of experience before the first update (default {_DQN.learning_starts}; td3 "
                   f"{_TD3.learning_starts}).")
@click.option("--train-every", type=click.IntRange(min=1), default=None, metavar="N",
              help=f"dqn, td3: env steps between updates (default {_DQN.train_every}; td3 {_TD3.train_every}).")
@click.option("--target-update", type=click.IntRange(min=1), default=None, metavar="N",
              help=f"dqn: updates between copies into the target networks (default {_DQN.target_update_every}).")
@click.option("--goal-draw", type=click.Choice(list(GOAL_DRAWS)), default=None,
              help=f"td3: how exploration picks its goal: uniform over every goal, kept until reached, or rare "
                   f"(reachable goals only, rarely reached ones more often; default {_TD3.goal_draw}).")
@click.option("--action-smoothness", type=click.FloatRange(min=0), default=None, metavar="W",
              help=f"td3: weight of the actors' penalty on changing action from one replayed observation to the "
                   f"next, against chatter (default {_TD3.action_smoothness:g}; 0: none).")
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
    gamma: float | None,
    epsilon: float | None,
    learning_rate: float | None,
    episode_length: int | None,
    replay: int | None,
    epsilon_start: float | None,
    epsilon_end: float | None,
    epsilon_decay: float | None,
    batch_size: int | None,
    buffer: int | None,
    learning_starts: int | None,
    train_every: int | None,
    target_update: int | None,
    goal_draw: str | None,
    action_smoothness: float | None,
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
    The deep learners (dqn, td3) show "goals reached N/M" instead: N of
    their M goals were entered at least once while exploring. At the end
    they print, per goal, how often it was reached and (dqn) its greedy
    value at the run's first episode starts and how much that moved over
    the last tenth of the run; a goal never reached gets a warning. On an
    env with a tabular model, dqn is also checked against the optimum as
    tables are ("primitives N/M near optimal").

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
        ignored = [name for name in _HYPERPARAMETERS
                   if ctx.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE]
        if ignored:
            warn(f"--resume keeps the bundle's hyper-parameters; ignoring --{', --'.join(n.replace('_', '-') for n in ignored)}")
    chosen = "table" if method == "value-iteration" else learner or default_learner(env)  # value iteration: tables
    if network is not None and chosen != "dqn":
        raise InputError("--network applies to deep q-learning only (--learner dqn)")
    settings = {"gamma": gamma, "epsilon": epsilon, "learning_rate": learning_rate, "episode_length": episode_length,
                "replay": replay, "epsilon_start": epsilon_start, "epsilon_end": epsilon_end,
                "epsilon_decay": epsilon_decay, "batch_size": batch_size, "buffer": buffer,
                "learning_starts": learning_starts, "train_every": train_every, "target_update": target_update,
                "goal_draw": goal_draw, "action_smoothness": action_smoothness}
    given = {name: value for name, value in settings.items() if value is not None}
    _refuse_foreign(given, chosen)
    # The other learners' configs stay at their defaults: only the chosen one reads its own.
    mine = {kind: given if kind == chosen else {} for kind in _FIELDS}
    if chosen == "table" and learning_rate is None and _stochastic(env):
        mine["table"] = {**mine["table"], "learning_rate": STOCHASTIC_LEARNING_RATE}
    deep_config = dataclasses.replace(_config(_DQN, "dqn", mine["dqn"]), network=network)
    options = TrainOptions(
        method=method,
        steps=steps,
        constraints=None if constraints is None else parse_constraints(constraints),
        seed=seed,
        resume=resume,
        config=_config(_DEFAULTS, "table", mine["table"]),
        checkpoint_every=checkpoint_every,
        learner=learner,
        device=device,
        deep_config=deep_config,
        goals=goals,
        td3_config=_config(_TD3, "td3", mine["td3"]),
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
    if result.reach is not None:
        for line in result.reach.lines():
            stderr.print(f"smc:   {line}", highlight=False, markup=False)
    warn_all(result.warnings)
