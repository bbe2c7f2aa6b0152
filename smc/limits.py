"""Every size a user can pass, bounded in one place, with the bound said in the refusal.

A number on the command line or in a file decides how much memory smc
allocates or how long a loop runs. Each bound here is what the library
checks (so Python callers are refused too) and what the command-line
options are declared with (``smc.cli.common``), so ``--help`` shows it and a
new option picks it up by using the same constant. Counts that only cost
time (``--episodes``, ``--steps``, ``--learn``) are not capped: they run
with a progress bar and bounded memory, and Ctrl-C keeps what was done.

File sizes are bounded by :data:`smc.fileio.MAX_INPUT_BYTES`.

Files bring sizes too: every architecture field a network manifest can carry
(:class:`smc.skills.networks.NetworkSpec`) and every setting and counter of a
resumed learner is bounded here, so a crafted file is refused on load rather
than allocating terabytes or running one forward pass for days.
"""

from __future__ import annotations

from smc.errors import LimitError

__all__ = [
    "MAX_ACTIONS",
    "MAX_BATCH",
    "MAX_BUFFER_CAPACITY",
    "MAX_CONSTRAINTS",
    "MAX_COUNT",
    "MAX_CURVE_POINTS",
    "MAX_EPISODE_STEPS",
    "MAX_GOALS",
    "MAX_IMAGE_SIDE",
    "MAX_JOBS",
    "MAX_LAYERS",
    "MAX_NUMBER_LENGTH",
    "MAX_OBSERVATIONS",
    "MAX_RENDER_ELEMENTS",
    "MAX_REPLAY",
    "MAX_REPLAY_BYTES",
    "MAX_THREADS",
    "MAX_VIEW_SIDE",
    "MAX_VIN_ITERATIONS",
    "MAX_WIDTH",
    "MAX_SEED",
    "MAX_SEEDS",
    "MAX_STATES_LIMIT",
    "MAX_TABLE_BYTES",
    "check_range",
    "check_replay_size",
    "check_table_size",
]

#: Seeds are what numpy and Gymnasium accept everywhere: ``0 .. 2**32 - 1``.
MAX_SEED = 2**32 - 1

#: Seeds one benchmark run learns side by side (``smc bench --seeds``): each is a row of every table.
MAX_SEEDS = 10_000

#: Worker processes ``smc bench --jobs`` starts on one machine: each is a Python process importing smc and
#: building an experiment's tables (hundreds of MB); more workers than cores only wait for each other.
MAX_JOBS = 256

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


#: Constraints of one set of primitives: the tables and goal heads grow as ``2**|C|``; eight already means
#: 256 copies of the env.
MAX_CONSTRAINTS = 8

#: The largest counter smc keeps (steps, episodes, updates): what an int64 holds.
MAX_COUNT = 2**63 - 1

# -- networks: every architecture field a manifest can carry ---------------------

#: Layers of a network's torso or head (Mnih et al.'s CNN has 3 and 1).
MAX_LAYERS = 64

#: Units of one layer, hidden width or convolution channels (the widest default is 512).
MAX_WIDTH = 65_536

#: Output heads of a network: goals (label sets times violated sets; Moving Targets has 80).
MAX_GOALS = 1_000_000

#: Env actions per head.
MAX_ACTIONS = 4096

#: Observations a one-hot network reads (``Discrete(n)``), and entries of one vector observation.
MAX_OBSERVATIONS = 10_000_000

#: Pixels of an image side, and of a convolution's kernel or stride.
MAX_IMAGE_SIDE = 4096

#: Cells of a value-iteration network's view side (Moving Targets shows 10 x 10).
MAX_VIEW_SIDE = 64

#: Value-iteration sweeps of a VIN per forward pass (the default plans 24): each one is a step
#: of every planned path, and a pass is not interrupted, so this bounds how long Ctrl-C waits.
MAX_VIN_ITERATIONS = 256

# -- deep q-learning: the settings a resumed learner carries -----------------------

#: Transitions one replay buffer keeps (the default keeps 50,000).
MAX_BUFFER_CAPACITY = 10_000_000

#: The most memory a replay buffer may take (two observations per transition, allocated up front).
MAX_REPLAY_BYTES = 8 * 1024**3

#: Transitions per update (each teaches every goal; the default is 64).
MAX_BATCH = 65_536

#: CPU threads of one learner.
MAX_THREADS = 1024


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


def check_replay_size(capacity: int, observation_bytes: int) -> None:
    """Refuse a replay buffer that would not fit :data:`MAX_REPLAY_BYTES`, before allocating it.

    Raises:
        LimitError: with the capacity and the size it would take.
    """
    size = 2 * capacity * observation_bytes
    if size > MAX_REPLAY_BYTES:
        raise LimitError(
            f"a replay buffer of {capacity:,} transitions of {observation_bytes:,}-byte observations would take "
            f"{size / 1024**3:,.1f} GiB; at most {MAX_REPLAY_BYTES / 1024**3:g} GiB"
        )
