"""The discount factor: one default and one check for every stage that discounts.

Planning over a reward machine, learning and solving world value functions,
the optimal yardstick and few-shot learning all discount by ``gamma``. They
share the paper's default, 0.9, and refuse the same values: the Bellman
backups they run converge only for ``0 < gamma < 1``.
"""

from __future__ import annotations

import numbers

from smc.errors import InputError

__all__ = ["DEFAULT_GAMMA", "check_gamma", "is_discount"]

#: The paper's discount factor (thesis section 9.2).
DEFAULT_GAMMA = 0.9


def is_discount(value: object) -> bool:
    """Whether ``value`` is a number strictly between 0 and 1 (Booleans are not numbers here)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and 0.0 < float(value) < 1.0


def check_gamma(gamma: float) -> float:
    """``gamma`` as a float, if it lies strictly between 0 and 1.

    Raises:
        InputError: it does not.
    """
    if not is_discount(gamma):
        raise InputError(f"gamma must be strictly between 0 and 1, got {gamma}")
    return float(gamma)
