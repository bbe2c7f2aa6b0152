"""``smc train``: learn (or solve for) an env's skill primitives and write a WVF bundle."""

from __future__ import annotations

import re
import signal
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import click
from rich.progress import (
    BarColumn,
    Progress,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
)

from smc.cli.common import stderr, warn
from smc.errors import InputError
from smc.skills.bundle import MANIFEST, check_bundle_target, load_bundle, read_learner_state, save_bundle
from smc.skills.learn import GoalQLearner, QLearningConfig
from smc.skills.primitives import Primitives
from smc.skills.protocol import fingerprint_of

__all__ = ["DEFAULT_STEPS", "command"]

#: Q-learning budget when ``--steps`` is not given (the paper pretrains for 1e6).
DEFAULT_STEPS = 100_000

_DEFAULTS = QLearningConfig()
_HYPERPARAMETERS = {
    "gamma": "gamma",
    "epsilon": "epsilon",
    "learning_rate": "learning_rate",
    "episode_length": "episode_length",
    "replay": "replay",
    "seed": "seed",  # the saved generator state continues; a new seed would be silently unused
}


def _names(text: str | None) -> tuple[str, ...] | None:
    if text is None:
        return None
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if len(set(names)) != len(names):
        raise InputError(f"--constraints lists a name twice: {text}")
    return names


