"""``smc run``: execute a task zero-shot (or few-shot) in an env and measure it against the optimum."""

from __future__ import annotations

import io
import json
import sys
import time
from collections.abc import Mapping
from typing import Any

import click
import gymnasium
import numpy as np
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TextColumn,
    TimeElapsedColumn,
)
from rich.table import Table

from smc.cli.common import (
    DISCOUNT,
    SEED,
    OutputFile,
    SmcCommand,
    atomic_writer,
    interruptible,
    print_route,
    route_cells,
    start_kwargs,
    stderr,
    syntax_option,
    warn_all,
    write_output,
)
from smc.documents import syntax_of
from smc.errors import INTERRUPTED, InputError
from smc.limits import MAX_EPISODE_STEPS
from smc.logic.syntaxes import SyntaxName
from smc.logic.taskfile import Task
from smc.pipeline import parse_constraints, parse_names, read_alphabet, read_compile_input
from smc.runtime.run import RunReport, curve_facts

__all__ = ["command", "AnsiAnimation"]

#: The step cap of an episode when neither --max-steps nor the task's '# steps:' header gives one.
DEFAULT_STEP_CAP = 1000


class AnsiAnimation(gymnasium.Wrapper):
    """Prints the env's ``ansi`` rendering to a stream after every reset and step."""

    def __init__(self, env: gymnasium.Env, stream: Any, delay: float) -> None:
        super().__init__(env)
        self.stream = stream
        self.delay = delay

    def _show(self, caption: str) -> None:
        frame = self.env.render()
        if isinstance(frame, str):
            self.stream.write(f"\x1b[H\x1b[2J{caption}\n{frame}\n" if self.stream.isatty() else f"{caption}\n{frame}\n")
            self.stream.flush()
            time.sleep(self.delay)

    def reset(self, **kwargs: Any):
        result = super().reset(**kwargs)
        self._show("reset")
        return result

    def step(self, action: Any):
        result = super().step(action)
        labels = ", ".join(sorted(result[4].get("labels", ()))) or "-"
        self._show(f"action {action}  labels: {labels}")
        return result


def _progress() -> Progress:
    return Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        console=stderr, transient=True,
    )


def _table(title: str, rows: list[tuple[str, str]]) -> Table:
    table = Table(title=title, title_justify="left", show_header=False)
    table.add_column(style="bold")
    table.add_column(justify="right")
    for key, value in rows:
        table.add_row(key, value)
    return table


def _fmt(value: float | None, digits: int = 4) -> str:
    return "-" if value is None else f"{value:.{digits}g}"


@click.command("run", cls=SmcCommand)
@click.argument("task", type=click.Path(dir_okay=False))
@click.option("--env", "env_name", metavar="NAME", help="Env short name or Gymnasium id (default: the task's '# env:' header).")
@click.option("--bundle", "bundle_path", type=click.Path(), metavar="PATH",
              help="WVF bundle (default: the one shipped for the env).")
@click.option("--episodes", type=click.IntRange(min=1), default=100, show_default=True,
              help="Episodes to run (any number: each is counted as it ends; Ctrl-C reports those that finished).")
@click.option("--all-starts", is_flag=True,
              help="Run from every start state of the env's model instead: once each on a deterministic env, "
                   "--episodes times each on a stochastic one.")
@click.option("--seed", type=SEED, default=0, show_default=True, help="Seeds the env's first reset.")
@click.option("--max-steps", type=click.IntRange(1, MAX_EPISODE_STEPS), default=None,
              help="Step cap per episode (default: the task's '# steps:' header, else 1000).")
@click.option("--start", metavar="uniform|classic|X,Y", help="Where grid episodes start (default: the env's own).")
@click.option("--gamma", type=DISCOUNT, default=None,
              help="Discount when compiling a task (default: the bundle's, the paper's 0.9 for shipped ones); "
                   "one too small for the task's depth is refused.")
@click.option("--constraints", "constraints_text", metavar="A,B",
              help="Constraints when compiling a task (default: its header, else the bundle's it mentions).")
