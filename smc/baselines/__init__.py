"""What users compare skill machines against: tabular learners on the product of an env and reward machines.

Every method learns on a :class:`~smc.baselines.product.TaskProduct` (one
env, one or several tasks), for a batch of seeds at once
(:func:`~smc.baselines.learner.train`), with the hyper-parameters of
:class:`~smc.baselines.learner.LearningConfig`, and is measured by the one
evaluation of :mod:`smc.baselines.evaluate`:

* :mod:`~smc.baselines.ql`: Q-learning on the product (QL), and with a
  skill-machine prior smc's own QL-SM (Algorithm 11);
* :mod:`~smc.baselines.crm`: counterfactual experiences (CRM);
* :mod:`~smc.baselines.hrm`: hierarchical RMs, an option per edge (HRM);
* :mod:`~smc.baselines.rs`: reward shaping from value iteration over the machine (RS).

Example:
    >>> from smc.baselines import LearningConfig, QLearning, task_product, train
    >>> from smc.envs import make_env, model_of
    >>> from smc.pipeline import compile_task
    >>> machine = compile_task("tasks/office/coffee.ltl")
    >>> product = task_product(model_of(make_env("office")), [machine], machine.gamma)
    >>> config = LearningConfig(steps=2000, eval_every=1000)
    >>> curves = train(QLearning(product, 2, config), product, [0, 1], config)
    >>> curves.returns.shape
    (2, 3, 1)
"""

from __future__ import annotations

from smc.baselines.config import LearningConfig
from smc.baselines.crm import CounterfactualQLearning
from smc.baselines.evaluate import Policy, evaluate, normalised
from smc.baselines.hrm import HierarchicalRM, recursive_optimum
from smc.baselines.learner import Curves, Learner, fixed_curves, train
from smc.baselines.product import TaskProduct, task_product
from smc.baselines.ql import QLearning
from smc.baselines.rs import ShapedQLearning, machine_values

__all__ = [
    "CounterfactualQLearning",
    "Curves",
    "HierarchicalRM",
    "Learner",
    "LearningConfig",
    "Policy",
    "QLearning",
    "ShapedQLearning",
    "TaskProduct",
    "evaluate",
    "fixed_curves",
    "machine_values",
    "normalised",
    "recursive_optimum",
    "task_product",
    "train",
]
