"""Deep world value functions, measured against their yardsticks (the numbers the README quotes).

Run from the repository root with the ``smc[deep]`` extra installed::

    nice -n 10 .venv/bin/python benchmarks/deep.py office
    nice -n 10 .venv/bin/python benchmarks/deep.py moving-targets --bundle MT.wvf [--dqn-steps N] [--seeds 0,1,2]
        [--dqn-torso vin|cnn|own]
    nice -n 10 .venv/bin/python benchmarks/deep.py moving-targets --reference [--bundle MT.wvf]
    nice -n 10 .venv/bin/python benchmarks/deep.py doorkey [--steps N] [--save-bundle B | --bundle B]
        [--episode-length N] [--dqn-steps N]
    nice -n 10 .venv/bin/python benchmarks/deep.py values --steps N [--view pad] [--observation symbolic] [--hindsight K]
        [--train-every K]
    nice -n 10 .venv/bin/python benchmarks/deep.py values --bundle MT.wvf
    nice -n 10 .venv/bin/python benchmarks/deep.py fit [--updates N] [--states N] [--hidden 1024x1024] [--observation ...]

``office``: the deep learner on one-hot office observations against exact
value iteration (the largest error over every state, violated set, goal and
env action of both WVFs), the composition error bound of Theorem 6.5 (for
every pair of primitives, the error of their OR and AND against the largest
error of the two), and the zero-shot success of office tasks 1-3 from every
start.

``moving-targets``: Table 9.2's four tasks zero-shot with the bundle, 100
episodes of 50 steps for each of ``--seeds``, against the shortest-path
oracle on the same episodes (the env's respawns have their own random
stream, so both meet the same boards), and a DQN trained directly on each
task for ``--dqn-steps`` (the paper's comparator; the same budget as the
bundle's pretraining by default). Ratios to the oracle are printed for the
undiscounted total reward and the discounted return apart, each as mean ±
std over the seeds. The DQN has the WVFs' torso and training aids by
default (``--dqn-torso``: ``vin``/``cnn`` with the aids of
:class:`DQNConfig`; ``own`` the few-shot learner's CNN and constant step
size, the comparator the README quoted first). With ``--reference`` the skill machines run on
:class:`~smc.skills.reference.ReferencePrimitives` instead (the env's own
search for each goal's optimal value; the bundle's goals, constraints and
discount if one is given, else every goal the env can show): what
composition and the skill machine reach with values as good as they get,
so the gap to the oracle that is left is not the learner's. No DQN then.

``doorkey``: MiniGrid DoorKey-5x5, ``F goal`` through the skill machine of a
bundle learned for ``--steps`` (or read with ``--bundle``), against a DQN
trained on that task for the same steps (``--dqn-steps``): success rate and
the mean steps of the successful episodes, over 100-step episodes, next to
the shortest paths of the same episodes (breadth-first search). Both
learners explore in ``--episode-length`` episodes (default 100; MiniGrid's
own limit for DoorKey-5x5 is 250 steps).

``values``: the deep learner on Moving Targets for ``--steps`` with the
given observation, view, hindsight horizon and update rate, then its ``Q_MAX`` against
the env's searched values (:func:`smc.skills.reference.value_errors`: error
by distance to the goal, how often the greedy action is optimal, per goal
and for the composed skills of Table 9.2's tasks), and the four tasks
zero-shot against the oracle on ``--episodes`` episodes: a fixed small
budget to compare learner settings by. With ``--bundle`` it measures that
bundle instead of training one.

``fit``: the same measurement for the network alone, regressed for
``--updates`` onto the searched values of ``--states`` random-walk states
(no bootstrapping, no exploration): the ceiling any RL targets could reach
with that network and that many updates.

Every timing is wall-clock on whatever machine runs it, with peak memory;
the project's machine has two cores shared with other engineers, so the
numbers are noisy and say so.
"""

from __future__ import annotations

