"""The document layer: the suffix picks the syntax in any case, the schema says what a document is."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from smc.documents import Fields, check_schema, describe_kind, kind_of, read_document, render_document, syntax_of
from smc.errors import FormatError

SUFFIXES = {".ltl": "ltl", ".txt": "rm-txt", ".json": "json", ".yaml": "yaml", ".yml": "yaml", ".png": "png"}


@given(st.sampled_from(sorted(SUFFIXES)), st.lists(st.booleans(), min_size=5, max_size=5), st.text("abc.", max_size=8))
def test_the_suffix_is_read_in_any_case(suffix: str, upper: list[bool], stem: str) -> None:
    mixed = "".join(c.upper() if up else c for c, up in zip(suffix, upper + [False] * 5))
    assert syntax_of(f"dir/{stem}x{mixed}") == SUFFIXES[suffix]


def test_unknown_suffixes_say_so() -> None:
    assert syntax_of("task") is None and syntax_of("task.lt") is None


# Printable text: PyYAML writes NEL and the Unicode line separators raw, and
# reads them back as spaces (a known limit of the YAML writer, not of smc's names).
TEXT = st.text(st.characters(whitelist_categories=("L", "N", "P", "S", "Zs")), max_size=5)


@given(st.dictionaries(TEXT.filter(bool), st.integers() | TEXT, max_size=4))
def test_json_and_yaml_documents_read_back(tmp_path_factory: pytest.TempPathFactory, document: dict) -> None:
    directory = tmp_path_factory.mktemp("docs")
    for name, fmt in (("d.json", "json"), ("d.YAML", "yaml")):
        path = directory / name
        path.write_text(render_document(document, fmt), encoding="utf-8")  # type: ignore[arg-type]
        assert read_document(path) == document


def test_syntax_errors_are_located(tmp_path: Path) -> None:
    bad = tmp_path / "m.Yml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(FormatError, match="invalid YAML") as raised:
        read_document(bad)
    assert raised.value.line is not None
    (tmp_path / "m.json").write_text("{\n  oops\n}")
    with pytest.raises(FormatError, match="invalid JSON") as raised:
        read_document(tmp_path / "m.json")
    assert raised.value.line == 2


def test_a_document_of_another_kind_is_named_for_what_it_is() -> None:
    report = {"schema": "smc.run/1"}
    assert kind_of(report) == "smc.run" and describe_kind(report) == "a run report (smc.run/1)"
    with pytest.raises(FormatError, match=r"expected smc.dfa/1, got 'smc.run/1'; this is a run report \(smc.run/1\)"):
        check_schema(Fields(report, "r.json"), "smc.dfa", 1)
    with pytest.raises(FormatError, match="newer than this smc"):
        check_schema(Fields({"schema": "smc.dfa/9"}, "d.json"), "smc.dfa", 1)


def test_fields_name_the_field_at_fault() -> None:
    fields = Fields(json.loads('{"a": {"b": [1, true]}, "n": 3}'), "f.json")
    assert fields.get("n", float) == 3.0
    with pytest.raises(FormatError, match="a.b: expected a number, got list"):
        fields.sub("a").get("b", float)
    with pytest.raises(FormatError, match="missing"):
        fields.get("z", int)
    assert fields.get("z", int, optional=True) is None
