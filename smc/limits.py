"""Every size a user can pass, bounded in one place, with the bound said in the refusal.

A number on the command line or in a file decides how much memory smc
allocates or how long a loop runs. Each bound here is what the library
checks (so Python callers are refused too) and what the command-line
options are declared with (``smc.cli.common``), so ``--help`` shows it and a
new option picks it up by using the same constant. Counts that only cost
time (``--episodes``, ``--steps``, ``--learn``) are not capped: they run
with a progress bar and bounded memory, and Ctrl-C keeps what was done.

File sizes are bounded by :data:`smc.fileio.MAX_INPUT_BYTES`.
"""

from __future__ import annotations

from smc.errors import LimitError

__all__ = [
    "MAX_CURVE_POINTS",
    "MAX_EPISODE_STEPS",
    "MAX_NUMBER_LENGTH",
    "MAX_RENDER_ELEMENTS",
    "MAX_REPLAY",
    "MAX_SEED",
    "MAX_SEEDS",
    "MAX_STATES_LIMIT",
    "MAX_TABLE_BYTES",
    "check_range",
    "check_table_size",
]

#: Seeds are what numpy and Gymnasium accept everywhere: ``0 .. 2**32 - 1``.
MAX_SEED = 2**32 - 1

#: Seeds one benchmark run learns side by side (``smc bench --seeds``): each is a row of every table.
MAX_SEEDS = 10_000

#: Past transitions replayed per learning step (each one is a batched update over every goal).
MAX_REPLAY = 1024

#: The step cap of one episode (``--max-steps``); a recorded episode keeps every step in memory.
MAX_EPISODE_STEPS = 1_000_000

#: The most evaluations one few-shot learning curve holds (``--learn STEPS / --eval-every K``).
MAX_CURVE_POINTS = 100_000

#: The largest ``--max-states`` a translation may be allowed to reach.
MAX_STATES_LIMIT = 1_000_000

#: The most nodes and edges ``smc viz`` hands Graphviz's ``dot`` without ``--force``: about 1,000
#: take a few seconds, 2,300 (a 128-state DFA) 20 s, 6,800 more than two minutes.
MAX_RENDER_ELEMENTS = 1000

#: The most characters one number in a reward-machine text file may have (a state, a reward):
#: Python refuses to convert integers over 4,300 digits, and no machine needs more than a few.
MAX_NUMBER_LENGTH = 100

#: The most memory one table of world values may take (``Q_MAX`` or ``Q_MIN``).
MAX_TABLE_BYTES = 2 * 1024**3


def check_range(name: str, value: int, low: int, high: int) -> int:
    """``value`` if ``low <= value <= high`` (Booleans are not numbers here).

    Raises:
        LimitError: naming ``name`` and the range.
    """
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise LimitError(f"{name} must be an integer from {low:,} to {high:,}, got {value!r}")
    return value


def check_table_size(states: int, violated_sets: int, goals: int, actions: int, *, bytes_per_value: int = 8) -> None:
    """Refuse world-value tables that would not fit :data:`MAX_TABLE_BYTES`, before allocating them.

    Raises:
        LimitError: with the shape and the size it would take.
    """
    size = states * violated_sets * goals * actions * bytes_per_value
    if size > MAX_TABLE_BYTES:
        raise LimitError(
            f"the world value tables would take {size / 1024**3:,.1f} GiB each ({states:,} states x "
            f"{violated_sets:,} violated-constraint sets x {goals:,} goals x {actions:,} actions); "
            f"at most {MAX_TABLE_BYTES / 1024**3:g} GiB",
            hint="use fewer constraints: each one doubles the violated-constraint sets and the goals",
        )