import argparse
import dataclasses
import resource
import sys
import time
from itertools import combinations
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from smc.envs import make_env, model_of  # noqa: E402
from smc.logic.boolexpr import conj, disj, var  # noqa: E402
from smc.pipeline import skill_machine_for_env  # noqa: E402
from smc.runtime import execute  # noqa: E402
from smc.runtime.deep_fewshot import DeepFewShotConfig, learn_few_shot_deep  # noqa: E402
from smc.skills.bundle import load_bundle  # noqa: E402
from smc.skills.compose import compose  # noqa: E402
from smc.skills.deep import DeepGoalLearner, DQNConfig  # noqa: E402
from smc.skills.exact import exact_values  # noqa: E402
from smc.skills.networks import encode_observations  # noqa: E402
from smc.skills.reference import ReferencePrimitives, reference_q_max, value_errors  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MT_TASKS = ("any", "blue-purple-other", "blue-or-square", "blue-then-square")


def peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# -- office ---------------------------------------------------------------------


def office(steps: int) -> None:
    env = make_env("office")
    config = DQNConfig(train_every=1, target_update_every=50, learning_rate=1e-3, batch_size=256, learning_starts=500)
    learner = DeepGoalLearner(env, ("decoration",), config, seed=0)
    started, cpu = time.perf_counter(), time.process_time()
    learner.run(steps)
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    primitives = learner.primitives()
    q_max, q_min, goals, _ = exact_values(model_of(env), ("decoration",))
    assert goals == primitives.goals
    cells = np.arange(108)
    learned = [primitives.batch_values(cells, np.full(108, c)) for c in (0, 1)]
    l_max = np.stack([v[0] for v in learned], axis=1)  # (S, K, G, A)
    l_min = np.stack([v[1] for v in learned], axis=1)
    e_max = np.abs(l_max - q_max[..., :4]).max()
    e_min = np.abs(l_min - q_min[..., :4]).max()
    print(f"office, deep learner, one-hot observations: {steps} steps in {wall:.0f} s wall ({cpu:.0f} s CPU), "
          f"{steps / wall:.0f} steps/s, peak {peak_mb():.0f} MB")
    print(f"  largest error against value iteration: Q_MAX {e_max:.4f}, Q_MIN {e_min:.4f} "
          f"(target 0.05; every state, violated set, goal and env action)")
    # Theorem 6.5: OR and AND of learned primitives err no more than the primitives they compose.
    names = primitives.propositions
    errors = {}
    for p in names:
        exact = compose(var(p), q_max[..., :4], q_min[..., :4], goals)
        errors[p] = np.abs(compose(var(p), l_max, l_min, goals) - exact).max()
    worst_ratio = 0.0
    rows = []
    for a, b in combinations(names, 2):
        bound = max(errors[a], errors[b])
        for _op, expression in (("|", disj(var(a), var(b))), ("&", conj(var(a), var(b)))):
            exact = compose(expression, q_max[..., :4], q_min[..., :4], goals)
            error = np.abs(compose(expression, l_max, l_min, goals) - exact).max()
            rows.append(error <= bound + 1e-6)
            worst_ratio = max(worst_ratio, error / bound if bound > 0 else 0.0)
    print(f"  Theorem 6.5: {sum(rows)}/{len(rows)} OR/AND compositions of two primitives err no more than "
          f"the worse of the two (largest ratio {worst_ratio:.3f}); primitive errors "
          + ", ".join(f"{p} {e:.3f}" for p, e in errors.items()))
    starts = list(model_of(env).start_states)
    for task in ("coffee", "patrol", "coffee-mail"):
        sm, _ = skill_machine_for_env(ROOT / "tasks" / "office" / f"{task}.ltl", env, bundle_constraints=("decoration",))
        episodes = execute(sm, primitives, env, episodes=len(starts), start_states=starts, max_steps=300)
        print(f"  {task}: zero-shot success {sum(e.success for e in episodes)}/{len(episodes)} from every start")


# -- a DQN trained directly on one task (the paper's comparator) ----------------------------


