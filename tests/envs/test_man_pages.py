"""The env man pages say what the envs do (tests/test_man_pages.py renders every page)."""

from __future__ import annotations

from pathlib import Path


MAN = Path(__file__).resolve().parents[2] / "man"


def test_office_long_coffee_rule_is_the_one_the_env_implements() -> None:
    # OfficeLong hands out a cup only once the mail round is over
    # (test_office_variants.test_coffee_waits_for_the_mail_round); the page
    # used to say any coffee visit while someone waits takes one.
    text = (MAN / "smc-envs.7").read_text()
    section = text[text.index(".SS smc/OfficeLong"): text.index(".SS smc/OfficeSink")]
    rule = " ".join(section[section.index("entering a coffee cell"):].split())
    assert rule.startswith("entering a coffee cell with no cup in hand, while someone wants coffee and all the mail is delivered")
