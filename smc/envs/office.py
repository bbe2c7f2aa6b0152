"""The office gridworld of the reward-machines literature, and two variants.

The layout is the corrected one of docs/OFFICE.md (rooms B and D where the
published figures have them). :class:`OfficeEnv` is the plain world;
:class:`OfficeLongEnv` adds letters and coffee drinkers for the thesis' long
task; :class:`OfficeSinkEnv` makes one coffee cell absorbing for the paper's
robustness experiments.
"""

from __future__ import annotations

from typing import Any

from smc.envs.grid import GridEnv
from smc.envs.layout import Cell, GridLayout, Start
from smc.envs.office_icons import OFFICE_ICONS
from smc.errors import InputError

__all__ = ["OFFICE_LAYOUT", "office_layout", "OfficeEnv", "OfficeLongEnv", "OfficeSinkEnv"]

MAIL: Cell = (7, 4)
OFFICE: Cell = (4, 4)
COFFEE: tuple[Cell, ...] = ((8, 2), (3, 6))


def office_layout() -> GridLayout:
    """Build the 12 x 9 office from the door rules of docs/OFFICE.md.

    Twelve 3 x 3 rooms. The column boundaries 2|3, 5|6 and 8|9 are walls
    except in rows 1 and 7; the row boundary 5|6 is a wall except at
    x in {1, 4, 7, 10}, and 2|3 except at x in {1, 10}.
    """
    walls: set[frozenset[Cell]] = set()
    for x in (2, 5, 8):
        for y in range(9):
            if y not in (1, 7):
                walls.add(frozenset({(x, y), (x + 1, y)}))
    for y, doors in ((2, {1, 10}), (5, {1, 4, 7, 10})):
        for x in range(12):
            if x not in doors:
                walls.add(frozenset({(x, y), (x, y + 1)}))
    objects: dict[Cell, frozenset[str]] = {
        (1, 1): frozenset({"a"}),
        (1, 7): frozenset({"b"}),
        (10, 7): frozenset({"c"}),
        (10, 1): frozenset({"d"}),
        MAIL: frozenset({"mail"}),
        OFFICE: frozenset({"office"}),
    }
    objects.update({cell: frozenset({"coffee"}) for cell in COFFEE})
    for cell in ((4, 1), (7, 1), (4, 7), (7, 7), (1, 4), (10, 4)):
        objects[cell] = frozenset({"decoration"})
    return GridLayout(
        width=12,
        height=9,
        propositions=("a", "b", "c", "d", "coffee", "mail", "office", "decoration"),
        objects=objects,
        # The letters of the original reward-machines code and of docs/OFFICE.md.
        symbols={"a": "a", "b": "b", "c": "c", "d": "d", "mail": "e", "coffee": "f", "office": "g", "decoration": "n"},
        walls=frozenset(walls),
        classic_start=(2, 1),
        icons=OFFICE_ICONS,
    )


#: The office layout, shared by every office env (it is immutable).
OFFICE_LAYOUT = office_layout()


