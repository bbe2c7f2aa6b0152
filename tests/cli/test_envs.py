"""``smc envs`` through the real command group."""

from __future__ import annotations

import importlib.util
import json

import pytest
from click.testing import CliRunner

from smc.cli.main import cli


def test_json_lists_every_short_name_with_its_facts() -> None:
    result = CliRunner().invoke(cli, ["envs", "--json"])
    assert result.exit_code == 0, result.output
    envs = {env["name"]: env for env in json.loads(result.output)}
    assert list(envs) == ["office", "office-long", "office-sink", "four-rooms", "frozen-lake", "moving-targets", "doorkey",
                          "safety-gym"]
    office = envs["office"]
    assert office["id"] == "smc/Office-v0"
    assert office["propositions"] == ["a", "b", "c", "d", "coffee", "mail", "office", "decoration"]
    assert office["constraints"] == ["decoration"]
    assert office["observation_space"] == "Discrete(108)" and office["action_space"] == "Discrete(4)"
    assert office["max_episode_steps"] == 1000 and office["labeller"] is None
    assert envs["office-long"]["propositions"][-2:] == ["mail_left", "people"]
    assert envs["frozen-lake"]["labeller"] == "smc.envs.frozenlake:frozenlake_labeller"
    assert envs["frozen-lake"]["summary"].startswith("Frozen lake involves crossing")
    moving = envs["moving-targets"]
    assert moving["observation_space"] == "Box(0, 255, (30, 30, 3), uint8)" and moving["max_episode_steps"] == 50
    assert moving["constraints"] == moving["propositions"] == ["beige", "blue", "purple", "square", "circle"]


@pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="the safety-gym env needs pip install 'smc[mujoco]'")
def test_json_describes_the_continuous_env() -> None:
    result = CliRunner().invoke(cli, ["envs", "--json"])
    safety = {env["name"]: env for env in json.loads(result.output)}["safety-gym"]
    assert safety["observation_space"] == "Box(-inf, inf, (60,), float32)"
    assert safety["action_space"] == "Box(-1.0, 1.0, (2,), float32)" and safety["max_episode_steps"] == 500
    assert safety["propositions"] == ["button", "cylinder", "blue"] and safety["constraints"] == ["blue"]


def test_text_form_names_ids_and_propositions() -> None:
    result = CliRunner().invoke(cli, ["envs"])
    assert result.exit_code == 0, result.output
    assert "smc/FourRooms-v0" in result.output
    assert "propositions: top_left top_right bottom_left bottom_right" in result.output
    assert "constraints:  decoration" in result.output


def test_unknown_option_is_a_usage_error() -> None:
    result = CliRunner().invoke(cli, ["envs", "--bogus"])
    assert result.exit_code == 2