@click.option("--no-alphabet", is_flag=True, help="Plan without the env's possible labels (the paper's planner).")
@click.option("--alphabet", "alphabet_file", type=click.Path(dir_okay=False), metavar="FILE",
              help="Plan with the label sets this JSON file lists instead of the env's own (for an env that cannot "
                   "list them).")
@click.option("--repeat", is_flag=True, help="Compile the task to start over each time it is achieved.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object (schema smc.run/1) on stdout.")
@click.option("--render", "render_mode", type=click.Choice(["ansi"]), help="Animate the episodes in the terminal (stderr).")
@click.option("--delay", type=click.FloatRange(0, 10), default=0.15, show_default=True,
              help="Seconds between frames with --render.")
@click.option("--planner", type=click.Choice(["global", "greedy"]), default=None,
              help="global: plan over the bundle's state goals (default where it has them); greedy: the paper's "
              "skill machine.")
@click.option("--explain", is_flag=True, help="Print the global plan's stages from the first episode's start (stderr).")
@click.option("--record", "record_path", type=OutputFile("svg", "png"), metavar="PATH.svg|.png",
              help="Draw the first episode's path over the env picture (and the global plan's targets, numbered).")
@click.option("--learn", "learn_steps", type=click.IntRange(min=1), metavar="STEPS",
              help="Few-shot: learn a task Q-function with the skill machine in the behaviour policy (QL-SM; a DQN "
              "over network primitives).")
@click.option("--compare-ql", is_flag=True, help="With --learn, also run plain Q-learning on the same budget.")
@click.option("--eval-every", type=click.IntRange(min=1), default=1000, show_default=True, help="With --learn: evaluate every K steps.")
@click.option("--curve", "curve_path", type=OutputFile("csv", "json"), metavar="PATH.csv|.json",
              help="With --learn: write the learning curve here (CSV unless the name ends in .json).")
@click.option("--save-q", "q_path", type=OutputFile("npy"), metavar="PATH.npy",
              help="With --learn: save the learned Q_T(s, u, a) here.")
