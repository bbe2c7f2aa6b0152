"""Bad input through the command line: exit status 2, FILE:LINE:COL, a caret, never a traceback."""

from __future__ import annotations

import random
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from smc.cli.main import cli
from smc.errors import ParseError

HEADLINE = re.compile(r"smc: error: (?P<file>.+?):(?P<line>\d+):(?P<column>\d+): (?P<message>.+)")


def run(*args: str, input: str | bytes | None = None):
    result = CliRunner().invoke(cli, list(args), input=input)
    # a clean exit is a SystemExit; anything else escaped as an exception (a traceback for users)
    assert result.exception is None or isinstance(result.exception, SystemExit), repr(result.exception)
    return result


def assert_clean_error(stderr: str, file: str, line: int | None = None, column: int | None = None) -> str:
    """Check the error report's shape; return its message."""
    assert "Traceback" not in stderr
    first, *rest = stderr.splitlines()
    match = HEADLINE.fullmatch(first)
    assert match, first
    assert match["file"] == file
    if line is not None:
        assert (int(match["line"]), int(match["column"])) == (line, column), first
    carets = [i for i, text in enumerate(rest) if text.strip() == "^"]
    assert carets, f"no caret line in:\n{stderr}"
    shown, caret = rest[carets[0] - 1], rest[carets[0]]
    assert shown.startswith("  ") and caret.startswith("  ")
    if "\t" not in shown and len(shown) < 200:  # short lines are shown whole: the caret is at the column
        assert len(caret) - 2 == int(match["column"])
    return match["message"]


def check_file(tmp_path: Path, content: str | bytes, name: str = "task.ltl"):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    return run("check", str(path)), str(path)


@pytest.mark.parametrize(
    ("text", "line", "column", "message"),
    [
        ("F (coffee & X F office", 1, 23, "unbalanced parentheses: missing ')'"),
        ("F (coffee & X F office))", 1, 24, "unbalanced parentheses: unexpected ')'"),
        ("# name: t\na U\n", 2, 4, "unexpected end of formula"),
        ("& b", 1, 1, "missing operand before '&'"),
        ("a & b € c", 1, 7, "unexpected character '€'"),
        ("a & U", 1, 5, "'U' is an operator"),
        ("F1", 1, 1, "'F1' is neither an operator nor a proposition"),
        ("F (coffee & X F office) & G !Decoration", 1, 30, "'Decoration' is neither"),
        ("", 1, 1, "empty task file"),
        ("# name: nothing here\n", 1, 1, "comment-only task file"),
        ("F a\nG b\n", 2, 1, "unexpected 'G' after a complete formula"),
        ("!" * 10_000 + "a", 1, None, "formula nested more than 1000 operators deep"),
        ("X " * 10_000 + "a", 1, None, "formula nested more than 1000 operators deep"),
        ("# constraints: nope\nF a\n", 1, None, None),  # no column: the header names a proposition the task lacks
    ],
)
def test_bad_task_file(tmp_path: Path, text: str, line: int, column: int | None, message: str | None) -> None:
    result, path = check_file(tmp_path, text)
    assert result.exit_code == 2 and result.stdout == ""
    if message is None:
        assert result.stderr.startswith(f"smc: error: {path}:{line}: constraint 'nope' is not a proposition")
        assert "Traceback" not in result.stderr
        return
    reported = assert_clean_error(result.stderr, path)
    assert message in reported
    first = result.stderr.splitlines()[0]
    assert f"{path}:{line}:" in first
    if column is not None:
        assert f"{path}:{line}:{column}: " in first


@pytest.mark.parametrize(
    ("text", "column", "hint"),
    [
        ("a U", 4, "an operator is missing its right operand"),
        ("a & U", 5, 'to use a proposition called U, quote it: "U"'),
        ("G Office", 3, 'proposition names start with a lower-case letter; quote any other name ("Office")'),
        ("G F1", 3, "Spot reads F1 as a proposition"),
        ("F a G b", 5, "a task holds one formula"),
    ],
)
def test_hints(text: str, column: int, hint: str) -> None:
    result = run("check", "-e", text)
    assert result.exit_code == 2
    assert_clean_error(result.stderr, "<formula>", 1, column)
    assert result.stderr.splitlines()[-1].startswith(f"  hint: {hint}")


def test_binary_file(tmp_path: Path) -> None:
    data = bytearray(random.Random(7).randbytes(2048))
    data[100:104] = b"\x00\x00\x00\x00"
    result, path = check_file(tmp_path, bytes(data), "binary.ltl")
    assert result.exit_code == 2
    assert "binary file" in assert_clean_error(result.stderr, path)
    assert all(ch.isprintable() or ch in "\n\t" for ch in result.stderr)  # raw bytes never reach the terminal


def test_utf8_file_with_nul(tmp_path: Path) -> None:
    result, path = check_file(tmp_path, b"F a\n& \x00 b\n")
    assert result.exit_code == 2
    assert "NUL" in assert_clean_error(result.stderr, path, 2, 3)


def test_latin1_file(tmp_path: Path) -> None:
    result, path = check_file(tmp_path, "F caf\u00e9\n".encode("latin-1"))
    assert result.exit_code == 2
    assert "not UTF-8" in assert_clean_error(result.stderr, path, 1, 6)


