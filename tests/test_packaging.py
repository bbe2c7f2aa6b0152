"""The built wheel carries the grammar, and an installed smc finds it (not the source checkout)."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    # No build isolation: the build backend (hatchling) is already installed,
    # and the test must not need the network.
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", str(ROOT), "--no-deps", "--no-build-isolation", "-q", "-w", str(out)],
        check=True,
        capture_output=True,
    )
    (built,) = out.glob("smc-*.whl")
    return built


@pytest.fixture(scope="module")
def prefix(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The wheel installed under a prefix of its own, as into a fresh environment: bin/, share/man/ and the
    package in site-packages (one pip run for the man pages and for the installed package's grammar)."""
    installed = tmp_path_factory.mktemp("prefix")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "--ignore-installed", "-q", "--prefix",
         str(installed), str(wheel)],  # --ignore-installed: never uninstall the smc running this test
        check=True,
        capture_output=True,
    )
    return installed


def test_wheel_contents(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    # The grammars are the parser: every syntax's must ship.
    assert {"smc/grammars/ltl.lark", "smc/grammars/spot.lark", "smc/grammars/ltlf2dfa.lark"} <= names
    assert {"smc/__init__.py", "smc/logic/parser.py", "smc/cli/main.py"} <= names
    shipped = zipfile.ZipFile(wheel).read("smc/grammars/ltl.lark").decode("utf-8")
    assert shipped == (ROOT / "grammars" / "ltl.lark").read_text(encoding="utf-8")
    (entry_points,) = [n for n in names if n.endswith(".dist-info/entry_points.txt")]
    assert "smc = smc.cli.entry:main" in zipfile.ZipFile(wheel).read(entry_points).decode()


def test_wheel_installs_every_man_page(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    for page in sorted((ROOT / "man").iterdir()):
        section = page.suffix.lstrip(".")
        (member,) = [n for n in names if n.endswith(f".data/data/share/man/man{section}/{page.name}")]
        assert zipfile.ZipFile(wheel).read(member) == page.read_bytes()


def test_man_finds_the_installed_pages(prefix: Path) -> None:
    # `man` searches share/man next to every bin/ on PATH, so an installed
    # environment's pages are found once its bin/ is on PATH.
    if subprocess.run(["sh", "-c", "command -v man"], capture_output=True, check=False).returncode != 0:
        pytest.skip("no man program on this machine")
    env = {**os.environ, "PATH": f"{prefix / 'bin'}:{os.environ.get('PATH', '')}", "MANPATH": ""}
    env.pop("MANPATH")
    found = subprocess.run(["man", "-w", "smc-run"], env=env, capture_output=True, text=True, check=False)
    assert found.returncode == 0, found.stderr
    assert found.stdout.strip() == str(prefix / "share" / "man" / "man1" / "smc-run.1")


def test_installed_package_finds_its_grammar(prefix: Path, tmp_path: Path) -> None:
    # The prefix's site-packages, as pip laid it out for this interpreter.
    target = Path(sysconfig.get_path("purelib", vars={"base": str(prefix), "platbase": str(prefix)}))
    assert (target / "smc" / "__init__.py").is_file()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "t.ltl").write_text((ROOT / "tasks" / "office" / "coffee.ltl").read_text(encoding="utf-8"))
    code = (
        "import importlib.resources as r, smc, smc.logic.parser as p\n"
        "print(smc.__file__)\n"
        "print(r.files('smc').joinpath('grammars/ltl.lark').is_file())\n"
        "print(p.grammar_text() == r.files('smc').joinpath('grammars/ltl.lark').read_text('utf-8'))\n"
        "print(p.parse_formula('F (coffee & X F office) & G !decoration'))\n"
        "print(p.parse_formula('X a', syntax='spot'), '|', p.parse_formula('a -> b -> c', syntax='ltlf2dfa'))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=elsewhere, env=env, capture_output=True, text=True, check=True
    )
    location, packaged, same, formula, peers = result.stdout.splitlines()
    assert Path(location).is_relative_to(target), "imported the checkout, not the installed wheel"
    assert packaged == "True" and same == "True"
    assert formula == "F (coffee & X F office) & G !decoration"
    assert peers == "WX a | (a -> b) -> c"
    check = subprocess.run(
        [sys.executable, "-m", "smc", "check", "t.ltl"], cwd=elsewhere, env=env, capture_output=True, text=True
    )
    assert check.returncode == 0, check.stderr
    assert "class         neither" in check.stdout
    # With no cache directory to write the parser's tables to (a read-only home), smc still parses.
    blocked = {**env, "XDG_CACHE_HOME": str(elsewhere / "t.ltl" / "cache")}  # under a file: cannot be made
    check = subprocess.run(
        [sys.executable, "-m", "smc", "check", "t.ltl"], cwd=elsewhere, env=blocked, capture_output=True, text=True
    )
    assert check.returncode == 0 and check.stderr == "", check.stderr