class OfficeEnv(GridEnv):
    """The office gridworld (Toro Icarte et al. 2018; skill machines, ICLR 2024).

    ## Description

    A 12 x 9 grid of twelve 3 x 3 rooms joined by doors. The agent fetches
    coffee and mail, visits the office and the four corner rooms, and must
    not step on the decorations. What it has to do comes from a reward
    machine, never from the env. Layout (``|`` and ``---`` are walls)::

        y\\x 0   1   2   3   4   5   6   7   8   9   10  11
        8   .   .   . | .   .   . | .   .   . | .   .   .
        7   .   b   .   .   n   .   .   n   .   .   c   .
        6   .   .   . | f   .   . | .   .   . | .   .   .
           ---     --- ---     --- ---     --- ---     ---
        5   .   .   . | .   .   . | .   .   . | .   .   .
        4   .   n   . | .   g   . | .   e   . | .   n   .
        3   .   .   . | .   .   . | .   .   . | .   .   .
           ---     --- --- --- --- --- --- --- ---     ---
        2   .   .   . | .   .   . | .   .   f | .   .   .
        1   .   a   @   .   n   .   .   n   .   .   d   .
        0   .   .   . | .   .   . | .   .   . | .   .   .

    ## Action Space

    | Num | Action | Effect |
    |-----|--------|--------|
    | 0   | up     | y + 1  |
    | 1   | right  | x + 1  |
    | 2   | down   | y - 1  |
    | 3   | left   | x - 1  |

    Moving into a wall or off the grid leaves the agent where it is.

    ## Observation

    ``Discrete(108)``: the cell index ``y * 12 + x``, which is also the
    state index of :meth:`model`. ``info["cell"]`` is ``(x, y)``.

    ## Rewards

    Always 0.0: rewards come from the task's reward machine.

    ## Termination

    Never terminates; the registered env truncates after 1000 steps.

    ## Propositions

    ``a b c d`` (rooms A-D at (1, 1), (1, 7), (10, 7), (10, 1)), ``coffee``
    ((8, 2) and (3, 6)), ``mail`` ((7, 4)), ``office`` ((4, 4)) and
    ``decoration`` ((4, 1), (7, 1), (4, 7), (7, 7), (1, 4), (10, 4)). Each
    is true while the agent is in its cell; ``info["labels"]`` holds the
    true ones after ``reset`` and every ``step``. Decorations can be entered
    (that is "breaking" one); ``decoration`` is the suggested constraint.

    ## Starting State

    ``start="uniform"`` (default): uniformly over the 94 cells that carry no
    proposition, so an episode never starts on an object.
    ``start="classic"``: the cell (2, 1) of the literature. ``start=(x, y)``:
    that cell.

    ## Registered Configurations

    * ``smc/Office-v0`` (short name ``office``)
    """

    suggested_constraints = ("decoration",)

    def __init__(self, *, start: Start = "uniform", render_mode: str | None = None) -> None:
        super().__init__(OFFICE_LAYOUT, start=start, render_mode=render_mode)


class OfficeSinkEnv(OfficeEnv):
    """The office with one absorbing coffee cell (thesis Figures 9.10 and 9.11).

    ## Description

    As :class:`OfficeEnv`, except that entering the sink cell ends the
    episode, as in the skill-machines reference code, where the agent could
    never leave it again. That breaks the "global reachability" assumption
    of skill machines: the office can no longer be reached from the sink.
    The default sink is the coffee at (8, 2), which is the nearer coffee
    from the classic start (9 steps, against 12 for (3, 6)), so a zero-shot
    agent that greedily heads for the nearest coffee fails from the classic
    start, while the optimal agent detours to (3, 6).

    ## Action Space

    As :class:`OfficeEnv`.

    ## Observation

    As :class:`OfficeEnv`: ``Discrete(108)``, ``y * 12 + x``.

    ## Rewards

    Always 0.0: a task whose reward machine is not done when the agent
    enters the sink fails there, with no reward.

    ## Termination

    Entering the sink terminates the episode (its step still reports the
    sink's labels, ``coffee``, so a task that only wanted coffee succeeds
    there). The model marks the sink terminal, and its actions keep the
    agent in place. The registered env truncates after 1000 steps.

    ## Propositions

    As :class:`OfficeEnv`; the sink still carries ``coffee``.

    ## Arguments

    ``sink``: which coffee cell ends the episode, (8, 2) (default) or (3, 6).
    ``start`` and ``render_mode`` as for :class:`OfficeEnv`.

    ## Registered Configurations

    * ``smc/OfficeSink-v0`` (short name ``office-sink``)
    """

    def __init__(self, *, sink: Cell = (8, 2), start: Start = "uniform", render_mode: str | None = None) -> None:
        sink = (int(sink[0]), int(sink[1]))
        if sink not in COFFEE:
            raise InputError(f"sink must be a coffee cell, one of {COFFEE[0]} or {COFFEE[1]}; got {sink}")
        self.sink = sink
        super().__init__(start=start, render_mode=render_mode)

    def _move(self, cell: Cell, action: int) -> Cell:
        return cell if cell == self.sink else super()._move(cell, action)

    def _ends_episode(self, cell: Cell) -> bool:
        return cell == self.sink


