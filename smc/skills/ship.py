"""Regenerate (or check) the pretrained bundles shipped in ``smc/bundles/``.

Every built-in tabular env ships exact primitives made by value iteration
over its model, with the env's suggested constraints and gamma 0.9: they are
optimal, take seconds to make, and are what ``smc run --env NAME`` uses when
no ``--bundle`` is given. They have state goals (so the global planner can
run on them) wherever the tables fit (:func:`~smc.skills.exact.check_goal_kind`);
office-long, whose 2700 states would need 583 MiB per table, ships label
goals. Moving Targets, which has no model, gets a network bundle learned by
deep q-learning with the defaults (a value-iteration network) for the
budget :data:`NETWORK_BUNDLES` gives (5e4 steps; the ``smc[deep]`` extra;
9.8 minutes of CPU, 18 of wall time on the shared two cores, 83 KiB);
Safety Gym, whose actions are continuous, gets an actor-critic bundle learned by TD3 with the
defaults (the ``smc[deep]`` and ``smc[mujoco]`` extras) for its budget there (see
:data:`NETWORK_BUNDLES`). ``--check`` compares a learned bundle's provenance (settings,
budget, seed, architecture) with what would be made now instead of retraining. MiniGrid's
DoorKey ships nothing.

The Moving Targets network bundle predates two changes and was not
retrained. Its respawns now draw from a stream of their own (where objects
reappear changes, not what the network reads from an observation), and a
constraint is now violated when a step enters it (not when its truth
changes): its
learner replays only violated sets that hold the state's constraints, where
both rules give the same violated sets and values, and a Moving Targets
episode never starts on an object (docs/THEORY.md section 6, Lemma 2 and
after). Its training is the same computation under either rule: 2,500 steps
from the shipped settings give bit-identical weights with either. Its
provenance records no rule, so ``--check`` accepts it unchanged.

Run from a source checkout::

    python -m smc.skills.ship            # rewrite every bundle
    python -m smc.skills.ship office     # just one
    python -m smc.skills.ship --check    # exit 1 if a shipped bundle is stale

Each is equivalent to ``smc train --env NAME --method value-iteration
--goals GOALS -o smc/bundles/NAME.wvf`` with the goals :func:`shipped_goals`
picks (``smc train --env moving-targets --learner dqn --steps 50000 -o
smc/bundles/moving-targets.wvf`` for the network bundle, ``smc train --env safety-gym
--learner td3 --steps 500000 -o smc/bundles/safety-gym.wvf`` for the actor-critic one).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from smc.envs.registry import SHORT_NAMES
from smc.errors import InputError
from smc.skills.bundle import load_bundle, save_bundle
from smc.skills.primitives import Primitives

__all__ = ["NETWORK_BUNDLES", "SHIPPED", "bundle_directory", "main", "make_shipped", "shipped_goals", "stale_bundles"]

#: Shipped bundles learned rather than solved by value iteration: the learner (``smc train --learner``) and
#: its step budget. Moving Targets' value-iteration network reaches the yardstick in a quarter of the
#: 2e5-step default; Safety Gym's 5e5 TD3 steps are the pretraining ceiling (5e5 steps, 60 CPU-minutes): 40 CPU-minutes, about
#: 208 steps per CPU-second, peak 465 MB on one core of the 2-core machine while another training ran on the other).
NETWORK_BUNDLES: dict[str, tuple[str, int]] = {"moving-targets": ("dqn", 50_000), "safety-gym": ("td3", 500_000)}
#: The built-in envs that have a bundle recipe here (MiniGrid's, on an optional package, has none).
SHIPPED = tuple(name for name in SHORT_NAMES if name != "doorkey")


def bundle_directory() -> Path:
    """``smc/bundles`` next to this package."""
    return Path(__file__).resolve().parents[1] / "bundles"


def shipped_goals(env: Any, constraints: tuple[str, ...]) -> str:
    """``"states"`` where state-goal tables fit, else ``"labels"``."""
    from smc.envs import model_of
    from smc.skills.exact import check_goal_kind

    model = model_of(env)
    if model is None:
        return "labels"
    try:
        check_goal_kind("states", model.n_states, 1 << len(constraints), model.n_actions)
    except InputError:
        return "labels"
    return "states"


def make_shipped(name: str) -> Primitives:
    """The exact primitives shipped for the short env name ``name``."""
    from smc.envs import make_env, suggested_constraints_of
    from smc.skills.exact import value_iteration

    env = make_env(name)
    try:
        constraints = tuple(suggested_constraints_of(env))
        return value_iteration(env, constraints, goals=shipped_goals(env, constraints))
    finally:
        env.close()


def _same(a: Primitives, b: Primitives) -> bool:
    import numpy as np

    return (
        a.env == b.env
        and a.goals == b.goals
        and a.constraints == b.constraints
        and a.gamma == b.gamma
        and np.array_equal(a.q_max, b.q_max)
        and np.array_equal(a.q_min, b.q_min)
    )


def _network_provenance(name: str) -> dict[str, Any]:
    """What a freshly made learned bundle's manifest would say about how it was made."""
    from smc.envs import make_env, suggested_constraints_of
    from smc.skills.deep_train import start_learner
    from smc.skills.td3 import ActorCriticSpec

    env = make_env(name)
    kind, steps = NETWORK_BUNDLES[name]
    learner, _ = start_learner(env, bundle_directory() / f"{name}.wvf", steps=steps,
                               constraints=suggested_constraints_of(env), seed=0, learner=kind)
    spec = learner.spec
    provenance = {
        "method": kind, "seed": 0, "steps": steps, "steps_requested": steps, "partial": False,
        "hyperparameters": learner.config.to_json(), "constraints": list(learner.constraints),
        "goals": [g.to_json() for g in learner.goals],
    }
    if isinstance(spec, ActorCriticSpec):  # an actor-critic bundle says its architecture and its action box apart
        return {**provenance, "network": spec.network_json(), "actions": spec.actions_json()}
    return {**provenance, "network": spec.to_json()}


