"""The thesis' office experiments, as data: which env, which tasks, which figure.

``office`` is Figure 9.8: the four tasks of Table 9.1 learned together, each
episode drawing its task uniformly (``all``), and tasks 1, 3 and 4 learned
alone. The multi-task experiment runs in ``office-long``, the only office
with the letters and coffee drinkers task 4 needs; tasks 1 and 3 alone run
in the plain office. No baseline solves task 4 within the thesis' budget,
which caps their ``all`` curve at 0.75 (the experiment's note says so), so
``all3`` learns tasks 1-3 together in the plain office beside it. ``office-sink`` is Figures 9.10 (task 1, ``1``) and
9.11 (``F office & (!office U coffee)``, ``2``) in the office whose coffee
at (8, 2) ends the episode.

The formulas are those of the repository's ``tasks/`` files (a test keeps
them equal), held here so that an installed smc, which ships no ``tasks/``,
runs the same experiments.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TypeVar

from smc.errors import InputError

__all__ = ["SUITES", "Experiment", "Suite", "TaskSpec", "look_up", "suite"]


@dataclass(frozen=True)
class TaskSpec:
    """One task: its name, the ``tasks/`` file it comes from, and its text."""

    name: str
    file: str
    text: str


@dataclass(frozen=True)
class Experiment:
    """One panel of a figure: an env and the tasks learned in it (several: one drawn per episode)."""

    name: str
    title: str
    env: str
    tasks: tuple[TaskSpec, ...]
    note: str = ""
    """What a reader of the experiment's numbers must know (printed under the table)."""


@dataclass(frozen=True)
class Suite:
    """A figure of the thesis: its experiments, in the thesis' panel order."""

    name: str
    figure: str
    experiments: tuple[Experiment, ...]
    default: tuple[str, ...]

    def experiment(self, name: str) -> Experiment:
        for experiment in self.experiments:
            if experiment.name == name:
                return experiment
        known = ", ".join(e.name for e in self.experiments)
        raise InputError(f"{self.name} has no experiment {name!r} (known: {known})")


COFFEE = TaskSpec(
    "task1", "tasks/office/coffee.ltl",
    "# constraints: decoration\nF (coffee & X F office) & G !decoration\n",
)
PATROL = TaskSpec(
    "task2", "tasks/office/patrol.ltl",
    "# constraints: decoration\nF (a & X F (b & X F (c & X F d))) & G !decoration\n",
)
COFFEE_MAIL = TaskSpec(
    "task3", "tasks/office/coffee-mail.ltl",
    "# constraints: decoration\n"
    "(F (coffee & X F (mail & X F office)) | F (mail & X F (coffee & X F office))) & G !decoration\n",
)
LONG = TaskSpec(
    "task4", "tasks/office-long/long.ltl",
    "# constraints: decoration\n"
    "F (mail & X F (office & X (mail_left U (!mail_left & office\n"
    "  & X F (coffee & X F (office & X (people U (!people & office\n"
    "  & X F (a & X F (b & X F (c & X F (d & X F a))))))))))))\n"
    "  & G !decoration\n",
)
SINK_COFFEE = TaskSpec(
    "task1", "tasks/office-sink/coffee.ltl",
    "# constraints: decoration\nF (coffee & X F office) & G !decoration\n",
)
SINK_UNTIL = TaskSpec("office-until-coffee", "tasks/office-sink/office-until-coffee.ltl", "F office & (!office U coffee)\n")

SUITES = {
    "office": Suite(
        "office",
        "Figure 9.8",
        (
            Experiment("all", "Tasks 1-4, one drawn per episode", "office-long", (COFFEE, PATROL, COFFEE_MAIL, LONG),
                       note="all: the curve is the mean over tasks 1-4, so a method that never completes task 4 is "
                            "capped at 0.75 here (with the default settings no baseline, QL, CRM, HRM or RS, does "
                            "within 400,000 steps; under --preset jair HRM does); all3 is the same without task 4"),
            Experiment("all3", "Tasks 1-3, one drawn per episode (plain office)", "office",
                       (COFFEE, PATROL, COFFEE_MAIL)),
            Experiment("1", "Task 1 (coffee)", "office", (COFFEE,)),
            Experiment("2", "Task 2 (patrol)", "office", (PATROL,)),
            Experiment("3", "Task 3 (coffee and mail)", "office", (COFFEE_MAIL,)),
            Experiment("4", "Task 4 (long)", "office-long", (LONG,)),
        ),
        default=("all", "all3", "1", "3", "4"),
    ),
    "office-sink": Suite(
        "office-sink",
        "Figures 9.10 and 9.11",
        (
            Experiment("1", "Task 1, coffee at (8, 2) absorbing (Fig. 9.10)", "office-sink", (SINK_COFFEE,)),
            Experiment("2", "F office & (!office U coffee) (Fig. 9.11)", "office-sink", (SINK_UNTIL,)),
        ),
        default=("1", "2"),
    ),
}


Named = TypeVar("Named")


def look_up(table: Mapping[str, Named], name: str, what: str) -> Named:
    """``table[name]``, or an InputError naming ``what`` and the known names."""
    if name not in table:
        raise InputError(f"no {what} {name!r} (known: {', '.join(table)})")
    return table[name]


def suite(name: str) -> Suite:
    """The suite called ``name``.

    Raises:
        InputError: there is none.
    """
    return look_up(SUITES, name, "benchmark suite")