@click.option("--labeller", metavar="MODULE:FUNCTION", help="Label a third-party env with this function.")
@click.option("--propositions", "propositions_text", metavar="A,B", help="The labeller's propositions.")
@syntax_option
def command(
    task: str,
    env_name: str | None,
    bundle_path: str | None,
    episodes: int,
    all_starts: bool,
    seed: int,
    max_steps: int | None,
    start: str | None,
    gamma: float | None,
    constraints_text: str | None,
    no_alphabet: bool,
    alphabet_file: str | None,
    repeat: bool,
    as_json: bool,
    render_mode: str | None,
    delay: float,
    planner: str | None,
    explain: bool,
    record_path: str | None,
    learn_steps: int | None,
    compare_ql: bool,
    eval_every: int,
    curve_path: str | None,
    q_path: str | None,
    labeller: str | None,
    propositions_text: str | None,
    syntax: SyntaxName | None,
) -> None:
    """Run TASK (.ltl, .sm.json, or a reward-machine file) in an env, zero-shot.

    Compiles a task on the fly with the env's possible labels, executes it
    with the env's WVF bundle, and prints success, failure and timeout rates,
    mean steps and mean discounted return, and, where the env has a model,
    the optimal return from the same starts and the ratio. Plans globally
    over the bundle's state goals where it has them (--planner). With
    --learn, continues few-shot with QL-SM (a table over tabular bundles, a
    DQN over network bundles) and reports the learning curve.
    """
    from smc.envs import make_env
    from smc.runtime.run import RunOptions, run_task
    from smc.skills import default_bundle, load_bundle
    from smc.skills.protocol import tabular

    for flag, value in (("--compare-ql", compare_ql), ("--curve", curve_path), ("--save-q", q_path)):
        if value and learn_steps is None:
            raise InputError(f"{flag} needs --learn STEPS")
    given = read_compile_input(task, syntax=syntax)
    if env_name is None:
        env_name = given.value.env if isinstance(given.value, Task) else None
        if env_name is None:
            raise InputError("give --env NAME (the task file has no '# env:' header)")
        _check_header_env(env_name, task)
    if max_steps is None:
        header = given.value.steps if isinstance(given.value, Task) else None
        max_steps = header if header is not None else DEFAULT_STEP_CAP
    propositions = parse_names(propositions_text, what="proposition", option="--propositions") if propositions_text else None
    kwargs = start_kwargs(start)
    if render_mode is not None:
        kwargs["render_mode"] = render_mode
    options = RunOptions(
        episodes=episodes, all_starts=all_starts, seed=seed, max_steps=max_steps, gamma=gamma,
        constraints=parse_constraints(constraints_text) if constraints_text is not None else None,
        use_alphabet=not no_alphabet, alphabet=read_alphabet(alphabet_file) if alphabet_file is not None else None,
        repeat=repeat, record=record_path is not None,
        learn_steps=learn_steps, compare_ql=compare_ql, eval_every=eval_every, planner=planner,
    )
    env = make_env(env_name, labeller=labeller, propositions=propositions, **kwargs)
    try:
        bundle = str(bundle_path or default_bundle(env_name))
        primitives = load_bundle(bundle, env)
        if q_path is not None and not tabular(primitives):
            raise InputError("--save-q saves a table, and over network primitives Q_T is a network",
                             hint="leave out --save-q; --curve still writes the learning curve")
        runner = AnsiAnimation(env, sys.stderr, delay) if render_mode else env
        # The bars appear with the first episode, so an error found while
        # compiling or checking is the only thing on the terminal.
        progress = _progress()
        bars: dict[str, Any] = {}

        def bar(key: str, description: str, total: int | None) -> Any:
            if not bars:
                progress.start()
            if key not in bars:
                bars[key] = progress.add_task(description, total=total)
            return bars[key]

        def on_episode(_: Any) -> None:
            progress.advance(bar("episodes", "episodes", None if all_starts else episodes))

        def on_learning(method: str, done: int) -> None:
            progress.update(bar(method, f"learning ({method})", learn_steps), completed=done)

        with interruptible() as interrupted:
            try:
                report = run_task(
                    given, env, primitives, options, env_name=env_name, bundle=bundle, runner=runner,
                    on_episode=on_episode, on_learning=on_learning, should_stop=lambda: interrupted[0],
                )
            finally:
                if bars:
                    progress.stop()
        warn_all(report.warnings)
        if explain:
            if report.route is None:
                raise InputError("--explain shows the global plan, and this run used the greedy planner")
            print_route(env, report.route)
        if record_path is not None:
            _record(env, report, record_path, seed)
        if report.learning is not None:
            _write_learning_files(report.learning, curve_path, q_path)
    finally:
        env.close()
    if as_json:
        write_output(json.dumps(report.to_json(), indent=2) + "\n", None)
    else:
        _print_report(report)
    if report.interrupted:
        stderr.print(f"smc: interrupted after {report.summary.episodes:,} of {report.episodes_requested:,} episodes"
                     f"{_learned(report)}; the numbers above cover what finished")
        click.get_current_context().exit(INTERRUPTED)


def _check_header_env(name: str, task: str) -> None:
    """Refuse a task whose ``# env:`` header names an env this smc lacks, saying what can be done today."""
    from smc.envs.registry import resolve_env_id

    try:
        resolve_env_id(name)
    except InputError:
        raise InputError(
            f"the task's '# env: {name}' header names an environment this smc does not have",
            file=task,
            hint=f"smc envs lists the environments; the task can still be compiled or drawn: smc compile {task}",
        ) from None


def _learned(report: RunReport) -> str:
    if not report.learning:
        return ""
    return "".join(f" and {r.steps:,} of {r.config.steps:,} {name} learning steps" for name, r in report.learning.items())


