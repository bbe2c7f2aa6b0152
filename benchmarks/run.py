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
function-approximated primitives would need) for scale.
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


if __name__ == "__main__":
    main()
