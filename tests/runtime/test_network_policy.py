"""The executor's policy over network primitives composes on the batched env-action values, as on the protocol's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torch")

from smc.envs import make_env  # noqa: E402
from smc.pipeline import skill_machine_for_env  # noqa: E402
from smc.runtime.execute import ZeroShotPolicy  # noqa: E402
from smc.skills.compose import compose, skill_values  # noqa: E402
from smc.skills.deep import DeepGoalLearner  # noqa: E402
from smc.skills.protocol import BatchedSkillPrimitives  # noqa: E402

TASKS = Path(__file__).resolve().parents[2] / "tasks" / "moving-targets"


@pytest.mark.parametrize("task", ["blue-or-square", "blue-then-square"])
def test_batched_values_compose_as_the_protocols_values(task: str) -> None:
    env = make_env("moving-targets", observation="symbolic")
    primitives = DeepGoalLearner(env, env.unwrapped.suggested_constraints, seed=0).primitives()  # fresh weights
    assert isinstance(primitives, BatchedSkillPrimitives)
    sm, _ = skill_machine_for_env(TASKS / f"{task}.ltl", env, bundle_constraints=primitives.constraints, repeat=True)
    policy = ZeroShotPolicy(sm, primitives)
    rng = np.random.default_rng(0)
    observation, _ = env.reset(seed=0)
    for _ in range(20):
        violated = int(rng.integers(primitives.space.size))
        for u in policy.skills:
            q_max, q_min = primitives.values(observation, violated)  # (G, A + 1), terminate last
            expected = skill_values(compose(sm.skill(u), q_max, q_min, primitives.goals), primitives.n_actions)
            assert np.array_equal(policy.values(u, observation, violated), expected)
        observation, *_ = env.step(int(rng.integers(primitives.n_actions)))
