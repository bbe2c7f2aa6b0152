"""Room on the Python stack for walking deep formulas, only while a walk runs.

Formulas up to :data:`smc.logic.parser.MAX_DEPTH` operators deep are walked
recursively (the evaluator, normal forms, the simplifier), and each level can
take a few Python frames. Rather than raising the interpreter's recursion
limit for the whole process when smc is imported, the entry points of those
walks are wrapped in :func:`deep_recursion`, which raises the limit for the
duration of the call and puts the caller's limit back afterwards.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from typing import ParamSpec, TypeVar

__all__ = ["FRAMES", "deep_recursion"]

#: The recursion limit a walk of a MAX_DEPTH-deep formula needs (Python
#: frames, not C stack: 3.11's interpreter does not recurse in C for them).
FRAMES = 20_000

P = ParamSpec("P")
R = TypeVar("R")


def deep_recursion(function: Callable[P, R]) -> Callable[P, R]:
    """``function`` with the recursion limit at least :data:`FRAMES` while it runs."""

    @functools.wraps(function)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        previous = sys.getrecursionlimit()
        if previous >= FRAMES:
            return function(*args, **kwargs)
        sys.setrecursionlimit(FRAMES)
        try:
            return function(*args, **kwargs)
        finally:
            sys.setrecursionlimit(previous)

    return wrapper