def task_dqn(env, machine, primitives, steps: int, seed: int = 0, episode_length: int = 50, torso: str | None = None):
    """A plain DQN on the product of the env and the reward machine (few-shot learning without the skill machine).

    One head per machine state; ``primitives`` only lend their constraints.
    ``torso`` is ``vin`` or ``cnn`` (None: the few-shot learner's own choice,
    a CNN for images). With the WVFs' torso it also takes the WVFs' training
    aids (:meth:`DeepFewShotConfig.like`: replay, learning starts, target
    updates, exploration, the decaying step size), so that what differs from
    the skill machine is composition alone. Returns its greedy policy
    ``act(obs, u)``.
    """
    shared = dict(steps=steps, eval_every=steps, eval_episodes=1, max_episode_steps=episode_length,
                  use_skill_machine=False, seed=seed)
    if torso is None:
        config = DeepFewShotConfig(**shared)
    else:
        config = DeepFewShotConfig.like(DQNConfig(episode_length=episode_length, network=torso), **shared)
    policy = learn_few_shot_deep(machine, primitives, env, config).policy
    # A plain DQN reads no violated set.
    return lambda observation, state: policy(observation, state, 0)


def run_policy(env, machine, act, episodes: int, seed: int, max_steps: int):
    """Mean total reward, failures, successes, the successes' mean steps of ``act(obs, u)`` over ``episodes`` episodes,
    each episode's steps if it succeeded (else None), and the mean discounted return."""
    totals, failures, successes, lengths, taken_each, discounted = [], 0, 0, [], [], []
    for index in range(episodes):
        obs, _ = env.reset(seed=seed if index == 0 else None)
        u, total, taken, ret, discount = machine.initial, 0.0, 0, 0.0, 1.0
        for _ in range(max_steps):
            obs, _, terminated, truncated, info = env.step(act(obs, u))
            taken += 1
            u, reward = machine.step(u, info["labels"])
            total += reward
            ret += discount * reward
            discount *= machine.gamma
            if u in machine.terminal_states or terminated or truncated:
                break
        failures += u in machine.terminal_states and u not in machine.accepting_states
        successes += u in machine.accepting_states
        if u in machine.accepting_states:
            lengths.append(taken)
        taken_each.append(taken if u in machine.accepting_states else None)
        totals.append(total)
        discounted.append(ret)
    return (float(np.mean(totals)), failures, successes, float(np.mean(lengths)) if lengths else float("nan"), taken_each,
            float(np.mean(discounted)))


# -- moving targets ---------------------------------------------------------------


def dqn_torso(asked: str | None, primitives) -> str | None:
    """The per-task DQN's torso: the one asked for, the WVFs' own by default, None for ``own`` (the old comparator)."""
    if asked == "own":
        return None
    return asked or getattr(getattr(primitives, "spec", None), "kind", None)


def spread(values: list[float]) -> str:
    """``mean ± std`` over seeds (population std; one seed shows no spread)."""
    return f"{np.mean(values):.3f} ± {np.std(values):.3f}"


