"""Task files: one formula, comments, metadata headers, and the errors for everything else."""

from __future__ import annotations

import random
import re
import time
from pathlib import Path

import pytest

from smc.errors import InputError, ParseError
from smc.logic.parser import parse_formula
from smc.logic.taskfile import Task, decode_task, parse_name_list, parse_task, read_task

ROOT = Path(__file__).resolve().parents[2]
TASK_FILES = sorted((ROOT / "tasks").glob("**/*.ltl"))


def test_headers() -> None:
    task = parse_task(
        "# name: deliver coffee\n"
        "# env: office\n"
        "# constraints: decoration, \"room A\"\n"
        "# Author: someone\n"
        "#   free text, not a header\n"
        "\n"
        'F (coffee & X F office) & G !decoration & G !"room A"\n',
        "coffee.ltl",
    )
    assert task.name == "deliver coffee"
    assert task.env == "office"
    assert task.constraints == ("decoration", "room A")
    assert task.metadata == {"name": "deliver coffee", "env": "office", "constraints": 'decoration, "room A"', "author": "someone"}
    assert task.path == "coffee.ltl"
    assert task.formula is parse_formula('F (coffee & X F office) & G !decoration & G !"room A"')


def test_no_headers() -> None:
    task = parse_task("F a")
    assert (task.name, task.env, task.constraints, task.metadata, task.path) == (None, None, (), {}, "<string>")
    assert task.text == "F a"


def test_headers_after_the_formula_are_comments() -> None:
    task = parse_task("F a\n# name: too late\n")
    assert task.name is None and task.metadata == {}


def test_multi_line_formula_with_comments() -> None:
    text = (
        "# name: patrol\n"
        "F (a & X F (b   # first a, then b\n"
        "  & X F (c & X F d)))   # then c and d\n"
        "  & G !decoration       # never break one\n"
        "# the end\n"
    )
    assert parse_task(text).formula is parse_formula("F (a & X F (b & X F (c & X F d))) & G !decoration")


def test_windows_line_endings() -> None:
    task = parse_task("# name: w\r\n# env: office\r\nF a\r\n  & G b\r\n")
    assert task.name == "w" and task.env == "office"
    assert task.formula is parse_formula("F a & G b")


def test_task_equality_ignores_raw_metadata() -> None:
    one = parse_task("# name: t\nF a")
    assert one == Task(formula=one.formula, text=one.text, name="t", metadata={"other": "values"})
    assert hash(one.formula) == hash(parse_formula("F a"))


@pytest.mark.parametrize(
    ("text", "message", "line", "column"),
    [
        ("", "empty task file", 1, 1),
        ("   \n\n", "empty task file", 1, 1),
        ("# name: x\n# only comments\n", "comment-only task file", 1, 1),
        ("F a\nG b\n", "after a complete formula", 2, 1),
        ("F a  # one\nF b  # two\n", "after a complete formula", 2, 1),
        ("# name: x\nF (a &\n  b\n", "missing ')'", 3, 4),
        ("a U\n# trailing comment\n", "unexpected end of formula", 1, 4),
    ],
)
def test_malformed_task_text(text: str, message: str, line: int, column: int) -> None:
    with pytest.raises(ParseError, match=re.escape(message)) as caught:
        parse_task(text, "t.ltl")
    error = caught.value
    assert (error.file, error.line, error.column) == ("t.ltl", line, column)
    assert error.exit_status == 2
    assert error.context().splitlines()[-1].strip() == "^"  # a caret, even for an empty file


@pytest.mark.parametrize(
    ("header", "message"),
    [
        ("# constraints: office", "not a proposition of the task"),
        ("# constraints: coffee, coffee", "repeats a name"),
        ("# constraints: Coffee", "invalid constraint"),
        ("# constraints: a b", "invalid constraint"),
        ("# constraints: coffee,", "invalid constraint"),
    ],
)
def test_bad_constraints(header: str, message: str) -> None:
    with pytest.raises(InputError, match=message) as caught:
        parse_task(f"# name: x\n{header}\nF coffee & G !decoration\n", "t.ltl")
    assert caught.value.line == 2 and caught.value.file == "t.ltl"


def test_empty_constraints_header() -> None:
    assert parse_task("# constraints:\nF a").constraints == ()


def test_parse_name_list() -> None:
    assert parse_name_list('a, "room A", _b', what="constraint") == ("a", "room A", "_b")
    assert parse_name_list(r'"say \"hi\""', what="constraint") == ('say "hi"',)
    assert parse_name_list("  ", what="constraint") == ()


