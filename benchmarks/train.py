"""Skill-primitive training, measured: throughput, sample efficiency, exact solve time.

Run from the repository root (about two minutes on two cores)::

    .venv/bin/python benchmarks/train.py            # everything, 5 seeds
    .venv/bin/python benchmarks/train.py --seeds 2  # quicker

It prints, in one run:

1. **Throughput**: env steps per second of :class:`smc.skills.GoalQLearner`
   (one numpy update over transitions x violated sets x goals) against the
   same algorithm written as a straightforward Python loop over goals
   (:class:`LoopLearner` below), on the office, and checks both learn the
   same tables.
2. **Sample efficiency**: env steps of Q-learning until skill machines built
   from the learned bundle (compiled from docs/TASKS.md tasks 1-3 with the
   office's alphabet) succeed zero-shot from every one of the 94 start
   cells, run with :func:`smc.runtime.execute`. Compared with the paper's
   1e6 pretraining steps, for smc's learner, its online variant (no replay)
   and Algorithm 9 as the thesis writes it (:class:`Algorithm9Learner`:
   terminate is a real action that ends the episode, goals enter the buffer
   when reached, only the visited violated set is updated).
3. **Value iteration**: wall-clock to the exact primitives of each built-in env.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from smc.discount import DEFAULT_GAMMA
from smc.envs import make_env
from smc.pipeline import skill_machine_for_env, text_compile_input
from smc.runtime import execute
from smc.skills import (
    PENALTY,
    R_MAX,
    R_MIN,
    GoalQLearner,
    Primitives,
    QLearningConfig,
    value_iteration,
)
from smc.skills.protocol import fingerprint_of

TASKS = {
    "coffee": "F (coffee & X F office) & G !decoration",
    "patrol": "F (a & X F (b & X F (c & X F d))) & G !decoration",
    "coffee+mail": "(F (coffee & X F (mail & X F office)) | F (mail & X F (coffee & X F office))) & G !decoration",
}
PAPER_STEPS = 1_000_000


class LoopLearner(GoalQLearner):
    """The same learner with its update written as plain Python loops over transitions, violated sets and goals."""

    def _update(self, states, actions, next_states, terminal):
        g_count, alpha, gamma = self.n_goals, self.config.learning_rate, self.config.gamma
        writes = []
        for table, reward in ((self.q_max, R_MAX), (self.q_min, R_MIN)):
            for i in range(len(states)):
                s, a, s2 = int(states[i]), int(actions[i]), int(next_states[i])
                changed = int(self.bits[s]) ^ int(self.bits[s2])
                for c in range(self.k):
                    c2 = c | changed
                    own = int(self.label_id[s2]) * self.k + c2
                    for g in range(g_count):
                        ends = reward if g == own else PENALTY
                        if terminal[i]:
                            target = ends
                        else:
                            target = gamma * max(float(table[s2, c2, g].max()), ends)
                        current = float(table[s, c, g, a])
                        writes.append((table, s, c, g, a, current + alpha * (target - current)))
        for table, s, c, g, a, value in writes:  # all targets read the old values, as in the vector version
            table[s, c, g, a] = value


class Algorithm9Learner:
    """Algorithm 9 as the thesis writes it (vectorised over goals so it runs in reasonable time).

    Actions are the env's plus terminate; terminating ends the episode at goal
    ``(L(s), c)`` and adds it to the buffer; every buffered goal is updated
    with the extended reward on every step, for the visited violated set
    only; entering an env-terminal state ends the episode with reward 0.
    """

    def __init__(self, env, constraints, *, seed=0, gamma=DEFAULT_GAMMA, epsilon=0.5, learning_rate=1.0, episode_length=100):
        from smc.skills.goals import ConstraintSpace

        self.env, self.constraints = env, tuple(constraints)
        self.space = ConstraintSpace(self.constraints)
        self.rng = np.random.default_rng(seed)
        self.gamma, self.epsilon, self.alpha, self.episode_length = gamma, epsilon, learning_rate, episode_length
        self.n_states, self.n_actions, self.k = env.observation_space.n, env.action_space.n, self.space.size
        self.goals: list = []
        self.index: dict = {}
        self.q_max = np.zeros((self.n_states, self.k, 0, self.n_actions + 1))
        self.q_min = np.zeros_like(self.q_max)
        self.steps = 0
        self.fingerprint = fingerprint_of(env)

    def _add_goal(self, goal):
        self.index[goal] = len(self.goals)
        self.goals.append(goal)
        pad = ((0, 0), (0, 0), (0, 1), (0, 0))
        self.q_max, self.q_min = np.pad(self.q_max, pad), np.pad(self.q_min, pad)

    def run(self, steps):
        terminate = self.n_actions
        while self.steps < steps:
            state, info = self.env.reset(seed=int(self.rng.integers(2**31)))
            labels, violated = info["labels"], 0
            goal = int(self.rng.integers(len(self.goals))) if self.goals else None
            for _ in range(self.episode_length):
                if self.steps >= steps:
                    return
                if goal is None or self.rng.random() < self.epsilon:
                    action = int(self.rng.integers(self.n_actions + 1))
                else:
                    values = self.q_max[state, violated, goal]
                    best = np.flatnonzero(values == values.max())
                    action = int(best[self.rng.integers(best.size)])
                self.steps += 1
                if action == terminate:
                    reached = self.space.goal(labels, violated)
                    if reached not in self.index:
                        self._add_goal(reached)
                    hit = np.arange(len(self.goals)) == self.index[reached]
                    for table, reward in ((self.q_max, R_MAX), (self.q_min, R_MIN)):
                        target = np.where(hit, reward, PENALTY)
                        cell = table[state, violated, :, terminate]
                        table[state, violated, :, terminate] = cell + self.alpha * (target - cell)
                    break
                next_state, _, terminated, truncated, info = self.env.step(action)
                next_labels = info["labels"]
                next_violated = violated | (self.space.bits(labels) ^ self.space.bits(next_labels))
                for table in (self.q_max, self.q_min):
                    target = 0.0 if terminated else self.gamma * table[next_state, next_violated].max(axis=-1)
                    cell = table[state, violated, :, action]
                    table[state, violated, :, action] = cell + self.alpha * (target - cell)
                if terminated or truncated:
                    break
                state, labels, violated = next_state, next_labels, next_violated

    def primitives(self):
        order = sorted(range(len(self.goals)), key=lambda i: self.goals[i].sort_key())
        return Primitives(
            q_max=self.q_max[:, :, order], q_min=self.q_min[:, :, order], goals=tuple(self.goals[i] for i in order),
            constraints=self.constraints, gamma=self.gamma, env=self.fingerprint, method="q-learning", steps=self.steps,
        )


def compiled_tasks(env):
    """Each task compiled for the env as ``smc run`` compiles it (its alphabet, the bundle's constraints)."""
    return {
        name: skill_machine_for_env(text_compile_input(text), env, bundle_constraints=("decoration",))[0]
        for name, text in TASKS.items()
    }


class Judge:
    """Runs every task from every start cell with the executor; True when all succeed."""

    def __init__(self):
        base = make_env("office")
        cells = [base.unwrapped.cell_of(s) for s in base.unwrapped.model().start_states]
        self.envs = [make_env("office", start=cell) for cell in cells]
        self.machines = compiled_tasks(base)
        self.episodes = 0

    def solved(self, primitives):
        if primitives.n_goals == 0:
            return False
        for machine in self.machines.values():
            for env in self.envs:
                self.episodes += 1
                if not execute(machine, primitives, env, seed=0, max_steps=200)[0].success:
                    return False
        return True


def checkpoints(limit):
    n = 0
    while n < limit:
        n += 250 if n < 5000 else 1000 if n < 20_000 else 5000 if n < 100_000 else 25_000
        yield min(n, limit)


def steps_to_solve(make_learner, judge, limit):
    """First checkpoint at which every task succeeds from every start (None if never within ``limit``)."""
    learner = make_learner()
    for n in checkpoints(limit):
        learner.run(n)
        if judge.solved(learner.primitives()):
            return n
    return None


def throughput(env_name, steps, warmup=5000):
    """Both learners continue the same warmed-up state (so every goal is in the buffer) for ``steps`` steps."""
    warm = GoalQLearner(make_env(env_name), ("decoration",), seed=0)
    warm.run(warmup)
    state = warm.state()
    rates, tables = {}, {}
    for name, cls in (("vectorised", GoalQLearner), ("per-goal loop", LoopLearner)):
        learner = cls.restore(make_env(env_name), state)
        started, before = time.perf_counter(), learner.steps
        learner.run(before + steps)
        rates[name] = (learner.steps - before) / (time.perf_counter() - started)
        tables[name] = learner.primitives()
    same = np.array_equal(tables["vectorised"].q_max, tables["per-goal loop"].q_max)
    return rates, same, tables["vectorised"].n_goals


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds per learner for sample efficiency")
    parser.add_argument("--loop-steps", type=int, default=1000, help="steps timed for the throughput comparison (office)")
    parser.add_argument("--limit", type=int, default=PAPER_STEPS, help="give up after this many steps")
    args = parser.parse_args(argv)

    print("== throughput: env steps/s, same algorithm (replay 16, constraint decoration) ==")
    for env_name, steps, warmup in (("office", args.loop_steps, 5000), ("office-long", max(100, args.loop_steps // 4), 30_000)):
        rates, same, goals = throughput(env_name, steps, warmup)
        print(
            f"  {env_name:12s} ({goals:2d} goals)  vectorised {rates['vectorised']:8,.0f}  "
            f"per-goal loop {rates['per-goal loop']:6,.0f}  ratio {rates['vectorised'] / rates['per-goal loop']:5.1f}x"
            f"  (same tables: {same})"
        )

    print("\n== sample efficiency: steps until tasks 1-3 succeed zero-shot from all 94 start cells ==")
    judge = Judge()
    variants = {
        "smc (replay 16)": lambda seed: lambda: GoalQLearner(make_env("office"), ("decoration",), seed=seed),
        "smc online (replay 0)": lambda seed: lambda: GoalQLearner(
            make_env("office"), ("decoration",), QLearningConfig(replay=0), seed=seed
        ),
        "Algorithm 9, rate 1": lambda seed: lambda: Algorithm9Learner(make_env("office"), ("decoration",), seed=seed),
        "Algorithm 9, rate 0.1": lambda seed: lambda: Algorithm9Learner(
            make_env("office"), ("decoration",), seed=seed, learning_rate=0.1
        ),
    }
    started = time.perf_counter()
    for name, factory in variants.items():
        results = [steps_to_solve(factory(seed), judge, args.limit) for seed in range(args.seeds)]
        solved = [r for r in results if r is not None]
        shown = ", ".join("-" if r is None else f"{r:,}" for r in results)
        if solved:
            median = statistics.median(solved)
            print(f"  {name:24s} median {median:>9,.0f}  worst {max(solved):>9,}  "
                  f"({PAPER_STEPS / max(solved):6.1f}x fewer than 1e6 at worst)  [{shown}]"
                  + ("" if len(solved) == len(results) else f"  unsolved within {args.limit:,}: {len(results) - len(solved)}"))
        else:
            print(f"  {name:24s} not solved within {args.limit:,} steps  [{shown}]")
    print(f"  ({judge.episodes:,} executor episodes in {time.perf_counter() - started:.0f} s)")

    print("\n== value iteration: wall-clock to exact primitives (median of 5) ==")
    from smc.envs import suggested_constraints_of

    for name in ("office", "office-sink", "four-rooms", "frozen-lake", "office-long"):
        env = make_env(name)
        constraints = suggested_constraints_of(env)
        times = []
        for _ in range(5 if name != "office-long" else 1):
            began = time.perf_counter()
            primitives = value_iteration(env, constraints)
            times.append(time.perf_counter() - began)
        print(f"  {name:12s} {statistics.median(times) * 1000:8.1f} ms  ({primitives.n_goals} goals, {primitives.iterations} sweeps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