def moving_targets(bundle: str | None, dqn_steps: int | None, episodes: int, reference: bool, seeds: tuple[int, ...],
                   torso: str | None = None) -> None:
    """Each task's ratios to the oracle, total reward and discounted return apart, as mean ± std over ``seeds``.

    Every seed is ``episodes`` episodes of 50 steps that the skill machine,
    the oracle and the DQN all meet alike (the env's respawns have their own
    stream: common random numbers). The DQN is trained once per task (seed
    0) and evaluated on every seed's episodes.
    """
    env = make_env("moving-targets")
    learned = load_bundle(bundle, env) if bundle else None
    if reference:
        primitives = ReferencePrimitives.like(learned, env) if learned else ReferencePrimitives.for_env(env)
        print(f"moving targets, reference values by search: {len(primitives.goals)} goals, constraints "
              f"{','.join(primitives.constraints)}, gamma {primitives.gamma}")
    else:
        primitives = learned
        print(f"moving targets, bundle {bundle}: {primitives.spec.describe()}, {primitives.steps} steps; "
              f"training {primitives.training}")
    torso = dqn_torso(torso, primitives)
    print(f"seeds {','.join(map(str, seeds))}, {episodes} episodes of 50 steps each; ratios to the shortest-path oracle "
          f"as mean ± std over the seeds; 'reward' is the undiscounted total, 'disc' the discounted return"
          + (f"; DQN: {dqn_steps} steps on the {torso or 'few-shot default (cnn)'} torso" if dqn_steps else ""))
    print(f"{'task':18} {'SM reward':>9} {'oracle':>7} {'reward ratio':>13} {'disc ratio':>13} {'SM fail':>7}"
          f"{'  DQN reward ratio  DQN disc ratio  DQN fail' if dqn_steps else ''}")
    for task in MT_TASKS:
        sm, _ = skill_machine_for_env(ROOT / "tasks" / "moving-targets" / f"{task}.ltl", env,
                                      bundle_constraints=primitives.constraints, repeat=True)
        act = None
        if dqn_steps:
            act = task_dqn(make_env("moving-targets"), sm, primitives, dqn_steps, torso=torso)
        rewards, oracle_rewards, reward_ratios, disc_ratios, fails, steps, seconds = [], [], [], [], 0, 0, 0.0
        dqn_reward_ratios, dqn_disc_ratios, dqn_fails = [], [], 0
        for seed in seeds:
            started = time.perf_counter()
            runs = execute(sm, primitives, env, episodes=episodes, seed=seed, max_steps=50)
            seconds += time.perf_counter() - started
            steps += sum(e.steps for e in runs)
            _, oracle_disc, oracle_totals = env.unwrapped.yardstick(sm, episodes=episodes, seed=seed, max_steps=50,
                                                                     gamma=sm.gamma)
            reward, oracle_reward, oracle_return = (float(np.mean([e.total_reward for e in runs])),
                                                    float(np.mean(oracle_totals)), float(np.mean(oracle_disc)))
            rewards.append(reward)
            oracle_rewards.append(oracle_reward)
            reward_ratios.append(reward / oracle_reward)
            disc_ratios.append(float(np.mean([e.discounted_return for e in runs])) / oracle_return)
            fails += sum(e.outcome == "failure" for e in runs)
            if act is not None:
                dqn_reward, dqn_fail, _, _, _, dqn_return = run_policy(make_env("moving-targets"), sm, act, episodes, seed, 50)
                dqn_reward_ratios.append(dqn_reward / oracle_reward)
                dqn_disc_ratios.append(dqn_return / oracle_return)
                dqn_fails += dqn_fail
        line = (f"{task:18} {np.mean(rewards):9.2f} {np.mean(oracle_rewards):7.2f} {spread(reward_ratios):>13} "
                f"{spread(disc_ratios):>13} {fails:7d}")
        if act is not None:
            line += f"  {spread(dqn_reward_ratios):>16} {spread(dqn_disc_ratios):>15} {dqn_fails:9d}"
        print(line + f"   ({seconds / steps * 1000:.2f} ms/step)", flush=True)


def learner_for(env, config: DQNConfig, iterations: int | None) -> DeepGoalLearner:
    """The learner on Moving Targets, its VIN's sweeps changed to ``iterations`` if given."""
    learner = DeepGoalLearner(env, env.unwrapped.suggested_constraints, config, seed=0)
    if iterations is None or learner.spec.kind != "vin":
        return learner
    spec = dataclasses.replace(learner.spec, iterations=iterations)
    return DeepGoalLearner(env, env.unwrapped.suggested_constraints, config, seed=0, network=spec)


def values(steps: int, episodes: int, observation: str, view: str, changes: dict, iterations: int | None) -> None:
    env = make_env("moving-targets", observation=observation, view=view)
    config = DQNConfig(**{name: value for name, value in changes.items() if value is not None})
    started, cpu = time.perf_counter(), time.process_time()
    learner = learner_for(env, config, iterations)
    learner.run(steps)
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    primitives = learner.primitives()
    print(f"moving targets values: {observation} {view}, hindsight {config.hindsight_steps}, an update every "
          f"{config.train_every} steps, learning rate {learner.learning_rate}, {steps} steps, {learner.updates} updates in "
          f"{wall:.0f} s wall, {cpu:.0f} s CPU ({steps / wall:.0f} steps/s, peak {peak_mb():.0f} MB), {primitives.spec.describe()}")
    report_values(primitives, env, episodes)