def _make_network(name: str, path: Path) -> Path:
    from smc.envs import make_env, suggested_constraints_of
    from smc.skills.deep_train import start_learner, train_network_bundle
    from smc.skills.netbundle import save_network_bundle
    from smc.skills.td3 import ActorCriticPrimitives
    from smc.skills.td3_bundle import save_actor_critic_bundle

    env = make_env(name)
    kind, steps = NETWORK_BUNDLES[name]
    learner, total = start_learner(env, path, steps=steps, constraints=suggested_constraints_of(env), seed=0,
                                   learner=kind)
    last = [0]

    def report(current: Any) -> None:
        if current.steps - last[0] >= 10_000:
            last[0] = current.steps
            print(f"{name}: {current.steps:,}/{total:,} steps", file=sys.stderr, flush=True)

    train_network_bundle(learner, path, total, on_progress=report)
    # The resume state is for interrupted runs; the shipped bundle needs only the weights.
    trained = load_bundle(path, env)
    if isinstance(trained, ActorCriticPrimitives):
        return save_actor_critic_bundle(trained, path)
    return save_network_bundle(trained, path)


def _stale_network(name: str, path: Path) -> bool:
    from smc.documents import read_document
    from smc.skills.bundle import MANIFEST

    try:
        manifest = read_document(path / MANIFEST)
        load_bundle(path)
    except Exception:  # noqa: BLE001 - any unreadable bundle is stale
        return True
    return any(manifest.get(key) != value for key, value in _network_provenance(name).items())


def stale_bundles(names: list[str] | None = None) -> list[str]:
    """The shipped bundles that are missing or differ from what :func:`make_shipped` makes now."""
    stale = []
    for name in names if names is not None else list(SHIPPED):
        path = bundle_directory() / f"{name}.wvf"
        if name in NETWORK_BUNDLES:
            if _stale_network(name, path):
                stale.append(name)
            continue
        try:
            shipped = load_bundle(path)
        except Exception:  # noqa: BLE001 - any unreadable bundle is stale
            stale.append(name)
            continue
        if not isinstance(shipped, Primitives) or not _same(shipped, make_shipped(name)):
            stale.append(name)
    return stale


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m smc.skills.ship", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"short env names: {', '.join(SHIPPED)} (default: all)")
    parser.add_argument("--check", action="store_true", help="only report stale bundles (exit status 1 if any)")
    args = parser.parse_args(argv)
    names = args.names or [name for name in SHIPPED if name not in NETWORK_BUNDLES]
    unknown = [n for n in names if n not in SHIPPED]
    if unknown:
        parser.error(f"unknown env {unknown[0]!r}; choose from {', '.join(SHIPPED)}")
    if args.check:
        stale = stale_bundles(names)
        for name in stale:
            print(f"stale: {name}", file=sys.stderr)
        return 1 if stale else 0
    directory = bundle_directory()
    directory.mkdir(exist_ok=True)
    for name in names:
        target = directory / f"{name}.wvf"
        path = _make_network(name, target) if name in NETWORK_BUNDLES else save_bundle(make_shipped(name), target)
        size = sum(f.stat().st_size for f in path.iterdir())
        print(f"{path}: {size / 1024:.1f} KiB")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
