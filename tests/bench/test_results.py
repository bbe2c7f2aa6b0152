"""The summary as the thesis' figures read: the band they shade, the area under the early curve, whose method."""

from __future__ import annotations

import statistics
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from smc.baselines import LearningConfig
from smc.bench import BenchConfig, run_bench
from smc.bench.methods import method
from smc.bench.plot import COLOURS, plot_summaries
from smc.bench.results import TARGET, Summary, area_under, summarise
from smc.bench.runner import pending_units, run_unit
from smc.errors import InputError
from tests.bench.reference import zero_shot_ratio


def _runs(values: list[list[float]], steps: tuple[int, ...]) -> list:
    config = BenchConfig("office", ("1",), ("sm",), (0,), LearningConfig(steps=0))
    (template,) = run_unit(pending_units(config, Path("absent"))[0])
    return [replace(template, seed=seed, steps=steps, returns=tuple((v,) for v in curve),
                    success=tuple((0.0,) for _ in curve), optimum=(1.0,))
            for seed, curve in enumerate(values)]


def test_the_band_is_one_standard_deviation_or_a_95_percent_interval() -> None:
    runs = _runs([[0.5], [0.7], [0.9]], (0,))
    spread = statistics.stdev([0.5, 0.7, 0.9])
    (std,) = summarise(runs, "std")
    (interval,) = summarise(runs, "ci95")
    assert std.half_width == pytest.approx([spread])
    assert interval.half_width == pytest.approx([4.303 * spread / np.sqrt(3)])  # Student's t, 2 degrees of freedom
    assert std.to_json()["band"] == "std"
    with pytest.raises(InputError, match="band must be one of ci95, std"):
        summarise(runs, "sem")


def test_the_area_covers_the_first_50k_steps_divided_by_their_span() -> None:
    steps = np.arange(0, 100_001, 10_000)
    ramp = steps / 100_000  # 0 to 1 over 100k steps
    assert area_under(steps, ramp) == pytest.approx(0.25)  # mean of 0 .. 0.5
    assert area_under(steps[:3], ramp[:3]) == pytest.approx(0.1)  # a 20k budget: mean of 0 .. 0.2
    assert area_under(np.array([0, 40_000, 80_000]), np.array([0.0, 0.4, 0.8])) == pytest.approx(0.25)  # interpolated
    assert area_under(np.array([0]), np.array([0.7])) == pytest.approx(0.7)
    (summary,) = summarise(_runs([list(ramp)], tuple(int(s) for s in steps)))
    assert summary.area == pytest.approx(0.25) and summary.to_json()["area_first_50k_steps"] == pytest.approx(0.25)


def test_the_table_says_whose_method_each_is(tmp_path: Path) -> None:
    config = BenchConfig("office", ("1",), ("sm", "planner"), (0,), LearningConfig(steps=0))
    report = run_bench(config, tmp_path, plot=False, band="std")
    table = (tmp_path / "table.md").read_text()
    assert "| 1 | SM | thesis |" in table and "| 1 | Planner | smc |" in table
    rows = [line for line in table.splitlines() if line.startswith("| 1 |")]
    assert len(rows) == 2 and all(row.endswith("| - | - |") for row in rows)  # zero-shot: no learning steps/s
    assert [s.to_json()["origin"] for s in report.summaries] == ["thesis", "smc"]


def test_the_papers_label_blind_skill_machine_fails_figure_9_11_as_published(tmp_path: Path) -> None:
    config = BenchConfig("office-sink", ("1", "2"), ("sm", "sm-paper"), (0,), LearningConfig(steps=0))
    final = {(s.experiment, s.method): s.final for s in run_bench(config, tmp_path, plot=False).summaries}
    assert final["2", "sm-paper"] == 0.0  # it asks for coffee & office, which no cell shows
    # smc plans with the labels the env can show: its final is the zero-shot policy's exact ratio, 0.711
    # (policy evaluation on the same product: tests/baselines/test_ql_sm.py checks the two agree).
    assert final["2", "sm"] == pytest.approx(zero_shot_ratio("office-sink", "2"), abs=1e-9)
    assert final["1", "sm-paper"] == pytest.approx(final["1", "sm"])  # Fig. 9.10's task needs no impossible label


def test_the_figure_draws_each_method_in_its_colour_with_its_band_and_the_target(monkeypatch: pytest.MonkeyPatch) -> None:
    pyplot = pytest.importorskip("matplotlib.pyplot")
    from matplotlib.colors import to_hex

    drawn = []
    close = pyplot.close
    monkeypatch.setattr(pyplot, "close", lambda figure: (drawn.append(figure), close(figure)))
    steps = np.array([0, 100])
    learner = Summary("1", "ql", 3, steps, np.array([0.2, 0.6]), np.array([0.1, 0.1]), None, 0, 10.0, band="std")
    zero_shot = Summary("1", "sm", 3, steps, np.array([0.9, 0.9]), np.zeros(2), None, 0, None, band="std")
    plot_summaries([zero_shot, learner], "office", [])  # drawn, written nowhere
    ((axis,),) = [figure.axes for figure in drawn]
    lines = {line.get_label(): line for line in axis.get_lines()}
    for summary in (zero_shot, learner):
        line = lines[method(summary.method).label]
        assert to_hex(line.get_color()) == COLOURS[summary.method]
        assert list(line.get_ydata()) == list(summary.mean)
    bands = [to_hex(band.get_facecolor()[0], keep_alpha=False) for band in axis.collections]
    assert bands == [COLOURS["sm"], COLOURS["ql"]]  # each band in its method's colour
    assert any(list(line.get_ydata()) == [TARGET, TARGET] for line in axis.get_lines())  # the 95% line
    low, high = axis.get_ylim()
    assert -0.1 < low < 0.0 and 1.0 < high < 1.2  # normalised returns, 0 to 1, with a margin
    assert axis.get_ylabel() == "return / optimal (band: 1 std)"