class OfficeLongEnv(OfficeEnv):
    """The office with letters to deliver and people who want coffee (thesis task 4).

    ## Description

    The office layout plus two counters, for the thesis' long task 4
    ("deliver mail until there is none left, then coffee while people want
    it, then patrol A-B-C-D-A"). At ``reset`` ``letters`` letters wait in
    the mail room and ``people`` people in the office want one coffee each.
    The agent has two hands: one for a letter, one for a cup.

    * Entering the mail cell with no letter in hand, while letters wait,
      picks one up.
    * Entering a coffee cell with no cup in hand, while someone wants
      coffee *and all the mail is delivered*, takes a cup. People ask for
      coffee only once the mail round is over; without this rule an agent
      crossing a coffee cell on a mail errand would carry a cup along,
      serve it with the last letter, and leave ``people U ...`` of task 4
      unsatisfiable (the task's stages are mail first, then coffee).
    * Entering the office delivers the letter in hand and serves the cup in
      hand (both, if the agent carries both).

    Carrying one thing at a time is what makes "until there is no mail
    left" a loop: ``letters`` round trips mail room -> office. Everything else
    moves exactly as in :class:`OfficeEnv`.

    ## Action Space

    As :class:`OfficeEnv`.

    ## Observation

    ``Discrete(108 * (2 * letters + 1) * (2 * people + 1))``; with the
    defaults ``Discrete(2700)``. The observation is
    ``108 * mode + (y * 12 + x)`` with ``mode = (2 * people + 1) * m + c``:
    ``m`` in ``0..2*letters`` counts mail progress (``m // 2`` letters
    delivered, a letter in hand when ``m`` is odd) and ``c`` in
    ``0..2*people`` counts coffee progress the same way. ``info`` also has
    ``letters_waiting``, ``carrying_mail``, ``people_waiting`` and
    ``carrying_coffee``.

    ## Rewards

    Always 0.0.

    ## Termination

    Never terminates; the registered env truncates after 1000 steps.

    ## Propositions

    Those of :class:`OfficeEnv` (tied to cells; ``mail`` stays true at the
    mail cell when it is empty) plus two that depend on the counters, true
    in every cell:

    * ``mail_left``: some letter is not delivered yet (waiting or in hand).
      It turns false on the very step that delivers the last letter, so that
      step's labels contain ``office`` and not ``mail_left``.
    * ``people``: someone still wants coffee; turns false on the step that
      serves the last person, in the office.

    The docs/TASKS.md reconstruction of task 4 is solvable as written when
    ``letters >= 2`` and ``people >= 2`` (the defaults): its
    ``X (mail_left U (!mail_left & office & ...))`` starts the step *after*
    an office visit, so that visit must leave mail behind, and with no
    "stay" action the last delivery must be a later visit. With one letter
    (or one person) the task is unsatisfiable.

    ## Arguments

    ``letters`` (default 2) and ``people`` (default 2), each at least 1;
    ``start`` and ``render_mode`` as for :class:`OfficeEnv`.

    ## Registered Configurations

    * ``smc/OfficeLong-v0`` (short name ``office-long``)
    """

    mode_propositions = ("mail_left", "people")

    def __init__(
        self,
        *,
        letters: int = 2,
        people: int = 2,
        start: Start = "uniform",
        render_mode: str | None = None,
    ) -> None:
        if int(letters) < 1 or int(people) < 1:
            raise InputError(f"letters and people must be at least 1, got letters={letters}, people={people}")
        self.letters = int(letters)
        self.people = int(people)
        super().__init__(start=start, render_mode=render_mode)

    def _progress(self, mode: int) -> tuple[int, int]:
        """Split a mode into (mail progress, coffee progress)."""
        return divmod(mode, 2 * self.people + 1)

    def _mode_count(self) -> int:
        return (2 * self.letters + 1) * (2 * self.people + 1)

    def _enter(self, mode: int, cell: Cell) -> int:
        mail, coffee = self._progress(mode)
        carrying_mail, carrying_coffee = mail % 2 == 1, coffee % 2 == 1
        if cell == MAIL and not carrying_mail and mail < 2 * self.letters:
            mail += 1
        elif cell in COFFEE and not carrying_coffee and coffee < 2 * self.people and mail == 2 * self.letters:
            coffee += 1
        elif cell == OFFICE:
            mail += carrying_mail
            coffee += carrying_coffee
        return mail * (2 * self.people + 1) + coffee

    def _mode_labels(self, mode: int) -> frozenset[str]:
        mail, coffee = self._progress(mode)
        labels = set()
        if mail // 2 < self.letters:
            labels.add("mail_left")
        if coffee // 2 < self.people:
            labels.add("people")
        return frozenset(labels)

    def _mode_info(self, mode: int) -> dict[str, Any]:
        mail, coffee = self._progress(mode)
        return {
            "letters_waiting": self.letters - mail // 2 - mail % 2,
            "carrying_mail": mail % 2 == 1,
            "people_waiting": self.people - coffee // 2,
            "carrying_coffee": coffee % 2 == 1,
        }
