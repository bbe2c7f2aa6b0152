"""The global planner, measured side by side with the greedy skill machine and the product-MDP optimum.

Run from the repository root (a few minutes on two cores)::

    .venv/bin/python benchmarks/planner.py             # everything
    .venv/bin/python benchmarks/planner.py --quick     # fewer seeds, episodes and random tasks

Every zero-shot number is over every start state of the env's model, with
the bundle smc ships unless a row says otherwise; "ratio" is the mean
discounted return over the optimal one from the same starts, "worst" the
lowest per-start ratio, and "= opt" how many starts took exactly the
optimal number of steps. It prints, in one run:

1. **The paper's tasks**: office tasks 1-3 and mail-then-office; office-sink
   task 1 and ``F office & (!office U coffee)``; office-long task 4 and the
   four-rooms tasks; FrozenLake (stochastic, many episodes from its start,
   where the plan's routes are assumed rather than followed).
2. **Random tasks nobody tuned for**: seeded co-safe tasks over the office's
   propositions (sequences, disjunctions, conjunctions, avoidance), the
   distribution of the ratio for both planners, and how often the global
   plan is below the greedy one from some start, with the shipped bundle
   and with one that has no constraints at all.
3. **Cost**: planning time per office task against the product-MDP solve of
   the same task (both from the same machine and primitives, in one run),
   and the bundles' sizes with state and with label goals.
4. **Learning**: the Q-learned state-goal bundle, checkpointed every 1,000
   steps, until the global plan is optimal from every start on the four
   office tasks (for a few seeds).

The machine may be shared: the timings are medians and come with the
solver's time from the same run, so their ratio is what to read.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from smc.envs import make_env, model_of, solve
from smc.errors import UnachievableTaskError
from smc.pipeline import skill_machine_for_env, text_compile_input
from smc.runtime import execute
from smc.runtime.planner import plan_globally
from smc.runtime.report import optimal_returns
from smc.skills import GoalQLearner, default_bundle, load_bundle, save_bundle, value_iteration

ROOT = Path(__file__).resolve().parents[1]
OFFICE_TASKS = {
    "task 1 coffee": "tasks/office/coffee.ltl",
    "task 2 patrol": "tasks/office/patrol.ltl",
    "task 3 coffee+mail": "tasks/office/coffee-mail.ltl",
    "mail then office": "tasks/office/mail.ltl",
}


@dataclass(frozen=True)
class Side:
    """One planner's episodes from every start, against the optimum."""

    success: float
    ratio: float
    worst: float
    optimal_steps: int
    starts: int
    surprises: int
    returns: np.ndarray


def _side(episodes, optimum: np.ndarray, shortest: list[int | None]) -> Side:
    returns = np.array([e.discounted_return for e in episodes])
    per_start = np.divide(returns, optimum, out=np.ones_like(returns), where=optimum > 0)
    exact = sum(1 for e, k in zip(episodes, shortest) if k is not None and e.success and e.steps == k)
    return Side(
        success=float(np.mean([e.success for e in episodes])),
        ratio=float(returns.mean() / optimum.mean()) if optimum.mean() > 0 else float("nan"),
        worst=float(per_start.min()),
        optimal_steps=exact,
        starts=len(episodes),
        surprises=sum(e.surprises for e in episodes),
        returns=returns,
    )


def compare(env_name: str, source: str, primitives=None, *, repeats: int = 1, text: bool = False):
    """Greedy and global from every start state (``repeats`` episodes each), and the optimum."""
    env = make_env(env_name)
    primitives = primitives if primitives is not None else load_bundle(default_bundle(env_name), env)
    given = text_compile_input(source) if text else None
    if given is None:
        from smc.pipeline import read_compile_input

        given = read_compile_input(ROOT / source)
    sm, _ = skill_machine_for_env(given, env, bundle_constraints=primitives.constraints)
    model = model_of(env)
    starts = [s for s in model.start_states for _ in range(repeats)]
    optimum, shortest = optimal_returns(model, sm, starts)
    sides = {}
    for planner in ("greedy", "global"):
        if planner == "global" and getattr(primitives, "goal_kind", "labels") != "states":
            sides[planner] = None
            continue
        episodes = execute(sm, primitives, env, episodes=len(starts), start_states=starts, planner=planner, seed=0)
        sides[planner] = _side(episodes, optimum, shortest)
    plan = None if sides["global"] is None else plan_globally(sm, primitives)
    achievable = solve(model, sm, sm.gamma).success
    return sides, float(np.mean(achievable > 0)), plan


