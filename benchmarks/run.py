"""Runtime overhead, measured: the executor against the bare env it drives.

Run from the repository root (under a minute)::

    .venv/bin/python benchmarks/run.py

For each office task it runs the skill machine zero-shot for many episodes
with :func:`smc.runtime.execute` (action tables precomputed, labels read,
constraints tracked, machine stepped), then steps the *same* env through the
same number of episodes of the same lengths with random actions and nothing
else. It prints both wall-clock times and their ratio (the executor's cost
per step relative to the env's own); the target is at most 1.5x. It also
reports the general composition path (composing at every step, what
function-approximated primitives would need) for scale, and, with the
``smc[deep]`` extra, network primitives on Moving Targets: a step of the
executor against one batched forward pass of the two networks (target: at
most 2x).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from smc.envs import make_env  # noqa: E402
from smc.pipeline import skill_machine_for_env  # noqa: E402
from smc.runtime import execute  # noqa: E402
from smc.skills import default_bundle, load_bundle  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EPISODES = 2000


def bare(env, lengths: list[int], seed: int) -> float:
    """Seconds to run episodes of these lengths with random actions."""
    rng = np.random.default_rng(seed)
    actions = rng.integers(env.action_space.n, size=sum(lengths)).tolist()
    position = 0
    started = time.perf_counter()
    env.reset(seed=seed)
    for length in lengths:
        env.reset()
        for _ in range(length):
            env.step(actions[position])
            position += 1
    return time.perf_counter() - started


def main() -> None:
    env = make_env("office")
    primitives = load_bundle(default_bundle("office"), env)
    print(f"office world, {EPISODES} episodes per task")
    print(f"{'task':12} {'steps':>7} {'executor s':>10} {'bare env s':>10} {'ratio':>6} {'general path s':>14}")
    for name in ("coffee", "patrol", "coffee-mail"):
        sm, _ = skill_machine_for_env(ROOT / "tasks" / "office" / f"{name}.ltl", env,
                                      bundle_constraints=primitives.constraints)
        execute(sm, primitives, env, episodes=20, seed=1)  # warm up caches and the machine's memo
        started = time.perf_counter()
        episodes = execute(sm, primitives, env, episodes=EPISODES, seed=0)
        ours = time.perf_counter() - started
        lengths = [e.steps for e in episodes]
        theirs = min(bare(env, lengths, seed) for seed in range(3))
        started = time.perf_counter()
        execute(sm, primitives, env, episodes=EPISODES // 20, seed=0, composition="general")
        general = (time.perf_counter() - started) * 20
        print(f"{name:12} {sum(lengths):7d} {ours:10.3f} {theirs:10.3f} {ours / theirs:6.2f} {general:14.2f}")


def deep(rounds: int = 3) -> None:
    """Network primitives: a step of the executor against one batched forward pass of both networks.

    The networks are Moving Targets' default architecture (a
    value-iteration network) and the CNN, with fresh weights (what they
    learned does not change what a pass costs). The executor's
    step includes that pass, composing the skill over every goal, the env
    step, the labels and the machine; the bare cost is ``batch_values`` on
    the same observations (recorded by an untimed run first; the timed runs
    repeat it exactly), one at a time. The two alternate for ``rounds``
    rounds and each keeps its fastest, so a burst of load from other work
    on the machine does not land on one side only. The env's own step is
    shown for scale: it is part of the executor's step.
    """
    from smc.skills.deep import DeepGoalLearner, DQNConfig
    from smc.skills.torch_support import has_torch

    if not has_torch():
        print("deep: skipped (pip install 'smc[deep]')")
        return
    env = make_env("moving-targets")
    for network in ("vin", "cnn"):
        config = DQNConfig(network=network)
        deep_rows(env, DeepGoalLearner(env, env.unwrapped.suggested_constraints, config, seed=0).primitives(), rounds)


def deep_rows(env, primitives, rounds: int) -> None:
    """The rows of :func:`deep` for one architecture."""
    print(f"moving targets, network primitives ({primitives.spec.describe()}), 40 episodes of 50 steps per task, "
          f"best of {rounds} rounds")
    print(f"{'task':18} {'steps':>6} {'executor ms/step':>16} {'forward ms':>10} {'env step ms':>11} {'ratio':>6}")
    for name in ("any", "blue-or-square", "blue-then-square"):
        sm, _ = skill_machine_for_env(ROOT / "tasks" / "moving-targets" / f"{name}.ltl", env,
                                      bundle_constraints=primitives.constraints, repeat=True)
        recorded = execute(sm, primitives, env, episodes=40, seed=0, max_steps=50, record=True)
        observations = [np.asarray(o)[None] for e in recorded for o in e.observations[:-1]]
        lengths = [e.steps for e in recorded]
        ours = forward = float("inf")
        for _ in range(rounds):
            started = time.perf_counter()
            execute(sm, primitives, env, episodes=40, seed=0, max_steps=50)
            ours = min(ours, time.perf_counter() - started)
            started = time.perf_counter()
            for observation in observations:
                primitives.batch_values(observation, [0])
            forward = min(forward, time.perf_counter() - started)
        steps = len(observations)
        env_step = min(bare(env, lengths, seed) for seed in range(rounds)) / steps
        print(f"{name:18} {steps:6d} {ours / steps * 1000:16.3f} {forward / steps * 1000:10.3f} "
              f"{env_step * 1000:11.3f} {ours / forward:6.2f}")


if __name__ == "__main__":
    main()
    deep()