def _default_output(env: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", env).strip("-") + ".wvf"


@contextmanager
def _interruptible() -> Iterator[list[bool]]:
    """Turn the first Ctrl-C into a flag the learner polls; a second one interrupts at once."""
    flag = [False]

    def handler(signum, frame):
        flag[0] = True
        signal.signal(signal.SIGINT, previous)

    previous = signal.signal(signal.SIGINT, handler)
    try:
        yield flag
    finally:
        signal.signal(signal.SIGINT, previous)


def _primitive_report(primitives: Primitives, model) -> str:
    if model is None:
        return ""
    from smc.skills.evaluate import primitive_success

    success = primitive_success(primitives, model)
    good = sum(v >= 0.999 for v in success.values())
    return f"primitives {good}/{len(success)}"


@click.command("train")
@click.option("--env", "env_name", required=True, metavar="ENV", help="Short name (office) or Gymnasium id.")
@click.option("-o", "--output", metavar="PATH", help="Bundle directory to write (default: ENV.wvf).")
@click.option("--method", type=click.Choice(["q-learning", "value-iteration"]), default="q-learning", show_default=True,
              help="Learn from experience, or solve exactly (envs with a tabular model).")
@click.option("--steps", type=click.IntRange(min=1), default=None, metavar="N",
              help=f"Total env steps of q-learning (default {DEFAULT_STEPS}).")
@click.option("--constraints", metavar="A,B", default=None,
              help="Constraint propositions (default: the env's suggestion; '' for none).")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the learner (same seed, same bundle bytes).")
@click.option("--resume", is_flag=True, help="Continue the q-learning bundle at -o PATH up to --steps (default: its own budget).")
@click.option("--gamma", type=click.FloatRange(0, 1, min_open=True, max_open=True), default=_DEFAULTS.gamma, show_default=True,
              help="Discount factor.")
@click.option("--epsilon", type=click.FloatRange(0, 1), default=_DEFAULTS.epsilon, show_default=True,
              help="Exploration: probability of a random action.")
@click.option("--learning-rate", type=click.FloatRange(0, 1, min_open=True), default=_DEFAULTS.learning_rate,
              show_default=True, help="Step size (1 for deterministic envs; 0.1-0.3 for stochastic ones).")
@click.option("--episode-length", type=click.IntRange(min=1), default=_DEFAULTS.episode_length, show_default=True,
              help="Exploration steps between resets.")
@click.option("--replay", type=click.IntRange(min=0), default=_DEFAULTS.replay, show_default=True,
              help="Past transitions replayed per step.")
@click.option("--checkpoint-every", type=click.IntRange(min=1), default=None, metavar="N",
              help="Write a partial bundle every N steps (default: a tenth of --steps, at least 10000).")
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
    checkpoint_every: int | None,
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
    Examples:
      smc train --env office -o office.wvf
      smc train --env office --method value-iteration -o office.wvf
      smc train --env FrozenLake-v1 --labeller smc.envs.frozenlake:frozenlake_labeller \\
                --learning-rate 0.1 --steps 200000
    See man smc-train(1) for the bundle format.
    """
    from smc.envs import make_env, model_of, suggested_constraints_of

    prop_names = None if propositions is None else _names(propositions)
    env = make_env(env_name, labeller=labeller, propositions=prop_names)
    chosen = _names(constraints)
    if chosen is None:
        chosen = suggested_constraints_of(env)
    target = Path(output or _default_output(env_name))
    check_bundle_target(target)  # before training, not after it: a bad -o must not waste the run
    model = model_of(env)

    if method == "value-iteration":
        if resume or steps is not None:
            raise InputError("--resume and --steps apply to q-learning only")
        from smc.skills.exact import value_iteration

        started = time.perf_counter()
        primitives = value_iteration(env, chosen, gamma=gamma)
        elapsed = time.perf_counter() - started
        save_bundle(primitives, target)
        stderr.print(
            f"smc: solved {primitives.n_goals} goals exactly in {primitives.iterations} sweeps "
            f"({elapsed * 1000:.0f} ms); wrote {target}"
        )
        return

    total = DEFAULT_STEPS if steps is None else steps
    fingerprint = fingerprint_of(env)
    if resume:
        if not (target / MANIFEST).is_file():
            raise InputError(f"--resume: {target} is not a bundle to resume (give it with -o PATH)")
        previous = load_bundle(target, env)
        learner = GoalQLearner.restore(env, read_learner_state(target), where=str(target))
        if constraints is not None and tuple(chosen) != learner.constraints:
            raise InputError(
                f"--resume: {target} was trained with constraints {','.join(learner.constraints) or 'none'}, "
                f"not {','.join(chosen) or 'none'}"
            )
        given = [name for name in _HYPERPARAMETERS if ctx.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE]
        if given:
            warn(f"--resume keeps the bundle's hyper-parameters; ignoring --{', --'.join(n.replace('_', '-') for n in given)}")
        if steps is None:  # finish the run that was interrupted, not the default budget
            total = previous.steps_requested or total
        if learner.steps >= total:
            raise InputError(
                f"--resume: {target} already has {learner.steps} steps; ask for more with --steps N (N > {learner.steps})"
            )
        del previous
    else:
        config = QLearningConfig(
            gamma=gamma, epsilon=epsilon, learning_rate=learning_rate, episode_length=episode_length, replay=replay
        )
        learner = GoalQLearner(env, chosen, config, seed=seed, fingerprint=fingerprint)
    every = checkpoint_every or max(10_000, total // 10)
    next_checkpoint = (learner.steps // every + 1) * every
    evaluate_every = max(1000, total // 50)
    next_evaluation = learner.steps + evaluate_every
    status = {"primitives": ""}

    def write(partial: bool) -> None:
        save_bundle(learner.primitives(steps_requested=total, partial=partial), target, learner_state=learner.state())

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
    started, start_steps = time.perf_counter(), learner.steps
    with _interruptible() as interrupted, Progress(*columns, console=stderr, transient=False) as progress:
        bar = progress.add_task("train", total=total, completed=learner.steps, rate="", goals=learner.n_goals, primitives="")

        def on_episode(current: GoalQLearner) -> bool:
            nonlocal next_checkpoint, next_evaluation
            elapsed = time.perf_counter() - started
            rate = (current.steps - start_steps) / elapsed if elapsed > 0 else 0.0
            if current.steps >= next_evaluation:
                status["primitives"] = _primitive_report(current.primitives(), model)
                next_evaluation = current.steps + evaluate_every
            if current.steps >= next_checkpoint:
                write(partial=True)
                next_checkpoint = (current.steps // every + 1) * every
            progress.update(
                bar, completed=current.steps, rate=f"{rate:,.0f} steps/s", goals=current.n_goals,
                primitives=status["primitives"],
            )
            return False

        learner.run(total, on_episode=on_episode, should_stop=lambda: interrupted[0])
        progress.update(bar, completed=learner.steps, goals=learner.n_goals)
    if interrupted[0] and learner.steps < total:
        write(partial=True)
        stderr.print(
            f"smc: interrupted after {learner.steps:,} of {total:,} steps; wrote a partial bundle to {target} "
            f"(resume with: smc train --env {env_name} -o {target} --steps {total} --resume)"
        )
        ctx.exit(130)
    write(partial=False)
    primitives = learner.primitives(steps_requested=total)
    report = _primitive_report(primitives, model)
    stderr.print(
        f"smc: learned {primitives.n_goals} goals from {learner.steps:,} steps"
        f"{'; ' + report if report else ''}; wrote {target}"
    )