def _cell(side: Side | None) -> str:
    if side is None:
        return "n/a (label goals) |"
    return f"{side.success:.1%} | {side.ratio:.3f} | {side.worst:.3f} | {side.optimal_steps}/{side.starts} |"


def paper_tasks(frozen_episodes: int) -> None:
    print("## 1. The paper's tasks, every start state\n")
    print("| env | task | bundle | greedy success | ratio | worst | = opt | global success | ratio | worst "
          "| = opt | surprises | routes followed | achievable starts |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    rows = [("office", name, path, None, "shipped") for name, path in OFFICE_TASKS.items()]
    rows += [
        ("office-sink", "task 1 coffee", "tasks/office-sink/coffee.ltl", None, "shipped"),
        ("office-sink", "F office & (!office U coffee)", "tasks/office-sink/office-until-coffee.ltl", None, "shipped"),
        ("office-long", "task 4", "tasks/office-long/long.ltl", None, "shipped (label goals)"),
        ("four-rooms", "bottom-left then top-right", "tasks/four-rooms/bottom-left-then-top-right.ltl", None,
         "shipped"),
        ("four-rooms", "either top", "tasks/four-rooms/either-top.ltl", None, "shipped"),
    ]
    notes = []
    for env_name, name, path, primitives, bundle in rows:
        sides, achievable, plan = compare(env_name, path, primitives)
        surprises = "-" if sides["global"] is None else str(sides["global"].surprises)
        followed = "-" if plan is None else f"{plan.followed:.0%}"
        print(f"| {env_name} | {name} | {bundle} | {_cell(sides['greedy'])} {_cell(sides['global'])} "
              f"{surprises} | {followed} | {achievable:.1%} |")
        notes += [f"{env_name} / {name} / {bundle}: {spot.describe()}" for spot in (plan.blind_spots if plan else ())]
    sides, achievable, plan = compare("frozen-lake", "tasks/frozen-lake/goal.ltl", repeats=frozen_episodes)
    print(f"| frozen-lake | F goal & G !hole ({frozen_episodes} episodes) | shipped | {_cell(sides['greedy'])} "
          f"{_cell(sides['global'])} {sides['global'].surprises} | {plan.followed:.0%} | {achievable:.1%} |")
    notes += [f"frozen-lake / F goal & G !hole: {spot.describe()}" for spot in plan.blind_spots]
    for line in notes:
        print(f"\nblind spot: {line}")
    lake = model_of(make_env("frozen-lake"))
    print(f"\nFrozenLake: {lake.n_states} states, slippery; the optimum's success probability is "
          f"{float(solve(lake, _ReachGoal(), 0.9).success[0]):.3f} (undiscounted).")


class _ReachGoal:
    """Accept on entering the goal, fail in a hole: FrozenLake's task as a bare machine."""

    initial, states = 0, 3
    terminal_states = frozenset({1, 2})
    accepting_states = frozenset({1})

    def step(self, state: int, labels: frozenset[str]) -> tuple[int, float]:
        if "goal" in labels:
            return 1, 1.0
        return (2, 0.0) if "hole" in labels else (0, 0.0)


PLACES = ("a", "b", "c", "d", "coffee", "mail", "office")
AVOIDABLE = ("decoration", "mail", "office")


def random_task(rng: random.Random) -> str:
    """A co-safe task over the office: a sequence, a disjunction or a conjunction of them, maybe with avoidance."""

    def sequence() -> str:
        stages = rng.sample(PLACES, rng.randint(1, 3))
        text = f"F {stages[-1]}"
        for stage in reversed(stages[:-1]):
            text = f"F ({stage} & X {text})"
        return text

    shape = rng.choice(("sequence", "or", "and", "until"))
    if shape == "sequence":
        goal = sequence()
    elif shape == "or":
        goal = f"({sequence()}) | ({sequence()})"
    elif shape == "and":
        goal = f"({sequence()}) & ({sequence()})"
    else:
        keep, reach = rng.sample(PLACES, 2)
        goal = f"(!{keep} U {reach}) & F {rng.choice(PLACES)}"
    avoid = rng.choice(("", " & G !decoration", f" & G !{rng.choice(AVOIDABLE)}"))
    return f"({goal}){avoid}"


def random_tasks(count: int, seed: int) -> None:
    print(f"\n## 2. {count} random co-safe office tasks (seed {seed}), every start state\n")
    env = make_env("office")
    bundles = {
        "shipped (decoration)": load_bundle(default_bundle("office"), env),
        "no constraints": value_iteration(env, (), goals="states"),
    }
    rng = random.Random(seed)
    tasks: list[str] = []
    while len(tasks) < count:
        text = random_task(rng)
        try:
            skill_machine_for_env(text_compile_input(text), env, bundle_constraints=())
        except UnachievableTaskError:
            continue
        tasks.append(text)
    print("| bundle | planner | min | 10% | median | mean | tasks at 1.000 | tasks with a start below greedy "
          "| worst start below greedy | tasks with blind spots |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for bundle_name, primitives in bundles.items():
        ratios: dict[str, list[float]] = {"greedy": [], "global": []}
        below, worst_gap, blind = 0, 0.0, 0
        for text in tasks:
            sides, _, plan = compare("office", text, primitives, text=True)
            for planner in ratios:
                ratios[planner].append(sides[planner].ratio)
            gap = float((sides["greedy"].returns - sides["global"].returns).max())
            below += gap > 1e-9
            worst_gap = max(worst_gap, gap)
            blind += bool(plan.blind_spots)
        for planner, values in ratios.items():
            v = np.array(values)
            tail = (f"{below} | {worst_gap:.4f} | {blind} |" if planner == "global" else "- | - | - |")
            print(f"| {bundle_name} | {planner} | {v.min():.3f} | {np.quantile(v, 0.1):.3f} | {np.median(v):.3f} | "
                  f"{v.mean():.3f} | {int(np.sum(v > 1 - 1e-9))}/{len(v)} | {tail}")
    print("\nthe first five tasks: " + "; ".join(f"`{t}`" for t in tasks[:5]))


def cost(repeats: int) -> None:
    print("\n## 3. Cost\n")
    env = make_env("office")
    primitives = load_bundle(default_bundle("office"), env)
    model = model_of(env)
    print("| task | plan_globally (median ms) | product-MDP solve (median ms) | solve / plan | sweeps |")
    print("|---|---|---|---|---|")
    from smc.pipeline import read_compile_input

    for name, path in OFFICE_TASKS.items():
        sm, _ = skill_machine_for_env(read_compile_input(ROOT / path), env, bundle_constraints=primitives.constraints)
        times = {"plan": [], "solve": []}
        for _ in range(repeats):
            started = time.perf_counter()
            plan = plan_globally(sm, primitives)
            times["plan"].append(time.perf_counter() - started)
            started = time.perf_counter()
            solve(model, sm, sm.gamma)
            times["solve"].append(time.perf_counter() - started)
        plan_ms, solve_ms = (1000 * statistics.median(times[k]) for k in ("plan", "solve"))
        print(f"| {name} | {plan_ms:.1f} | {solve_ms:.1f} | {solve_ms / plan_ms:.2f}x | {plan.sweeps} |")
    print("\n| env | goals | constraints | bundle bytes with state goals | with label goals | ratio |")
    print("|---|---|---|---|---|---|")
    from smc.envs import suggested_constraints_of

    with tempfile.TemporaryDirectory() as scratch:
        for name in ("office", "office-sink", "four-rooms", "frozen-lake", "office-long"):
            env = make_env(name)
            constraints = suggested_constraints_of(env)
            shipped = load_bundle(default_bundle(name), env)
            size = sum(f.stat().st_size for f in default_bundle(name).iterdir())
            labels = save_bundle(value_iteration(env, constraints), Path(scratch) / f"{name}.wvf")
            label_size = sum(f.stat().st_size for f in labels.iterdir())
            kind = shipped.goal_kind
            state_size = f"{size:,}" if kind == "states" else "not shipped (583 MiB per table)"
            ratio = f"{size / label_size:.1f}x" if kind == "states" else "-"
            print(f"| {name} | {shipped.n_goals} {kind} | {', '.join(constraints) or 'none'} | {state_size} | "
                  f"{label_size:,} | {ratio} |")


def learning(seeds: int, budget: int) -> None:
    print(f"\n## 4. Q-learned state goals: steps until the global plan is optimal from every start ({seeds} seeds)\n")
    env = make_env("office")
    from smc.pipeline import read_compile_input

    machines = {}
    exact = value_iteration(env, ("decoration",), goals="states")
    for name, path in OFFICE_TASKS.items():
        machines[name], _ = skill_machine_for_env(read_compile_input(ROOT / path), env, bundle_constraints=("decoration",))
    model = model_of(env)
    starts = list(model.start_states)
    optimum = {name: optimal_returns(model, sm, starts)[0] for name, sm in machines.items()}
    print("| seed | steps to ratio 1.000 and 100% success on all four tasks | ratio at 5,000 steps (worst task) "
          "| tables equal to value iteration at |")
    print("|---|---|---|---|")
    reached_all = []
    for seed in range(seeds):
        learner = GoalQLearner(env, ("decoration",), seed=seed, goals="states")
        reached, at_5000, equal = None, None, None
        for steps in range(1000, budget + 1, 1000):
            learner.run(steps)
            primitives = learner.primitives()
            worst = 1.0
            ok = True
            for name, sm in machines.items():
                episodes = execute(sm, primitives, env, episodes=len(starts), start_states=starts, planner="global",
                                   max_steps=300)
                returns = np.array([e.discounted_return for e in episodes])
                ratio = float(returns.mean() / optimum[name].mean())
                worst = min(worst, ratio)
                ok &= all(e.success for e in episodes) and ratio > 1 - 1e-9
            if steps == 5000:
                at_5000 = worst
            if ok and reached is None:
                reached = steps
            if equal is None and primitives.goals == exact.goals and np.array_equal(primitives.q_max, exact.q_max):
                equal = steps
            if reached is not None and equal is not None and steps >= 5000:
                break
        reached_all.append(reached)
        print(f"| {seed} | {reached if reached is not None else f'not within {budget:,}'} | "
              f"{'-' if at_5000 is None else f'{at_5000:.3f}'} | {equal if equal is not None else '-'} |")
    found = [r for r in reached_all if r is not None]
    if found:
        print(f"\nmedian {statistics.median(found):,.0f} steps, worst {max(found):,} "
              f"({len(found)}/{seeds} seeds within {budget:,}); the paper pretrains for 1,000,000.")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer seeds, FrozenLake episodes and random tasks")
    parser.add_argument("--tasks", type=int, default=None, help="random tasks (default 50, 12 with --quick)")
    parser.add_argument("--seed", type=int, default=13, help="seed of the random tasks")
    args = parser.parse_args(argv)
    paper_tasks(frozen_episodes=2000 if args.quick else 10_000)
    random_tasks(args.tasks or (12 if args.quick else 50), args.seed)
    cost(repeats=5 if args.quick else 21)
    learning(seeds=1 if args.quick else 3, budget=10_000 if args.quick else 20_000)
    return 0


if __name__ == "__main__":
    sys.exit(main())
