"""The env man pages render cleanly."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

MAN = Path(__file__).resolve().parents[2] / "man"


@pytest.mark.skipif(shutil.which("groff") is None, reason="groff is not installed")
@pytest.mark.parametrize("page", ["smc-envs.1", "smc-envs.7"])
def test_groff_reports_nothing(page: str) -> None:
    result = subprocess.run(
        ["groff", "-man", "-Tutf8", "-ww", "-z", str(MAN / page)], capture_output=True, text=True, check=False
    )
    assert result.returncode == 0 and result.stdout == result.stderr == ""


def test_office_long_coffee_rule_is_the_one_the_env_implements() -> None:
    # OfficeLong hands out a cup only once the mail round is over
    # (test_office_variants.test_coffee_waits_for_the_mail_round); the page
    # used to say any coffee visit while someone waits takes one.
    text = (MAN / "smc-envs.7").read_text()
    section = text[text.index(".SS smc/OfficeLong"): text.index(".SS smc/OfficeSink")]
    rule = " ".join(section[section.index("entering a coffee cell"):].split())
    assert rule.startswith("entering a coffee cell with no cup in hand, while someone wants coffee and all the mail is delivered")
