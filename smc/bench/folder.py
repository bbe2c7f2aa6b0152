"""The results folder: what a benchmark's own folder holds, checked before any run.

``smc bench -o DIR`` writes into ``DIR`` (it does not replace it as ``smc
train`` replaces a bundle), so the folder must be one a benchmark owns:
absent, empty, or holding nothing but a benchmark's own files
(:data:`OWN_NAMES`) with its ``runs`` folder or its ``summary.json``
among them. A folder that holds a user's ``results.csv`` and nothing of a
benchmark is refused, never written into; a benchmark folder from an
earlier run is resumed.

Every target is checked before the first unit trains, so a bad ``-o`` never
wastes a run: the folder and the folders of the run files must be
writable, and no run file or output may be a directory.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from smc.bench.suites import SUITES
from smc.documents import kind_of, read_document
from smc.errors import InputError, SmcError
from smc.fileio import check_directory_target, check_output_file, check_writable_directory, output_target

__all__ = [
    "OUTPUTS",
    "OWN_NAMES",
    "RUNS",
    "SUMMARY_SCHEMA",
    "check_results_directory",
    "check_run_files",
    "is_results_folder",
    "run_path",
]

#: The folder of the run files.
RUNS = "runs"

#: The files a benchmark writes at its end, besides its figures.
OUTPUTS = ("results.jsonl", "results.csv", "summary.json", "table.md")

#: Every name a benchmark writes into its folder (the figures of every suite included).
OWN_NAMES = frozenset({RUNS, *OUTPUTS, *(f"{name}.{ext}" for name in SUITES for ext in ("png", "svg"))})

#: The schema of ``summary.json``, which marks a finished benchmark's folder.
SUMMARY_SCHEMA = "smc.bench-summary/1"


def run_path(out: Path, experiment: str, method_name: str, seed: int) -> Path:
    """Where one (experiment, method, seed) run is stored."""
    return out / RUNS / experiment / method_name / f"seed-{seed}.json"


def _leftover(name: str) -> bool:
    """Whether ``name`` is a temporary file an atomic write of one of the own files left (killed mid-write)."""
    return name.startswith(".") and name.endswith(".tmp") and any(name.startswith(f".{own}.") for own in OWN_NAMES)


def _is_summary(path: Path) -> bool:
    try:
        return kind_of(read_document(path, regular=True)) == SUMMARY_SCHEMA.split("/")[0]
    except SmcError:
        return False


def is_results_folder(path: Path) -> bool:
    """Whether ``path`` is a benchmark's folder: empty, or only its own files, its runs or its summary among them.

    Raises:
        InputError: the folder cannot be listed.
    """
    try:
        names = [entry.name for entry in os.scandir(path)]
    except OSError as error:
        raise InputError(f"cannot read {path}: {error.strerror}") from None
    if not names:
        return True
    if not all(name in OWN_NAMES or _leftover(name) for name in names):
        return False
    return RUNS in names or _is_summary(path / "summary.json")


def check_results_directory(out: str | Path) -> Path:
    """Refuse a results folder a benchmark could not or must not write, before any run; return its target.

    Refused: a missing or unwritable parent, a file, a folder that is not a
    benchmark's (:func:`is_results_folder`), a folder nothing can be
    written in, and an output that is a directory or read-only.

    Raises:
        InputError: naming the path and the reason.
    """
    target = output_target(out)
    if target.exists() and not target.is_dir():
        raise InputError(f"cannot write {out}: it is not a directory")
    if target.is_dir():  # first: an unwritable folder says so, whatever it holds
        check_writable_directory(target, out)
    target = check_directory_target(
        out, replaceable=is_results_folder,
        what="benchmark's folder (it holds files smc bench did not write; use a new or empty folder)",
    )
    for name in OUTPUTS:
        if os.path.lexists(target / name):
            check_output_file(target / name)
    return target


def check_run_files(paths: Iterable[Path]) -> None:
    """Refuse, before any run, a run file that could not be written: a directory, or a file or read-only folder on its way.

    The folders of ``paths`` need not exist yet (they are made as runs
    finish); the nearest one that does must be a writable directory.

    Raises:
        InputError: naming the run file and what is in its way.
    """
    folders: set[Path] = set()
    for path in paths:
        if os.path.lexists(path):
            check_output_file(path)
        folders.add(path.parent)
    checked: set[Path] = set()
    for folder in sorted(folders):
        existing = folder
        while not existing.is_dir():
            if os.path.lexists(existing):
                raise InputError(f"cannot write runs into {folder}: {existing} is not a directory")
            existing = existing.parent
        if existing not in checked:
            check_writable_directory(existing, folder)
            checked.add(existing)