def fit(updates: int, states: int, episodes: int, observation: str, view: str, hidden: tuple[int, ...] | None,
        network: str | None, learning_rate: float | None, iterations: int | None) -> None:
    """The ceiling of the network alone: regress Q_MAX onto the searched values, no bootstrapping.

    States come from random walks of up to 20 steps from seeded resets,
    each with a violated set drawn as the learner draws them (every bit
    with one probability drawn per sample, plus the constraints true where
    the agent stands); the loss is the squared error over every reachable
    goal and action. If this cannot fit, no choice of RL targets will.
    """
    import torch

    env = make_env("moving-targets", observation=observation, view=view)
    board = env.unwrapped
    config = DQNConfig(hidden=hidden, network=network, **({"learning_rate": learning_rate} if learning_rate else {}))
    learner = learner_for(env, config, iterations)
    rng = np.random.default_rng(1)
    observations, violated, targets = [], [], []
    started = time.perf_counter()
    for _ in range(states):
        observation_now, _ = board.reset(seed=int(rng.integers(2**31)))
        labels: frozenset[str] = frozenset()
        for _ in range(int(rng.integers(21))):
            observation_now, _, _, _, info = board.step(int(rng.integers(4)))
            labels = info["labels"]
        c = int(learner.table.sample_violated(learner.rng, 1, np.array([learner.space.bits(labels)]))[0])
        observations.append(observation_now)
        violated.append(c)
        targets.append(reference_q_max(env, learner.goals, learner.constraints, c, learner.config.gamma))
    searched = time.perf_counter() - started
    inputs, bits = np.asarray(observations), np.asarray(violated)
    values = torch.as_tensor(np.asarray(targets, dtype=np.float32))
    network, batch = learner.online.q_max, learner.config.batch_size
    started, cpu = time.perf_counter(), time.process_time()
    for _ in range(updates):
        index = rng.integers(states, size=batch)
        out = network(encode_observations(learner.spec, inputs[index], torch, learner.device), learner._bit_table[bits[index]])
        live = torch.as_tensor(learner._reachable[bits[index]])[:, :, None].float()
        loss = (((out - values[index]) ** 2) * live).sum() / (live.sum() * learner.n_actions)
        learner.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        learner.optimizer.step()
    wall, cpu = time.perf_counter() - started, time.process_time() - cpu
    print(f"moving targets fit: {observation} {view}, {states} searched states ({searched:.0f} s), {updates} updates "
          f"of {batch} in {wall:.0f} s wall, {cpu:.0f} s CPU ({cpu / max(updates, 1) * 1000:.1f} ms CPU per update), "
          f"learning rate {learner.learning_rate}, final loss {float(loss.detach()):.5f}, {learner.spec.describe()}")
    report_values(learner.primitives(), env, episodes)


def report_values(primitives, env, episodes: int) -> None:
    """Learned Q_MAX against the searched values, then Table 9.2's tasks against the oracle."""
    machines = {task: skill_machine_for_env(ROOT / "tasks" / "moving-targets" / f"{task}.ltl", env,
                                            bundle_constraints=primitives.constraints, repeat=True)[0]
                for task in MT_TASKS}
    skills = sorted({sm.skill(u) for sm in machines.values() for u in range(sm.states) if u not in sm.terminal_states},
                    key=str)
    for line in value_errors(primitives, env, samples=500, skills=skills).lines():
        print("  " + line)
    for task, sm in machines.items():
        runs = execute(sm, primitives, env, episodes=episodes, seed=0, max_steps=50)
        _, disc, oracle = env.unwrapped.yardstick(sm, episodes=episodes, seed=0, max_steps=50, gamma=sm.gamma)
        reward = float(np.mean([e.total_reward for e in runs]))
        ret = float(np.mean([e.discounted_return for e in runs]))
        print(f"  {task:18} reward {reward:6.2f}  oracle {np.mean(oracle):6.2f}  reward ratio {reward / np.mean(oracle):.3f}"
              f"  disc ratio {ret / np.mean(disc):.3f} (seed 0)", flush=True)


