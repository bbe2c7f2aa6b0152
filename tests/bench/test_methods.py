"""Each bench method is the one it is named, told apart by how it learns on office task 1, and its band recomputed."""

from __future__ import annotations

import math
import statistics

import numpy as np
import pytest

from smc.baselines import LearningConfig
from smc.bench.results import rows, summarise
from smc.bench.runner import Unit, run_unit

SEEDS = (0, 1, 2)
# 20,000 steps: both CRM's and Q-learning's mean curves reach 95% of the optimum within them (at about
# 12,000 and 17,000 on these seeds), so "steps to 95%" is defined for both; evaluating every 1,000 steps
# resolves that 5,000-step gap.
LEARNING = LearningConfig(steps=20_000, eval_every=1_000)


@pytest.fixture(scope="module")
def runs() -> dict[str, list]:
    return {name: run_unit(Unit("office", "1", name, SEEDS, LEARNING)) for name in ("sm", "ql-sm", "ql", "crm")}


def test_crm_reaches_95_percent_in_fewer_steps_than_q_learning_over_the_same_seeds(runs) -> None:
    ql, crm = (summarise(runs[name])[0] for name in ("ql", "crm"))
    assert ql.initial == crm.initial == 0.0  # both start knowing nothing
    assert crm.steps_to_target is not None and ql.steps_to_target is not None
    assert crm.steps_to_target < ql.steps_to_target
    # Not the same learner under two names: their curves differ from the first learning step on.
    assert not np.array_equal(ql.mean, crm.mean)


def test_ql_sm_starts_at_the_skill_machines_own_return_and_improves_on_it(runs) -> None:
    for zero_shot, learner in zip(runs["sm"], runs["ql-sm"]):
        assert learner.returns[0] == pytest.approx(zero_shot.returns[0])  # Algorithm 11's hand-over, before learning
        assert zero_shot.returns[0][0] > 0.0  # the skill machine solves the task zero-shot: a prior times 0 would not
        assert learner.returns[-1][0] > zero_shot.returns[-1][0]  # and Q-learning then improves on it


def _t975_two_degrees() -> float:
    # Student's t with 2 degrees of freedom has the closed-form CDF 1/2 + t / (2 sqrt(2 + t^2));
    # setting it to 0.975 gives t^2 = 2 * 0.95^2 / (1 - 0.95^2).
    return math.sqrt(2 * 0.95**2 / (1 - 0.95**2))


def test_the_95_percent_band_is_recomputed_from_the_rows(runs) -> None:
    for name in ("ql", "crm"):
        (summary,) = summarise(runs[name], "ci95")
        table = rows(runs[name])
        for index, step in enumerate(summary.steps):
            seeds = [row["normalised_return"] for row in table if row["step"] == step]
            assert len(seeds) == len(SEEDS)
            assert summary.mean[index] == pytest.approx(statistics.fmean(seeds))
            expected = _t975_two_degrees() * statistics.stdev(seeds) / math.sqrt(len(seeds))
            assert summary.half_width[index] == pytest.approx(expected, rel=1e-3)  # the table's t is to 4 figures
        assert summary.half_width.max() > 0.0  # the seeds differ somewhere: the band is not vacuously zero
