"""The study's and the search's figures, checked through their artists (not pixels).

The study's figure functions take a :class:`~isd.study.pipeline.StudyResult`; a small
hand-made one stands in for a run (each figure reads only its own fields), so every case
(an optimum on the grid's edge, a paper design between two limits) is set, not hoped for.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from isd.search.report import pareto_figure  # noqa: E402
from isd.study import report  # noqa: E402
from isd.study.config import StudyConfig  # noqa: E402
from isd.study.pipeline import StudyResult  # noqa: E402

KEYS = ("passive", "paper_isd", "mechatronic", "optimized")


def _result(b0_grid=np.linspace(0.0, 120.0, 13)) -> StudyResult:
    freq = np.logspace(-1, 2, 20)
    k1 = np.linspace(5e3, 25e3, 9)
    # best b0 per k1 row at 30 + 15·row kg: rows 6.. ask for more than 120 kg (the edge)
    want = 30.0 + 15.0 * np.arange(len(k1))
    head = 1.0 + (b0_grid[None, :] - want[:, None]) ** 2 / 1e4
    sweep = {"freq": freq} | {f"{p}{k}.{part}": np.ones_like(freq)
                              for p in ("", "road.") for k in KEYS for part in ("head", "viscera")}
    return StudyResult(
        config=StudyConfig(road_class="d", speed_kmh=72.0), road=None,
        metrics={"passive": {"rms": {"seat": 1.0}, "sws": 0.010},
                 "paper_isd": {"rms": {"seat": 0.9}, "sws": 0.0113}},
        paper_design={}, optimized=None, paper_objective=None,
        tradeoff=[{"alpha": a, "reduction": r, "feasible": f}
                  for a, r, f in ((0.6, 0.0, False), (1.0, 0.08, True), (1.25, 0.12, True))],
        psd={"freq": freq} | {k: np.ones((len(freq), 2)) for k in KEYS},
        sweep=sweep,
        sensitivity={"k1": k1, "b0": b0_grid, "head_rms": head, "paper": np.array([15e3, 87.93])},
        checks={})


@pytest.fixture
def result():
    yield _result()
    plt.close("all")


def _line(ax, label_start: str):
    (line,) = [ln for ln in ax.lines if ln.get_label().startswith(label_start)]
    return line


def test_the_papers_design_is_one_point_of_the_tradeoff(result):
    fig = report.tradeoff_figure(result)
    (ax,) = fig.axes
    paper = _line(ax, "paper's design")
    x, y = paper.get_xdata(), paper.get_ydata()
    assert len(x) == len(y) == 1 and paper.get_linestyle() == "None"
    assert x[0] == pytest.approx(1.13, rel=1e-12)    # its own SWS, × passive
    assert y[0] == pytest.approx(10.0, rel=1e-12)    # 1 − 0.9/1.0, in %
    assert "1.13 × passive" in paper.get_label()
    # nothing spans the axes at the paper's reduction (the old horizontal line)
    assert all(len(ln.get_xdata()) == 1 or len(set(ln.get_ydata())) > 1 or ln.get_ydata()[0] == 0
               for ln in ax.lines)


def test_best_b0_on_the_grid_edge_is_marked(result):
    s = result.sensitivity
    fig = report.sensitivity_figure(result)
    ax = fig.axes[0]
    inside, edge = _line(ax, "best b0 per k1"), _line(ax, "best b0 on the grid's edge")
    k1 = s["k1"] / 1e3
    want_edge = 30.0 + 15.0 * np.arange(len(k1)) >= 120.0
    assert want_edge.any() and not want_edge.all()
    np.testing.assert_array_equal(edge.get_ydata(), k1[want_edge])
    np.testing.assert_array_equal(edge.get_xdata(), np.full(want_edge.sum(), 120.0))
    np.testing.assert_array_equal(inside.get_ydata(), k1[~want_edge])
    assert np.all(inside.get_xdata() < 120.0) and np.all(inside.get_xdata() > 0.0)


def test_no_edge_marker_when_every_optimum_is_inside():
    r = _result(b0_grid=np.linspace(0.0, 300.0, 31))
    ax = report.sensitivity_figure(r).axes[0]
    assert not [ln for ln in ax.lines if "edge" in ln.get_label()]
    plt.close("all")


@pytest.mark.parametrize("draw", [report.psd_figure, report.sweep_figure,
                                  report.tradeoff_figure])
def test_titles_name_the_road_class_and_speed(result, draw):
    fig = draw(result)
    titles = [fig.get_suptitle()] + [ax.get_title() for ax in fig.axes]
    assert any("ISO 8608 class D" in t and "72 km/h" in t for t in titles), titles


def test_figures_saves_every_figure_and_describes_the_road(result, monkeypatch):
    saved = {}
    monkeypatch.setattr(report, "_save", lambda fig, blobs, stem: saved.setdefault(stem, fig))
    files = report.figures(result, {})
    assert set(saved) == {"psd", "sweep", "sensitivity", "tradeoff"}
    assert set(files) == {f"{s}.png" for s in saved}
    assert "class D road at 72 km/h" in files["psd.png"] and "72 km/h" in files["sweep.png"]


def test_pareto_ticks_element_counts_as_integers():
    by = {"C 36": [{"elements": n, "reduction": 0.01 * n + 0.001 * i, "feasible": True}
                   for n in (1, 2, 3) for i in range(3)],
          "D 72": [{"elements": 2, "reduction": 0.02, "feasible": True},
                   {"elements": 3, "reduction": 0.5, "feasible": False}]}
    fig = pareto_figure(by)
    (ax,) = fig.axes
    ticks = ax.get_xticks()
    assert list(ticks) == [1, 2, 3]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["1", "2", "3"]
    plt.close(fig)
