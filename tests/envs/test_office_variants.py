"""OfficeLong's letters and coffee drinkers, OfficeSink's absorbing coffee."""

from __future__ import annotations

import numpy as np
import pytest

from smc.envs import OfficeEnv, OfficeLongEnv, OfficeSinkEnv, make_env
from smc.errors import InputError

UP, RIGHT, DOWN, LEFT = 0, 1, 2, 3

# From (7, 5): down onto the mail, then the 9-step decoration-free path to the office.
MAIL_FROM_ABOVE = [DOWN]
MAIL_TO_OFFICE = [UP, UP, LEFT, UP, LEFT, DOWN, LEFT, DOWN, DOWN]
OFFICE_TO_MAIL = [UP, UP, RIGHT, UP, RIGHT, DOWN, RIGHT, DOWN, DOWN]
# From the office to the coffee at (3, 6) and back.
OFFICE_TO_COFFEE = [UP, UP, LEFT]
COFFEE_TO_OFFICE = [RIGHT, DOWN, DOWN]


def _walk(env: OfficeLongEnv, actions: list[int]) -> dict:
    info: dict = {}
    for action in actions:
        info = env.step(action)[4]
    return info


def test_letters_are_delivered_one_round_trip_at_a_time() -> None:
    env = OfficeLongEnv(start=(7, 5))
    _, info = env.reset(seed=0)
    assert info["labels"] == {"mail_left", "people"}
    assert (info["letters_waiting"], info["carrying_mail"]) == (2, False)
    info = _walk(env, MAIL_FROM_ABOVE)
    assert info["labels"] == {"mail", "mail_left", "people"}
    assert (info["letters_waiting"], info["carrying_mail"]) == (1, True)
    info = _walk(env, MAIL_TO_OFFICE)
    assert info["cell"] == (4, 4) and info["labels"] == {"office", "mail_left", "people"}
    assert (info["letters_waiting"], info["carrying_mail"]) == (1, False)
    info = _walk(env, OFFICE_TO_MAIL)
    assert (info["letters_waiting"], info["carrying_mail"]) == (0, True)
    info = _walk(env, MAIL_TO_OFFICE)
    # The step that delivers the last letter already shows no mail left.
    assert info["labels"] == {"office", "people"}
    info = _walk(env, OFFICE_TO_MAIL)
    assert info["labels"] == {"mail", "people"} and not info["carrying_mail"]


# From the office, the mail round for one letter and back.
ONE_LETTER = OFFICE_TO_MAIL + MAIL_TO_OFFICE


def test_coffee_waits_for_the_mail_round() -> None:
    env = OfficeLongEnv(start=(4, 5), letters=1, people=2)
    env.reset(seed=0)
    info = _walk(env, [DOWN, *OFFICE_TO_COFFEE])
    assert info["labels"] == {"coffee", "mail_left", "people"} and not info["carrying_coffee"]


def test_people_are_served_one_cup_at_a_time() -> None:
    env = OfficeLongEnv(start=(4, 5), letters=1, people=2)
    env.reset(seed=0)
    info = _walk(env, [DOWN, *ONE_LETTER])
    assert info["labels"] == {"office", "people"}
    info = _walk(env, OFFICE_TO_COFFEE)
    assert info["labels"] == {"coffee", "people"} and info["carrying_coffee"]
    info = _walk(env, COFFEE_TO_OFFICE)
    assert info["people_waiting"] == 1 and "people" in info["labels"]
    info = _walk(env, OFFICE_TO_COFFEE + COFFEE_TO_OFFICE)
    assert info["labels"] == {"office"} and info["people_waiting"] == 0
    info = _walk(env, OFFICE_TO_COFFEE)
    assert not info["carrying_coffee"], "nobody wants coffee any more"


def test_reset_restores_every_counter() -> None:
    env = OfficeLongEnv(start=(7, 5))
    first, _ = env.reset(seed=0)
    _walk(env, MAIL_FROM_ABOVE + MAIL_TO_OFFICE)
    obs, info = env.reset(seed=0)
    assert obs == first and info["letters_waiting"] == 2 and info["people_waiting"] == 2


def test_counters_are_per_instance() -> None:
    busy, idle = OfficeLongEnv(start=(7, 5)), OfficeLongEnv(start=(7, 5))
    busy.reset(seed=0)
    idle.reset(seed=0)
    _walk(busy, MAIL_FROM_ABOVE + MAIL_TO_OFFICE)
    assert _walk(idle, [UP])["letters_waiting"] == 2


def test_observation_encodes_cell_and_counters() -> None:
    env = OfficeLongEnv(letters=3, people=1)
    assert env.observation_space.n == 108 * 7 * 3
    obs = env.state_of((5, 2), mode=4)
    assert obs == 108 * 4 + 2 * 12 + 5 and env.cell_of(obs) == (5, 2) and env.mode_of(obs) == 4


def test_text_render_shows_the_counters() -> None:
    env = make_env("office-long", render_mode="ansi")
    env.reset(seed=0)
    assert "letters_waiting=2 carrying_mail=False people_waiting=2 carrying_coffee=False" in env.render()


@pytest.mark.parametrize("arguments", [{"letters": 0}, {"people": 0}])
def test_at_least_one_letter_and_one_person(arguments: dict) -> None:
    with pytest.raises(InputError, match="at least 1"):
        OfficeLongEnv(**arguments)


def test_entering_the_sink_coffee_ends_the_episode() -> None:
    env = OfficeSinkEnv(start=(7, 2))
    env.reset(seed=0)
    _, reward, terminated, truncated, info = env.step(RIGHT)
    assert (reward, terminated, truncated, info["labels"], info["cell"]) == (0.0, True, False, {"coffee"}, (8, 2))
    for action in (UP, RIGHT, DOWN, LEFT):  # the model's dynamics there: the agent stays
        assert env.step(action)[4]["cell"] == (8, 2)
    model = env.model()
    assert np.flatnonzero(model.terminal).tolist() == [env.state_of((8, 2))]


def test_the_other_coffee_cells_do_not_end_the_episode() -> None:
    env = OfficeSinkEnv(start=(4, 6))
    env.reset(seed=0)
    assert env.step(LEFT)[2:4] == (False, False)
    assert not OfficeEnv(start=(7, 2)).model().terminal.any()


def test_the_other_coffee_can_be_the_sink() -> None:
    env = OfficeSinkEnv(sink=(3, 6), start=(4, 6))
    env.reset(seed=0)
    env.step(LEFT)
    assert env.step(RIGHT)[4]["cell"] == (3, 6)
    assert OfficeSinkEnv(start=(7, 2)).model().transitions[env.state_of((3, 6)), RIGHT, env.state_of((4, 6))] == 1.0


def test_the_sink_must_be_a_coffee_cell() -> None:
    with pytest.raises(InputError, match="coffee cell"):
        OfficeSinkEnv(sink=(0, 0))