# -- minigrid ---------------------------------------------------------------------


def doorkey_shortest(episodes: int, seed: int) -> list[int]:
    """The fewest steps to the goal cell in each evaluation episode (resets seeded as the executor's are).

    Breadth-first search over copies of the MiniGrid env, every action but
    ``done``; the episodes' layouts are those ``execute`` and
    :func:`run_policy` meet (seed on the first reset only).
    """
    import copy
    from collections import deque

    def key(grid_env) -> tuple:
        return tuple(grid_env.agent_pos), grid_env.agent_dir, grid_env.carrying is not None, grid_env.grid.encode().tobytes()

    env, fewest = make_env("doorkey"), []
    for index in range(episodes):
        env.reset(seed=seed if index == 0 else None)
        queue, seen, found = deque([(copy.deepcopy(env.unwrapped), 0)]), {key(env.unwrapped)}, None
        while queue and found is None:
            state, depth = queue.popleft()
            for action in range(6):
                after = copy.deepcopy(state)
                if after.step(action)[2]:
                    found = depth + 1
                    break
                if key(after) not in seen:
                    seen.add(key(after))
                    queue.append((after, depth + 1))
        fewest.append(found)
    return fewest


def doorkey(steps: int, episodes: int, bundle: str | None, save: str | None, episode_length: int,
            dqn_steps: int | None, torso: str | None = None) -> None:
    env = make_env("doorkey")
    if bundle:
        primitives = load_bundle(bundle, env)
        steps = primitives.steps
        print(f"doorkey: WVFs of {bundle} ({steps} steps, {len(primitives.goals)} goals)")
    else:
        started = time.perf_counter()
        learner = DeepGoalLearner(env, (), DQNConfig(episode_length=episode_length), seed=0)
        learner.run(steps)
        wall = time.perf_counter() - started
        primitives = learner.primitives()
        print(f"doorkey: WVFs from {steps} steps ({wall:.0f} s, {steps / wall:.0f} steps/s, peak {peak_mb():.0f} MB, "
              f"{len(primitives.goals)} goals, {episode_length}-step episodes)")
        if save:
            from smc.skills.netbundle import save_network_bundle

            save_network_bundle(primitives, save)
    task = ROOT / "tasks" / "minigrid" / "doorkey-goal.ltl"
    sm, _ = skill_machine_for_env(task, env, bundle_constraints=())
    runs = execute(sm, primitives, env, episodes=episodes, seed=0, max_steps=100)
    fewest = doorkey_shortest(episodes, seed=0)
    print(f"  shortest paths: mean {np.mean(fewest):.1f} steps over the {episodes} episodes")

    def against_shortest(taken: list[int | None]) -> str:
        done = [(t, f) for t, f in zip(taken, fewest, strict=True) if t is not None]
        if not done:
            return "no successes"
        return (f"success {len(done)}/{episodes}, mean steps of successes {np.mean([t for t, _ in done]):.1f} "
                f"(shortest {np.mean([f for _, f in done]):.1f} on those episodes; "
                f"{sum(t == f for t, f in done)} of them in the fewest steps)")

    print("  F goal, skill machine zero-shot: " + against_shortest([e.steps if e.success else None for e in runs]))
    dqn_steps = steps if dqn_steps is None else dqn_steps
    if not dqn_steps:
        return
    torso = dqn_torso(torso, primitives)
    started = time.perf_counter()
    act = task_dqn(make_env("doorkey"), sm, primitives, dqn_steps, episode_length=episode_length, torso=torso)
    wall = time.perf_counter() - started
    taken = run_policy(make_env("doorkey"), sm, act, episodes, 0, 100)[4]
    print(f"  F goal, DQN trained on the task for {dqn_steps} steps ({episode_length}-step episodes, {wall:.0f} s): "
          + against_shortest(taken))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["office", "moving-targets", "doorkey", "values", "fit"])
    parser.add_argument("--bundle", help="moving-targets: the network bundle (default: the shipped one); "
                        "doorkey: a bundle to run instead of training one; values: a bundle to measure instead of training")
    parser.add_argument("--save-bundle", help="doorkey: write the bundle it trains here")
    parser.add_argument("--steps", type=int, default=None, help="office/doorkey: learning steps")
    parser.add_argument("--dqn-steps", type=int, default=None,
                        help="moving-targets/doorkey: steps of the per-task DQN (0: skip; default the WVFs' steps)")
    parser.add_argument("--dqn-torso", choices=["cnn", "vin", "own"], default=None,
                        help="moving-targets/doorkey: the per-task DQN's torso, with the WVFs' training aids (default: "
                        "the WVFs' own, a VIN for the shipped Moving Targets bundle); 'own': the few-shot learner's "
                        "choice and settings (a CNN, constant step size: the comparator the README quoted first)")
    parser.add_argument("--seeds", default="0,1,2",
                        help="moving-targets: comma-separated seeds, each --episodes episodes (default 0,1,2)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--episode-length", type=int, default=100,
                        help="doorkey: exploration episode length of both learners (MiniGrid's own limit is 250)")
    parser.add_argument("--observation", choices=["rgb", "symbolic"], default="rgb", help="values: the observation")
    parser.add_argument("--view", choices=["wrap", "pad"], default="wrap", help="values: the egocentric view")
    parser.add_argument("--hindsight", type=int, default=None, help="values: hindsight horizon (0: off)")
    parser.add_argument("--train-every", type=int, default=None, help="values: env steps between updates")
    parser.add_argument("--updates", type=int, default=5_000, help="fit: regression updates")
    parser.add_argument("--states", type=int, default=20_000, help="fit: searched states to regress on")
    parser.add_argument("--hidden", default=None, help="fit: MLP widths, e.g. 1024x1024 (default: the network choice's)")
    parser.add_argument("--network", choices=["cnn", "vin"], default=None, help="fit/values: the network (default: the choice's)")
    parser.add_argument("--learning-rate", type=float, default=None, help="fit/values: Adam's step size")
    parser.add_argument("--iterations", type=int, default=None, help="fit/values: a VIN's value-iteration sweeps")
    parser.add_argument("--reference", action="store_true",
                        help="moving-targets: run the skill machines on the env's searched values, not a bundle's")
    args = parser.parse_args()
    seeds = tuple(int(seed) for seed in args.seeds.split(","))
    print("(timings on a machine shared with other engineers: wall-clock noisy)")
    if args.what == "office":
        office(args.steps or 20_000)
    elif args.what == "moving-targets":
        from smc.skills import default_bundle

        if args.reference:
            moving_targets(args.bundle, None, args.episodes, reference=True, seeds=seeds)
        else:
            bundle = args.bundle or str(default_bundle("moving-targets"))
            steps = args.dqn_steps if args.dqn_steps is not None else load_bundle(bundle).steps
            moving_targets(bundle, steps, args.episodes, reference=False, seeds=seeds, torso=args.dqn_torso)
    elif args.what == "values" and args.bundle:
        env = make_env("moving-targets", observation=args.observation, view=args.view)
        report_values(load_bundle(args.bundle, env), env, args.episodes)
    elif args.what == "values":
        changes = {"hindsight_steps": args.hindsight, "train_every": args.train_every, "network": args.network,
                   "learning_rate": args.learning_rate}
        values(args.steps or 20_000, args.episodes, args.observation, args.view, changes, args.iterations)
    elif args.what == "fit":
        hidden = tuple(int(width) for width in args.hidden.split("x")) if args.hidden else None
        fit(args.updates, args.states, args.episodes, args.observation, args.view, hidden, args.network, args.learning_rate,
            args.iterations)
    else:
        doorkey(args.steps or 20_000, args.episodes, args.bundle, args.save_bundle, args.episode_length, args.dqn_steps,
                args.dqn_torso)


if __name__ == "__main__":
    main()
