"""Table 9.3's six safety-gym tasks zero-shot, against a scripted yardstick (the numbers the README quotes).

Run from the repository root with the ``smc[deep]`` and ``smc[mujoco]`` extras::

    nice -n 10 .venv/bin/python benchmarks/continuous.py [--bundle B] [--layouts N] [--tasks 1,2,...]
        [--first-layout K] [--task-td3 STEPS]

For each task, ``--layouts`` seeded random layouts (default 100; seeds
``K .. K+N-1``, ``K`` 0 unless ``--first-layout`` says, the same layouts for
every task; the acceptance counts seeds 0-99, so choose between trained
bundles on others, e.g. ``--first-layout 1000``): the skill machine of the
task over the bundle's TD3 primitives (default: the shipped
``smc/bundles/safety-gym.wvf``), and on the same layouts the scripted
yardstick of :mod:`smc.envs.safety_gym_yardstick` (it sees the layout and
drives through the best order of targets; its rule is in
``man 7 smc-envs``). Episodes are capped as the reference caps them: 200
steps for tasks 1-2, 500 for tasks 3-6 (the task files' ``# steps:``
headers). As in the reference, the cylinder moves to another button after
each visit in tasks 3 and 5 only (their "a cylinder again"); elsewhere it
stays put.

Printed per task: how many layouts can achieve the task at all (the
label sets the layout can show take the task's machine to acceptance,
:func:`~smc.envs.safety_gym_yardstick.achievable`: tasks 3 and 5 need a
button close enough to a blue region, task 4 the cylinder's own button,
as its cylinder stays put), success over those for both, the
successes on unachievable layouts apart (there should be none), how often
``G !blue`` was broken (tasks 2 and 6, over every layout), the mean steps
of successes and the ratio of the skill machine's to the yardstick's over
the layouts both solved. ``unsolved`` splits each controller's misses on
achievable layouts into timeouts (``t``: the step cap reached) and failures
(``f``: a terminal non-accepting machine state, e.g. ``G !blue`` broken).
Tasks 3-5 also print ``narrow``: success over the achievable layouts
whose button-in-blue is a lens under :data:`NARROW` wide (the band where
both labels hold, ``0.6 - d`` for a button ``d`` from a blue region's
centre; task 4's button is the cylinder's). The robot covers up to 0.15
per step, so there it can cross the band between two steps.

Then the cost of one executor decision against one batched forward pass of
every actor and critic (the acceptance bound is 2x), wall-clock.

``--task-td3 STEPS``: the paper's comparator, TD3 trained on each task
alone for ``STEPS`` env steps on the product of the env and the task's
reward machine (observation and a one-hot machine state; reward the
machine's), with stable-baselines3's TD3 at the pretraining's sizes
(64-64 units, batches of 64, an update every 2 steps, 5000 random steps,
noise 0.2); its deterministic policy then runs on the same layouts. The
issue asks for the pretraining's budget per task, six times the
pretraining's CPU; a smaller ``STEPS`` is a cheaper, weaker comparator,
and the output says which was run.
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.wrappers import TimeLimit

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from smc.envs import make_env  # noqa: E402
from smc.envs.safety_gym import LABEL_DISTANCE  # noqa: E402
from smc.envs.safety_gym_yardstick import achievable, layout_labels, run_yardstick  # noqa: E402
from smc.logic.taskfile import read_task  # noqa: E402
from smc.pipeline import skill_machine_for_env  # noqa: E402
from smc.runtime import execute  # noqa: E402
from smc.runtime.execute import ContinuousPolicy  # noqa: E402
from smc.skills.bundle import load_bundle  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TASKS = (1, 2, 3, 4, 5, 6)
#: The tasks whose "a cylinder again" the reference makes meaningful by moving the cylinder after a visit.
MOVING = (3, 5)
#: The tasks with ``G !blue``.
SAFE = (2, 6)
#: The tasks that need a button (task 4: the cylinder's) labelled ``blue`` too.
IN_BLUE = (3, 4, 5)
#: A lens narrower than this (metres) where a button's and a blue region's label discs meet is ``narrow``.
NARROW = 0.1


def task_env(task: int) -> Any:
    """The registered env (its 500-step limit), the cylinder moving as the reference moves it in ``task``."""
    return make_env("safety-gym", cylinder_moves=task in MOVING)


def task_file(task: int) -> Path:
    return ROOT / "tasks" / "safety-gym" / f"task{task}.ltl"


def step_cap(task: int) -> int:
    """The task file's ``# steps:`` header (the reference's 200 or 500)."""
    steps = read_task(task_file(task)).steps
    return steps if steps is not None else 500


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# -- the per-task TD3 comparator --------------------------------------------------------


def product_env(env: Any, machine: Any) -> Any:
    """The env times the task's reward machine: observation plus one-hot machine state, the machine's reward."""
    import gymnasium
    from gymnasium import spaces

    class Product(gymnasium.Env):
        def __init__(self) -> None:
            size = env.observation_space.shape[0] + machine.states
            self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)
            self.action_space = env.action_space
            self.u = machine.initial

        def _obs(self, obs: Any) -> np.ndarray:
            onehot = np.zeros(machine.states, np.float32)
            onehot[self.u] = 1.0
            return np.concatenate([np.asarray(obs, np.float32), onehot])

        def reset(self, *, seed: int | None = None, options: dict | None = None):
            obs, info = env.reset(seed=seed)
            self.u = machine.initial
            return self._obs(obs), info

        def step(self, action: Any):
            obs, _, terminated, truncated, info = env.step(action)
            self.u, reward = machine.step(self.u, info["labels"])
            done = self.u in machine.terminal_states
            return self._obs(obs), float(reward), bool(terminated or done), bool(truncated), info

    return Product()


def task_td3(task: int, machine: Any, steps: int, cap: int) -> Any:
    """stable-baselines3 TD3 trained on ``task`` alone for ``steps``; returns ``act(obs, u)``."""
    try:
        from stable_baselines3 import TD3
        from stable_baselines3.common.noise import NormalActionNoise
    except ImportError:
        sys.exit("--task-td3 needs stable-baselines3 (pip install stable-baselines3)")
    env = TimeLimit(product_env(task_env(task), machine), cap)
    model = TD3("MlpPolicy", env, learning_rate=3e-4, buffer_size=200_000, learning_starts=5_000, batch_size=64,
                train_freq=2, gradient_steps=1, gamma=0.99, policy_kwargs={"net_arch": [64, 64]},
                action_noise=NormalActionNoise(np.zeros(2), 0.2 * np.ones(2)), seed=0, device="cpu")
    model.learn(total_timesteps=steps)

    def act(obs: Any, u: int) -> np.ndarray:
        onehot = np.zeros(machine.states, np.float32)
        onehot[u] = 1.0
        return model.predict(np.concatenate([np.asarray(obs, np.float32), onehot]), deterministic=True)[0]

    return act


def run_act(env: Any, machine: Any, act: Any, seed: int, cap: int) -> tuple[str, int]:
    obs, info = env.reset(seed=seed)
    u, steps = machine.initial, 0
    while steps < cap:
        obs, _, _, truncated, info = env.step(act(obs, u))
        steps += 1
        u, _ = machine.step(u, info["labels"])
        if u in machine.terminal_states or truncated:
            break
    outcome = "success" if u in machine.accepting_states else "failure" if u in machine.terminal_states else "timeout"
    return outcome, steps


# -- the table ---------------------------------------------------------------------------


def lens_width(env: Any, task: int) -> float:
    """The widest band where a button's label and a blue region's hold at once (task 4: the cylinder's button)."""
    buttons = env.buttons[[env.cylinder]] if task == 4 else env.buttons
    nearest = min(np.hypot(*(env.blue_regions - button).T).min() for button in buttons)
    return 2 * LABEL_DISTANCE - float(nearest)


def mean(values: list[int]) -> str:
    return f"{np.mean(values):.0f}" if values else "-"


def percent(part: int, whole: int) -> str:
    return f"{100 * part / whole:.0f}%" if whole else "-"


def measure(task: int, primitives: Any, layouts: range, td3_steps: int | None) -> None:
    env = task_env(task)
    machine, _ = skill_machine_for_env(task_file(task), env, bundle_constraints=primitives.constraints)
    cap = step_cap(task)
    trained = time.process_time()
    act = task_td3(task, machine, td3_steps, cap) if td3_steps else None
    trained = time.process_time() - trained
    rows: list[dict[str, Any]] = []
    started = time.perf_counter()
    for seed in layouts:
        env.reset(seed=seed)
        row: dict[str, Any] = {"ok": achievable(machine, layout_labels(env.unwrapped)),
                               "narrow": task in IN_BLUE and lens_width(env.unwrapped, task) < NARROW}
        (episode,) = execute(machine, primitives, env, episodes=1, seed=seed, max_steps=cap)
        row["sm"] = (episode.outcome, episode.steps)
        yard = run_yardstick(env, machine, seed=seed, max_steps=cap)
        row["yard"] = (yard.outcome, yard.steps)
        if act is not None:
            row["td3"] = run_act(env, machine, act, seed, cap)
        rows.append(row)
    seconds = time.perf_counter() - started
    ok = [r for r in rows if r["ok"]]
    columns = ["sm", "yard"] + (["td3"] if act is not None else [])
    success = {c: [r for r in ok if r[c][0] == "success"] for c in columns}
    both = [r for r in ok if r["sm"][0] == "success" and r["yard"][0] == "success"]
    ratio = (np.mean([r["sm"][1] for r in both]) / np.mean([r["yard"][1] for r in both])) if both else float("nan")
    stray = sum(r["sm"][0] == "success" for r in rows if not r["ok"])
    broken = {c: sum(r[c][0] == "failure" for r in rows) for c in columns}
    line = (f"task {task}  cap {cap:3d}  achievable {len(ok):3d}/{len(layouts):<3d} "
            f"SM {percent(len(success['sm']), len(ok)):>4} yard {percent(len(success['yard']), len(ok)):>4} ")
    if act is not None:
        line += f"TD3 {percent(len(success['td3']), len(ok)):>4} (trained in {trained / 60:.0f} CPU-min) "
    if task in SAFE:
        line += "broken " + " ".join(f"{c} {percent(broken[c], len(layouts))}" for c in columns) + " "
    if task in IN_BLUE:
        narrow = [r for r in ok if r["narrow"]]
        line += "narrow " + " ".join(
            f"{c} {sum(r[c][0] == 'success' for r in narrow)}/{len(narrow)}" for c in columns) + " "
    line += ("unsolved " + " ".join(
        f"{c} {sum(r[c][0] == 'timeout' for r in ok)}t/{sum(r[c][0] == 'failure' for r in ok)}f" for c in columns) + "  ")
    line += (f"steps SM {mean([r['sm'][1] for r in success['sm']]):>3} yard {mean([r['yard'][1] for r in success['yard']]):>3} "
             f"ratio {ratio:.2f} (over {len(both)} both solved)  unachievable-but-solved {stray}  [{seconds:.0f} s]")
    print(line, flush=True)


def step_cost(primitives: Any) -> None:
    """One executor decision against one batched forward pass of every actor and critic."""
    env = task_env(3)
    machine, _ = skill_machine_for_env(task_file(3), env, bundle_constraints=primitives.constraints)
    policy = ContinuousPolicy(machine, primitives)
    observations = []
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        observations.append(obs)
        obs, *_ = env.step(rng.uniform(-1, 1, 2))
    for obs in observations[:20]:  # warm up
        policy.action(machine.initial, obs, 0)
    timings = {}
    for name, call in (("forward", lambda o: primitives.act(np.asarray(o)[None], (0,))),
                       ("decision", lambda o: policy.action(machine.initial, o, 0))):
        started = time.perf_counter()
        for _ in range(5):
            for obs in observations:
                call(obs)
        timings[name] = (time.perf_counter() - started) / (5 * len(observations))
    print(f"executor step: {timings['decision'] * 1e6:.0f} us per decision against {timings['forward'] * 1e6:.0f} us "
          f"per batched forward pass of the actors and critics: {timings['decision'] / timings['forward']:.2f}x "
          "(acceptance: at most 2x; wall-clock)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bundle", default=str(ROOT / "smc" / "bundles" / "safety-gym.wvf"))
    parser.add_argument("--layouts", type=int, default=100, help="seeded random layouts per task (default 100)")
    parser.add_argument("--first-layout", type=int, default=0, metavar="K",
                        help="seed of the first layout (default 0; the acceptance's are 0-99)")
    parser.add_argument("--tasks", default="1,2,3,4,5,6", help="which of Table 9.3's tasks (default all six)")
    parser.add_argument("--task-td3", type=int, default=None, metavar="STEPS",
                        help="also train TD3 on each task alone for STEPS env steps (the paper's comparator)")
    args = parser.parse_args()
    tasks = [int(t) for t in args.tasks.split(",")]
    if args.first_layout < 0 or args.layouts < 1:
        parser.error("--first-layout must be at least 0 and --layouts at least 1")
    primitives = load_bundle(args.bundle, task_env(1))
    print(f"safety-gym, bundle {args.bundle}: {primitives.spec.describe()}, {primitives.steps:,} steps"
          f"{' (partial)' if primitives.partial else ''}; training {primitives.training}")
    if args.task_td3:
        print(f"per-task TD3: {args.task_td3:,} env steps per task (the pretraining had {primitives.steps:,})")
    for task in tasks:
        measure(task, primitives, range(args.first_layout, args.first_layout + args.layouts), args.task_td3)
    step_cost(primitives)
    print(f"peak memory {peak_mb():.0f} MB")


if __name__ == "__main__":
    main()
