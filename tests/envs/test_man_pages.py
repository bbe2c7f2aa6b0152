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
