"""Training a network bundle: the schedule around :class:`~smc.skills.deep.DeepGoalLearner` and
:class:`~smc.skills.td3.TD3GoalLearner`.

What ``smc train --learner dqn`` (and ``--learner td3``, into an actor-critic
bundle) does, as two calls: start (or resume) a learner with every input
checked (:func:`start_learner`), then learn to a total step budget
(:func:`train_network_bundle`), write a partial bundle every
``checkpoint_every`` steps and on interruption, and the final bundle at the
end. Progress goes to a callback; nothing here prints.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium

from smc.errors import InputError
from smc.skills.bundle import MANIFEST, check_bundle_target, load_bundle
from smc.skills.deep import DeepGoalLearner, DQNConfig, NetworkPrimitives
from smc.skills.netbundle import read_network_learner_state, save_network_bundle
from smc.skills.td3 import ActorCriticPrimitives, TD3Config, TD3GoalLearner
from smc.skills.td3_bundle import save_actor_critic_bundle

__all__ = ["DEFAULT_DQN_STEPS", "NetworkTraining", "start_learner", "train_network_bundle"]

#: The learners this schedule drives, by ``--learner`` name: the learner and the primitives it writes.
_LEARNERS: dict[str, tuple[type[DeepGoalLearner] | type[TD3GoalLearner], type[NetworkPrimitives] | type[ActorCriticPrimitives]]] = {
    "dqn": (DeepGoalLearner, NetworkPrimitives),
    "td3": (TD3GoalLearner, ActorCriticPrimitives),
}

#: The deep learner's budget when none is given: the acceptance budget of Moving Targets (the paper uses 1e6).
DEFAULT_DQN_STEPS = 200_000


@dataclass(frozen=True)
class NetworkTraining:
    """How a training call ended."""

    primitives: NetworkPrimitives | ActorCriticPrimitives
    path: Path
    interrupted: bool
    resumed_from: int


def _save(learner: DeepGoalLearner | TD3GoalLearner, target: Path, total: int, partial: bool) -> None:
    tensors, scalars = learner.state()
    if isinstance(learner, TD3GoalLearner):
        save_actor_critic_bundle(learner.primitives(steps_requested=total, partial=partial), target,
                                 learner_tensors=tensors, learner_scalars=scalars)
    else:
        save_network_bundle(learner.primitives(steps_requested=total, partial=partial), target,
                            learner_tensors=tensors, learner_scalars=scalars)


def start_learner(
    env: gymnasium.Env,
    target: str | Path,
    *,
    steps: int | None,
    constraints: Iterable[str],
    config: DQNConfig | TD3Config | None = None,
    seed: int = 0,
    device: str = "cpu",
    resume: bool = False,
    default_steps: int = DEFAULT_DQN_STEPS,
    learner: str = "dqn",
) -> tuple[DeepGoalLearner | TD3GoalLearner, int]:
    """A learner to train into ``target`` and the total step budget, everything checked before any work.

    Args:
        steps: the total env-step budget (``None``: ``default_steps``, or on
            ``resume`` the bundle's own budget).
        resume: continue the partial network bundle at ``target``.
        config: the learner's settings, :class:`~smc.skills.deep.DQNConfig`
            for ``dqn``, :class:`~smc.skills.td3.TD3Config` for ``td3``.
        learner: ``"dqn"`` (a network bundle) or ``"td3"`` (an actor-critic one).

    Raises:
        InputError: a bad target, a bundle that cannot be resumed, or a
            budget already reached.
    """
    path = check_bundle_target(target)
    learner_type, primitives_type = _LEARNERS[learner]
    if not resume:
        return learner_type(env, constraints, config, seed=seed, device=device), steps or default_steps  # type: ignore[arg-type]
    if not (path / MANIFEST).is_file():
        raise InputError(f"--resume: {path} is not a bundle to resume (give it with -o PATH)")
    previous = load_bundle(path, env)
    if not isinstance(previous, primitives_type):
        kind = next((name for name, (_, written) in _LEARNERS.items() if isinstance(previous, written)), "table")
        raise InputError(f"--resume: {path} is a {kind} bundle; resume it with --learner {kind}")
    tensors, scalars = read_network_learner_state(path, previous)
    resumed = learner_type.restore(env, previous.weights, tensors, scalars, device=device, where=str(path))
    if tuple(constraints) != resumed.constraints:
        raise InputError(
            f"--resume: {path} was trained with constraints {','.join(resumed.constraints) or 'none'}, "
            f"not {','.join(constraints) or 'none'}"
        )
    total = steps if steps is not None else (previous.steps_requested or default_steps)
    if resumed.steps >= total:
        raise InputError(f"--resume: {path} already has {resumed.steps} steps; ask for more with --steps N (N > {resumed.steps})")
    return resumed, total


def train_network_bundle(
    learner: DeepGoalLearner | TD3GoalLearner,
    target: str | Path,
    total: int,
    *,
    checkpoint_every: int | None = None,
    on_progress: Callable[[Any], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> NetworkTraining:
    """Train ``learner`` (from :func:`start_learner`) to ``total`` steps, writing the bundle ``target``.

    Args:
        checkpoint_every: write a partial bundle this often (default: a tenth
            of the budget, at least 10,000 steps).
        on_progress: called after every episode.
        should_stop: polled every step; True writes a partial bundle and stops.
    """
    path = Path(target)
    resumed_from = learner.steps
    every = checkpoint_every or max(10_000, total // 10)
    next_checkpoint = (learner.steps // every + 1) * every

    def on_episode(current: Any) -> bool:
        nonlocal next_checkpoint
        if current.steps >= next_checkpoint:
            _save(current, path, total, partial=True)
            next_checkpoint = (current.steps // every + 1) * every
        if on_progress is not None:
            on_progress(current)
        return False

    learner.run(total, on_episode=on_episode, should_stop=should_stop or (lambda: False))
    interrupted = learner.steps < total
    _save(learner, path, total, partial=interrupted)
    return NetworkTraining(learner.primitives(steps_requested=total, partial=interrupted), path, interrupted, resumed_from)
