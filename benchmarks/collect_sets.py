"""Rebuild ``benchmarks/ltlf-sets.tsv.xz``: published LTLf benchmark formulas, in smc's syntax.

The formulas come from two public repositories, read from local git
mirrors at fixed commits (the commits below; any clone at them works)::

    .venv/bin/python benchmarks/collect_sets.py LYDIA_REPO SYNTCOMP_REPO

- whitemech/lydia (De Giacomo and Favorito, ICAPS 2021), test data:
  ``lib/test/src/assets/datasets/ltlf_1`` (200 random conjunctions of the
  Syft/Lisa patterns, 10-19 propositions; the LTLf text is the first line of
  each ``mona/NNN.mona``) and ``lisa_examples/lisa`` (8 counter and
  request-grant specifications). Lydia reads ``X`` as the strong next.
- SYNTCOMP/benchmarks, ``tlsf-fin`` (the LTLf synthesis track): the random
  conjunctions of Zhu et al. 2017 (``Random/Syft``, ``Random/Lydia``), the
  two-player games of Tabajara and Vardi 2019 (``Single-Counter``,
  ``Double-Counter``, ``Nim`` with 1 and 2 heaps; larger Nim files run to
  megabytes each), and the pattern families of Xiao et al. 2021
  (``GFand``, ``Uright``). These are TLSF files with Spot's LTLf spelling:
  ``X[!]`` is the strong next and ``X`` the weak one. The formula is the
  conjunction of the ``GUARANTEES`` (none has ``ASSUMPTIONS``); the 26
  parametric files (``GLOBAL`` sections: Chomp, Scutella) would need syfco
  and are left out.

Each line of the output is ``set<TAB>source<TAB>formula``, ``source`` being
``owner/repo@commit:path``.
"""

from __future__ import annotations

import lzma
import re
import subprocess
import sys
from pathlib import Path

LYDIA = ("whitemech/lydia", "f036d6237eb96024f0437aeca633ddc0d39360f6")
SYNTCOMP = ("SYNTCOMP/benchmarks", "717a9823f317d62ec003a16d8ea897ca958ec7c3")
OUTPUT = Path(__file__).resolve().parent / "ltlf-sets.tsv.xz"
NIM_HEAPS = ("nim_01", "nim_02")


def _git(repo: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(repo), *args], capture_output=True, text=True, check=True).stdout


def _files(repo: Path, commit: str, under: str) -> list[str]:
    return sorted(_git(repo, "ls-tree", "-r", "--name-only", commit, under).split())


def _one_line(text: str) -> str:
    return " ".join(text.split())


def lydia_sets(repo: Path) -> list[tuple[str, str, str]]:
    name, commit = LYDIA
    rows = []
    base = "lib/test/src/assets/datasets/"
    for path in _files(repo, commit, base + "ltlf_1/mona"):
        first = _git(repo, "show", f"{commit}:{path}").split("\n", 1)[0]
        rows.append(("lydia/ltlf_1", f"{name}@{commit}:{path}", _one_line(first.lstrip("#"))))
    for path in _files(repo, commit, base + "lisa_examples/lisa"):
        rows.append(("lydia/lisa", f"{name}@{commit}:{path}", _one_line(_git(repo, "show", f"{commit}:{path}"))))
    return rows


_SECTION = re.compile(r"GUARANTEES\s*\{(.*?)\}\s*\}", re.S)


def _from_tlsf(text: str) -> str | None:
    """The guarantees of a plain (non-parametric) TLSF file, in smc's syntax; ``None`` otherwise."""
    if "GLOBAL" in text or "ASSUMPTIONS" in text:
        return None
    match = _SECTION.search(text)
    if match is None:
        return None
    body = re.sub(r"//[^\n]*", "", match.group(1))
    parts = [_one_line(p) for p in body.split(";") if p.strip()]
    formula = " && ".join(f"({p})" for p in parts)
    # Spot's LTLf spelling: X[!] strong, X weak. smc: X strong, WX weak.
    formula = formula.replace("X[!]", "\0")
    formula = re.sub(r"(?<![A-Za-z0-9_])X(?![A-Za-z0-9_\[])", "WX", formula)
    return formula.replace("\0", "X")


def syntcomp_sets(repo: Path) -> list[tuple[str, str, str]]:
    name, commit = SYNTCOMP
    rows = []
    for path in _files(repo, commit, "tlsf-fin"):
        if not path.endswith(".tlsf"):
            continue
        parts = path.split("/")
        if parts[1] == "Two-player-Game" and parts[2] == "Nim" and parts[3] not in NIM_HEAPS:
            continue
        formula = _from_tlsf(_git(repo, "show", f"{commit}:{path}"))
        if formula is None:
            continue
        family = "/".join(parts[1:3] if parts[1] != "Random" else parts[1:4])
        rows.append((f"syntcomp/{family}", f"{name}@{commit}:{path}", formula))
    return rows


def main() -> None:
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    rows = lydia_sets(Path(sys.argv[1])) + syntcomp_sets(Path(sys.argv[2]))
    text = "".join(f"{s}\t{source}\t{formula}\n" for s, source, formula in rows)
    OUTPUT.write_bytes(lzma.compress(text.encode()))
    print(f"{len(rows)} formulas -> {OUTPUT}")


if __name__ == "__main__":
    main()
