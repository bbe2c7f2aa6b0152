"""Regenerate (or check) the pretrained bundles shipped in ``smc/bundles/``.

Every built-in tabular env ships exact primitives made by value iteration
over its model, with the env's suggested constraints and gamma 0.9: they are
optimal, take seconds to make, and are what ``smc run --env NAME`` uses when
no ``--bundle`` is given. They have state goals (so the global planner can
run on them) wherever the tables fit (:func:`~smc.skills.exact.check_goal_kind`);
office-long, whose 2700 states would need 583 MiB per table, ships label
goals. Run from a source checkout::

    python -m smc.skills.ship            # rewrite every bundle
    python -m smc.skills.ship office     # just one
    python -m smc.skills.ship --check    # exit 1 if a shipped bundle is stale

Each is equivalent to ``smc train --env NAME --method value-iteration
--goals GOALS -o smc/bundles/NAME.wvf`` with the goals :func:`shipped_goals` picks.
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

__all__ = ["bundle_directory", "main", "make_shipped", "shipped_goals", "stale_bundles"]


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


def stale_bundles(names: list[str] | None = None) -> list[str]:
    """The shipped bundles that are missing or differ from what :func:`make_shipped` makes now."""
    stale = []
    for name in names or list(SHORT_NAMES):
        path = bundle_directory() / f"{name}.wvf"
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
    parser.add_argument("names", nargs="*", metavar="NAME", help=f"short env names: {', '.join(SHORT_NAMES)} (default: all)")
    parser.add_argument("--check", action="store_true", help="only report stale bundles (exit status 1 if any)")
    args = parser.parse_args(argv)
    names = args.names or list(SHORT_NAMES)
    unknown = [n for n in names if n not in SHORT_NAMES]
    if unknown:
        parser.error(f"unknown env {unknown[0]!r}; choose from {', '.join(SHORT_NAMES)}")
    if args.check:
        stale = stale_bundles(names)
        for name in stale:
            print(f"stale: {name}", file=sys.stderr)
        return 1 if stale else 0
    directory = bundle_directory()
    directory.mkdir(exist_ok=True)
    for name in names:
        path = save_bundle(make_shipped(name), directory / f"{name}.wvf")
        size = sum(f.stat().st_size for f in path.iterdir())
        print(f"{path}: {size / 1024:.1f} KiB")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