def _record(env: gymnasium.Env, report: RunReport, path: str, seed: int) -> None:
    from smc.canvas import save_picture
    from smc.envs import draw_grid
    from smc.envs.moving_targets import MovingTargetsEnv
    from smc.envs.safety_gym import SafetyGymEnv, replayed_drawing

    if isinstance(env.unwrapped, SafetyGymEnv):  # continuous: the first episode's path, replayed from its seed
        save_picture(replayed_drawing(env.unwrapped, seed, report.first_episode.actions), path)
        return
    cells = [c for c in report.first_episode.cells if c is not None]
    if not cells:
        raise InputError("--record needs a grid env that reports info['cell']")
    if isinstance(env.unwrapped, MovingTargetsEnv):  # the board as the episode left it, and the path
        from smc.viz.moving_targets import board_drawing

        save_picture(board_drawing(env.unwrapped, path=cells), path)
        return
    marks = [] if report.route is None else route_cells(env, report.route)
    save_picture(draw_grid(env, agent=cells[-1], path=cells, marks=marks), path)


def _write_learning_files(learning: Mapping[str, Any], curve_path: str | None, q_path: str | None) -> None:
    main = learning["ql-sm"]
    if curve_path is not None:
        if syntax_of(curve_path) == "json":
            text = json.dumps({name: r.to_json() for name, r in learning.items()}, indent=2) + "\n"
        else:
            header, *rows = main.curve.to_csv().splitlines()
            lines = ["method," + header]
            for name, result in learning.items():
                lines += [f"{name},{row}" for row in result.curve.to_csv().splitlines()[1:]]
            text = "\n".join(lines) + "\n"
        write_output(text, curve_path)
    if q_path is not None:
        buffer = io.BytesIO()  # np.save seeks: a FIFO or /dev/stdout cannot, so the bytes are made first
        np.save(buffer, np.asarray(main.q), allow_pickle=False)
        with atomic_writer(q_path, "wb") as handle:
            handle.write(buffer.getvalue())


def _print_report(report: RunReport) -> None:
    summary, sm = report.summary, report.skill_machine
    console = Console(highlight=False)
    rows = [
        ("planner", report.planner),
        ("episodes", str(summary.episodes)),
        ("success rate", f"{summary.success_rate:.1%}"),
        ("failure rate", f"{summary.failure_rate:.1%}"),
        ("timeout rate", f"{summary.timeout_rate:.1%}"),
        ("mean steps", _fmt(summary.mean_steps)),
        ("mean discounted return", _fmt(summary.mean_return)),
    ]
    if summary.optimal_return is not None:
        rows += [
            ("optimal return (same starts)", _fmt(summary.optimal_return)),
            ("return / optimal", _fmt(summary.return_ratio, 3)),
        ]
    if summary.optimal_steps is not None:
        rows.append(("optimal mean steps", _fmt(summary.optimal_steps)))
    if summary.yardstick not in (None, "model"):
        rows = [row for row in rows if not row[0].startswith(("optimal return", "return / optimal"))]
        rows += [
            (f"{summary.yardstick} return", _fmt(summary.optimal_return)),
            ("return / yardstick", _fmt(summary.return_ratio, 3)),
            ("mean total reward", _fmt(summary.mean_total_reward)),
            (f"{summary.yardstick} total reward", _fmt(summary.yardstick_total_reward)),
            ("total reward / yardstick", _fmt(summary.total_reward_ratio, 3)),
        ]
    elif sm.reward_machine.repeat:
        rows.append(("mean total reward", _fmt(summary.mean_total_reward)))
    if report.plan is not None:
        rows.append(("episodes that re-planned on a surprise", str(summary.surprised_episodes)))
    title = f"{sm.formula if sm.formula is not None else 'task'}  on {report.env}"
    console.print(_table(title, rows), markup=False)
    if report.learning:
        # Tabular curves are measured from every start state, the zero-shot table above from the episodes' own starts.
        measured = next(iter(report.learning.values())).config.evaluation
        table = Table(title=f"few-shot learning (returns over {measured})", title_justify="left")
        for header in ("method", "steps", "initial return", "final return", "steps to 95% of optimal"):
            table.add_column(header, justify="right")
        for name, result in report.learning.items():
            facts = curve_facts(result, report.learning_optimum)
            reached = facts["steps_to_95_percent_of_optimal"]
            table.add_row(name, str(result.config.steps), _fmt(facts["initial_return"]), _fmt(facts["final_return"]),
                          "-" if reached is None else str(reached))
        console.print(table, markup=False)
