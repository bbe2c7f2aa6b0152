"""Formulas as other tools' users type them (tests/logic/data/ltlf_corpus.tsv), against those tools.

For every collected formula:

* ``--syntax spot`` reads it exactly when Spot's parser does, with Spot's
  meaning (compared through ``spot.from_ltlf``);
* ``--syntax ltlf2dfa`` reads it exactly when ltlf2dfa's parser does, with
  its meaning (and, for small formulas, MONA's automaton);
* smc's own syntax reads it, or refuses it with a located error; and where
  its reading differs from Spot's (with Spot's weak X taken as strong) or
  from ltlf2dfa's, it warns. That Spot's X is weak is documented, not warned
  about: it would be every formula with an X.

``python tests/logic/test_corpus.py`` prints the counts for the closing note.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

if __name__ == "__main__":  # run as a script: import the helpers as the tests do
    sys.path[:0] = [str(Path(__file__).resolve().parents[1])]
    __package__ = "logic"

from smc.errors import ParseError
from smc.logic.formula import Formula, propositions
from smc.logic.parser import Parsed, parse

from .peer_readings import (
    ltlf2dfa_parser,
    ltlf2dfa_reading,
    same_meaning,
    spot_module,
    spot_reading,
    spot_text,
    strong_next,
)

CORPUS = Path(__file__).with_name("data") / "ltlf_corpus.tsv"
#: Above this many propositions, meanings are compared only where the readings are the same formula.
MAX_COMPARED_PROPOSITIONS = 8
#: MONA checks the ltlf2dfa reading of formulas up to this many propositions (bigger ones take seconds).
MAX_MONA_PROPOSITIONS = 4


def _corpus() -> list[tuple[str, str]]:
    rows = []
    for line in CORPUS.read_text(encoding="utf-8").splitlines()[1:]:
        if line.startswith("#") or line == "source\tformula":
            continue
        source, text = line.split("\t", 1)
        rows.append((source, text))
    return rows


ROWS = _corpus()
TEXTS = list(dict.fromkeys(text for _, text in ROWS))


def _reading(text: str, syntax: str) -> Parsed | None:
    try:
        return parse(text, "corpus", syntax=syntax)  # type: ignore[arg-type]
    except ParseError:
        return None


@dataclass(frozen=True)
class Readings:
    """One text, read by smc in each syntax and by the tools themselves."""

    text: str
    smc: Parsed | None
    spot: Parsed | None
    ltlf2dfa: Parsed | None
    spot_tool: object | None  # Spot's own formula object
    ltlf2dfa_tool: Formula | None

    @property
    def comparable(self) -> bool:
        readings = [r.formula for r in (self.smc, self.spot, self.ltlf2dfa) if r is not None]
        return all(len(propositions(f)) <= MAX_COMPARED_PROPOSITIONS for f in readings)

    def differs(self, f: Formula | None, g: Formula | None) -> bool:
        """Whether two readings (where both exist) mean different things."""
        if f is None or g is None or f is g:
            return False
        return not self.comparable or not same_meaning(f, g)

    def tools_differ(self) -> bool:
        """Spot and ltlf2dfa both read the text, with different meanings."""
        if self.spot is None or self.ltlf2dfa is None:
            return False
        return self.differs(self.spot.formula, self.ltlf2dfa.formula)

    def tools_differ_beyond_next(self) -> bool:
        """... and not only because Spot's X is weak."""
        if self.spot is None or self.ltlf2dfa is None:
            return False
        return self.differs(strong_next(self.spot.formula), self.ltlf2dfa.formula)

    def smc_differs(self) -> bool:
        """smc's default reading means something else than a tool's (Spot's X taken as strong)."""
        if self.smc is None:
            return False
        ours = self.smc.formula
        spot = strong_next(self.spot.formula) if self.spot is not None else None
        theirs = self.ltlf2dfa.formula if self.ltlf2dfa is not None else None
        return self.differs(ours, spot) or self.differs(ours, theirs)