def test_binary_stdin() -> None:
    result = run("check", "-", input=random.Random(3).randbytes(512))
    assert result.exit_code == 2
    assert "binary file" in assert_clean_error(result.stderr, "<stdin>")


def test_missing_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.ltl"
    result = run("check", str(missing))
    assert result.exit_code == 2
    assert result.stderr == f"smc: error: {missing}: no such file\n"


def test_directory_is_refused(tmp_path: Path) -> None:
    result = run("check", str(tmp_path))
    assert result.exit_code == 2 and "Traceback" not in result.stderr and result.stdout == ""


def test_ten_thousand_parentheses_parse(tmp_path: Path) -> None:
    result, _ = check_file(tmp_path, "(" * 10_000 + "F a" + ")" * 10_000)
    assert result.exit_code == 0, result.stderr
    assert result.stdout.splitlines()[0] == "formula       F a"


def test_debug_shows_the_exception() -> None:
    result = CliRunner().invoke(cli, ["--debug", "check", "-e", "a U"])
    assert isinstance(result.exception, ParseError)


MEGABYTE = 1 << 20


def _flat_disjunction() -> str:
    return " | ".join(f"p{i}" for i in range(MEGABYTE // 8))


def _deep_nesting() -> str:
    # alternating operators, so flattening cannot help: nesting depth ~ 170,000
    half = MEGABYTE // 12 + 1
    return "(a & (b | " * half + "c" + "))" * half


def test_one_megabyte_flat_formula(tmp_path: Path) -> None:
    text = _flat_disjunction()
    assert len(text) >= MEGABYTE
    start = time.perf_counter()
    result, _ = check_file(tmp_path, text)
    elapsed = time.perf_counter() - start
    assert result.exit_code == 0, result.stderr[:500]
    assert "class         propositional" in result.stdout
    assert elapsed < 60, f"{elapsed:.1f} s"


def test_one_megabyte_nested_formula(tmp_path: Path) -> None:
    text = _deep_nesting()
    assert len(text) >= MEGABYTE
    start = time.perf_counter()
    result, path = check_file(tmp_path, text)
    elapsed = time.perf_counter() - start
    assert result.exit_code == 2
    assert "nested more than 1000 operators deep" in assert_clean_error(result.stderr, path)
    assert len(result.stderr) < 2000  # the 1 MB line is cut around the caret
    assert elapsed < 60, f"{elapsed:.1f} s"


def _smc_command() -> list[str]:
    script = Path(sys.executable).with_name("smc")
    return [str(script)] if script.exists() else [sys.executable, "-m", "smc"]


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"G F1\n", "'F1' is neither an operator nor a proposition"),
        (b"(" * 3 + b"a", "unbalanced parentheses"),
        (b"!" * 10_000 + b"a", "operators deep"),
        (bytes(random.Random(11).randbytes(1024)) + b"\x00", "binary file"),
    ],
)
def test_real_process_reports_cleanly(tmp_path: Path, content: bytes, message: str) -> None:
    path = tmp_path / "task.ltl"
    path.write_bytes(content)
    result = subprocess.run(
        [*_smc_command(), "check", str(path)],
        capture_output=True,
        text=True,
        errors="replace",
        check=False,
        cwd=tmp_path,
    )
    assert result.returncode == 2 and result.stdout == ""
    assert message in assert_clean_error(result.stderr, str(path))


def test_warnings_are_capped_per_kind_and_in_all(capsys: pytest.CaptureFixture[str]) -> None:
    from smc.cli.common import MAX_WARNINGS_OF_A_KIND, MAX_WARNINGS_SHOWN, warn_all

    # Kind k (alike but for the state number) has 2 ** k warnings: 1, 2, 4, ... 128.
    messages = [f"kind {chr(97 + k)}: state {i}" for k in range(8) for i in range(2**k)]
    warn_all(messages)
    lines = capsys.readouterr().err.splitlines()
    shown = [line.removeprefix("smc: warning: ") for line in lines if "..." not in line]
    expected = [f"kind {chr(97 + k)}: state {i}" for k in range(8) for i in range(min(2**k, MAX_WARNINGS_OF_A_KIND))]
    assert shown == expected[:MAX_WARNINGS_SHOWN]
    counts = [line for line in lines if "..." in line]
    assert len(counts) == 4 and len(lines) == MAX_WARNINGS_SHOWN + 4
    # Every warning is either shown or counted.
    counted = sum(int(re.search(r"and ([\d,]+) more", line)[1].replace(",", "")) for line in counts)  # type: ignore[index]
    assert len(shown) + counted == len(messages)
    assert counts[0] == "smc: warning: ... and 3 more warnings like 'kind d: state 5'"  # kind d has 8
    assert counts[-1] == "smc: warning: ... and 192 more warnings of 2 other kinds"  # kinds g and h


def test_a_few_warnings_are_all_shown(capsys: pytest.CaptureFixture[str]) -> None:
    from smc.cli.common import warn_all

    warn_all(["one 1", "one 2", "two"])
    assert capsys.readouterr().err == "smc: warning: one 1\nsmc: warning: one 2\nsmc: warning: two\n"
