"""Few-shot learning, measured: QL-SM (Algorithm 11) against plain Q-learning on the same budget.

Run from the repository root (a few minutes on two cores)::

    .venv/bin/python benchmarks/fewshot.py                 # office tasks 1-3 (+ mail), 10 seeds
    .venv/bin/python benchmarks/fewshot.py --seeds 3 --steps 100000

For each task it learns a task Q-function on the office world's product MDP
with both methods, from the same seeds and for the same number of steps,
evaluating the greedy policy from every one of the 94 start cells every
1000 steps. It prints the mean initial return (before any learning), the
mean number of steps each method needs to reach 0.95 of the optimal return
(runs that never get there count as the budget, and are counted), and the
ratio QL / QL-SM of those step counts.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from smc.envs import make_env, model_of  # noqa: E402
from smc.pipeline import skill_machine_for_env  # noqa: E402
from smc.runtime.fewshot import FewShotConfig, learn_few_shot_seeds  # noqa: E402
from smc.runtime.report import learning_optimum  # noqa: E402
from smc.skills import default_bundle, load_bundle  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TASKS = ["coffee", "patrol", "coffee-mail", "mail"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--steps", type=int, default=200_000)
    parser.add_argument("--epsilon", type=float, default=FewShotConfig.epsilon)
    parser.add_argument("--learning-rate", type=float, default=None)
    parser.add_argument("--tasks", nargs="*", default=TASKS)
    options = parser.parse_args()

    env = make_env("office")
    model = model_of(env)
    primitives = load_bundle(default_bundle("office"), env)
    print(f"office world, {len(model.start_states)} start cells, {options.seeds} seeds, "
          f"{options.steps} steps, epsilon {options.epsilon}, learning rate {options.learning_rate or 'auto'}")
    header = (f"{'task':12} {'optimal':>8} {'start QL-SM':>11} {'start QL':>9} "
              f"{'QL-SM steps to 95%':>19} {'QL steps to 95%':>16} {'QL / QL-SM':>10}")
    print(header)
    for name in options.tasks:
        sm, _ = skill_machine_for_env(ROOT / "tasks" / "office" / f"{name}.ltl", env,
                                      bundle_constraints=primitives.constraints)
        optimal = learning_optimum(model, sm)
        starts, reached, missed = {}, {}, {}
        for method, use_sm in (("QL-SM", True), ("QL", False)):
            initial, steps, never = [], [], 0
            config = FewShotConfig(steps=options.steps, epsilon=options.epsilon,
                                   learning_rate=options.learning_rate, use_skill_machine=use_sm)
            # All seeds learn side by side; each learns exactly what learn_few_shot gives it alone.
            for result in learn_few_shot_seeds(sm, primitives, model, config, range(options.seeds)):
                curve = result.curve
                initial.append(curve.mean_return[0])
                hit = curve.steps_to_reach(0.95 * optimal)
                never += hit is None
                steps.append(options.steps if hit is None else hit)
            starts[method], reached[method], missed[method] = statistics.mean(initial), statistics.mean(steps), never

        def shown(method: str, reached: dict = reached, missed: dict = missed) -> str:
            text = f"{reached[method]:.0f}"
            return text + (f" ({missed[method]} never)" if missed[method] else "")

        ratio = reached["QL"] / reached["QL-SM"] if reached["QL-SM"] else float("inf")
        print(f"{name:12} {optimal:8.4f} {starts['QL-SM']:11.4f} {starts['QL']:9.4f} "
              f"{shown('QL-SM'):>19} {shown('QL'):>16} {ratio:10.2f}", flush=True)


if __name__ == "__main__":
    main()