def readings(text: str) -> Readings:
    return Readings(text, _reading(text, "smc"), _reading(text, "spot"), _reading(text, "ltlf2dfa"),
                    spot_reading(text), ltlf2dfa_reading(text))


def _need_peers() -> None:
    if spot_module() is None:
        pytest.skip("Spot's Python bindings are not installed (pip install spottl)")
    if ltlf2dfa_parser() is None:
        pytest.skip("ltlf2dfa is not installed (pip install ltlf2dfa)")


def test_the_corpus_is_what_its_header_says() -> None:
    sources = {source.split(":")[0].split(" (")[0] for source, _ in ROWS}
    assert {"whitemech/LTLf2DFA", "whitemech/flloat", "VeriFIT/spot", "whitemech/lydia"} <= sources
    assert any(source.startswith("Spot genltl") for source in sources)
    assert len(TEXTS) >= 250 and all(text.strip() for text in TEXTS)


@pytest.mark.parametrize("text", TEXTS)
def test_collected_formula(text: str) -> None:
    _need_peers()
    spot = spot_module()
    found = readings(text)
    # Each tool's syntax reads the text exactly when the tool does, and means what the tool means.
    assert (found.spot is None) == (found.spot_tool is None), text
    if found.spot_tool is not None:
        # the same tree, once Spot has normalised both (it flattens and sorts & and |)
        assert spot.formula(spot_text(found.spot.formula)) == found.spot_tool, text  # type: ignore[union-attr]
    assert (found.ltlf2dfa is None) == (found.ltlf2dfa_tool is None), text
    if found.ltlf2dfa_tool is not None:
        assert found.ltlf2dfa.formula is found.ltlf2dfa_tool, text  # type: ignore[union-attr]
    # smc's own reading never means something else without a word.
    if found.smc_differs():
        assert found.smc.warnings, text  # type: ignore[union-attr]


@pytest.mark.parametrize(
    "text",
    [t for t in TEXTS if (r := ltlf2dfa_reading(t) if ltlf2dfa_parser() else None) is not None
     and len(propositions(r)) <= MAX_MONA_PROPOSITIONS],
)
def test_ltlf2dfa_meanings_are_monas(text: str) -> None:
    """The n-ary meanings read into ltlf2dfa's trees are what MONA builds (non-empty traces)."""
    from automata.peers import counterexample, mona_automaton_of_text, mona_missing

    if mona_missing():
        pytest.skip(mona_missing())
    from smc.automata import translate

    assert counterexample(translate(parse(text, syntax="ltlf2dfa").formula), mona_automaton_of_text(text)) is None


def summary() -> dict[str, int]:
    """The counts the closing note reports."""
    found = [readings(text) for text in TEXTS]
    return {
        "formulas": len(TEXTS),
        "rows (with their sources)": len(ROWS),
        "smc syntax reads as typed": sum(r.smc is not None for r in found),
        "Spot reads": sum(r.spot_tool is not None for r in found),
        "ltlf2dfa reads": sum(r.ltlf2dfa_tool is not None for r in found),
        "both tools read": sum(r.spot is not None and r.ltlf2dfa is not None for r in found),
        "tools differ in meaning": sum(r.tools_differ() for r in found),
        "... only because Spot's X is weak": sum(r.tools_differ() and not r.tools_differ_beyond_next() for r in found),
        "... otherwise": sum(r.tools_differ_beyond_next() for r in found),
        "smc's reading differs from a tool's": sum(r.smc_differs() for r in found),
        "... and smc warns": sum(r.smc_differs() and bool(r.smc and r.smc.warnings) for r in found),
        "smc warns at all": sum(bool(r.smc and r.smc.warnings) for r in found),
    }


if __name__ == "__main__":
    for key, value in summary().items():
        print(f"{value:5d}  {key}")