def test_read_task(tmp_path: Path) -> None:
    path = tmp_path / "t.ltl"
    path.write_text("# name: é\nF \"café\"\n", encoding="utf-8")
    task = read_task(path)
    assert task.path == str(path) and task.name == "é"
    assert task.text == path.read_text(encoding="utf-8")


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file") as caught:
        read_task(tmp_path / "nope.ltl")
    assert caught.value.file == str(tmp_path / "nope.ltl")


def test_directory(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="directory"):
        read_task(tmp_path)


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "latin1.ltl"
    path.write_bytes("# name: x\nF caf\u00e9 & G \"\u00e9t\u00e9\"\n".encode("latin-1"))
    with pytest.raises(InputError, match="not UTF-8") as caught:
        read_task(path)
    error = caught.value
    assert (error.line, error.column) == (2, 6)  # the first bad byte: the é of café
    context = error.context().splitlines()
    assert context[0].startswith("  F caf") and context[1] == "       ^"


def test_column_counts_characters_not_bytes() -> None:
    data = "F \"\u00e9\u00e9\" & ".encode() + b"\xff"
    with pytest.raises(InputError) as caught:
        decode_task(data, "x.ltl")
    assert caught.value.column == len('F "éé" & ') + 1


def test_binary_file(tmp_path: Path) -> None:
    path = tmp_path / "random.ltl"
    data = bytearray(random.Random(1).randbytes(4096))
    data[10:12] = b"\x00\x00"
    path.write_bytes(bytes(data))
    with pytest.raises(InputError, match="binary file") as caught:
        read_task(path)
    error = caught.value
    assert error.file == str(path) and error.line >= 1 and error.column >= 1
    context = error.context()
    assert context.endswith("^")
    assert all(ch.isprintable() or ch in "\n\t" for ch in context)  # no raw control bytes


def test_utf8_text_with_nul(tmp_path: Path) -> None:
    path = tmp_path / "nul.ltl"
    path.write_bytes(b"# name: x\nF a &\x00 b\n")
    with pytest.raises(InputError, match="NUL") as caught:
        read_task(path)
    assert (caught.value.line, caught.value.column) == (2, 6)
    assert caught.value.context() == "  F a &\ufffd b\n       ^"


def test_decode_task_accepts_text() -> None:
    assert decode_task("F é".encode()) == "F é"


@pytest.mark.parametrize("path", TASK_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_tasks(path: Path) -> None:
    task = read_task(path)
    assert task.name, f"{path} has no '# name:' header"
    assert task.env, f"{path} has no '# env:' header"
    assert parse_formula(str(task.formula)) is task.formula


def test_every_paper_task_is_shipped() -> None:
    assert len(TASK_FILES) >= 15  # office 4 + office-long + office-sink 2 + moving targets 4 + safety gym 6
    assert {p.parent.name for p in TASK_FILES} >= {"office", "office-long", "office-sink", "moving-targets", "safety-gym"}


@pytest.mark.parametrize("key", ["syntax", "constraints", "env", "name", "Syntax"])
def test_a_repeated_header_is_refused_where_it_repeats(key: str) -> None:
    value = {"syntax": "spot", "constraints": "a", "env": "office"}.get(key.lower(), "x")
    text = f"# {key.lower()}: {value}\n# note: kept\n  #  {key}: {value}\nX a\n"
    with pytest.raises(InputError, match=f"a second '# {key.lower()}:' header \\(the first is on line 1\\)") as caught:
        parse_task(text, "t.ltl")
    assert (caught.value.file, caught.value.line, caught.value.column) == ("t.ltl", 3, 6)
    assert caught.value.context().splitlines()[-1] == "       ^"


def test_other_headers_may_repeat() -> None:
    assert parse_task("# note: one\n# note: two\nF a").metadata["note"] == "two"


def test_a_header_with_a_long_run_of_spaces_is_read_in_linear_time() -> None:
    # A lazy value followed by optional spaces retried every run inside it: 5 s for 20,000 spaces.
    started = time.perf_counter()
    assert parse_task("# name: a" + " " * 100_000 + "b  \nF a").name == "a" + " " * 100_000 + "b"
    assert time.perf_counter() - started < 2.0


def test_the_steps_header_is_a_step_cap() -> None:
    from smc.logic.taskfile import parse_task

    assert parse_task("# steps: 200\nF a\n").steps == 200 and parse_task("F a\n").steps is None
    for bad in ("0", "-3", "2.5", "many", "1000001"):
        with pytest.raises(InputError, match="'# steps:' must be a whole number of steps from 1 to 1,000,000"):
            parse_task(f"# steps: {bad}\nF a\n")
