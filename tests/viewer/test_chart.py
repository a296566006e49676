"""The Fig. 11 chart: legend beside the curves, log/linear, "1.2 M" axis labels,
and fine sampling when the core runs flat out."""

import numpy as np
import pytest

from soam_viewer.controller import FLAT_OUT_BATCH, MAX_SPEED
from soam_viewer.panels.stats_panel import SignalsAxis, StatsPanel, format_count

from viewer_helpers import wait_result

pytestmark = pytest.mark.gui


def test_format_count():
    assert [format_count(v) for v in (0, 500, 20_000, 250_000, 1_200_000, 12_000_000,
                                      3e9)] == ["0", "500", "20 k", "250 k", "1.2 M",
                                                "12 M", "3 G"]


def test_legend_is_outside_the_plot_and_log_switch(qtbot):
    p = StatsPanel()
    qtbot.addWidget(p)
    p.resize(540, 260)
    p.show()
    qtbot.waitExposed(p)
    assert p.plot.plotItem.legend is None  # no legend box drawn over the curves
    leg = p.legend.geometry()
    assert not leg.intersects(p.plot.geometry())
    assert leg.bottom() < p.plot.geometry().top()
    p.append([(s, np.array([s // 100, 0, 0, 0, 0, 0, 5, 1])) for s in range(0, 2_000_001,
                                                                          100_000)])
    p.refresh()
    assert not p.plot.plotItem.getAxis("left").logMode
    p.log_box.click()
    assert p.log and p.plot.plotItem.getAxis("left").logMode
    ys = p.curves[1].getData()[1]  # all zero: left out in log mode, not -inf
    assert ys is None or not np.isfinite(ys).any()
    p.log_box.click()
    assert not p.plot.plotItem.getAxis("left").logMode
    # the x axis is labelled 0, 500 k, 1 M ... not 1e+06
    ax = p.plot.plotItem.getAxis("bottom")
    assert isinstance(ax, SignalsAxis)
    qtbot.wait(50)
    lo, hi = p.plot.plotItem.viewRange()[0]
    labels = [t for _, ticks in ax.tickValues(lo, hi, 500) for t in
              ax.tickStrings(ticks, 1.0, 1.0)]
    assert labels and not any("e+" in t for t in labels)
    assert any(t.endswith(" M") for t in labels)
    assert ax.labelUnitPrefix == ""  # no "(x1e+06)" on the axis title


def test_flat_out_chart_samples_every_batch(make_window, qtbot):
    w = make_window("sphere", speed=MAX_SPEED)
    res = wait_result(qtbot, w)
    qtbot.wait(300)
    n = len(w.chart.signals)
    batches = res.report()["signals"] / FLAT_OUT_BATCH
    assert n >= 0.8 * batches, (n, batches)
    gaps = np.diff(w.chart.signals)
    assert gaps.max() <= 2 * FLAT_OUT_BATCH
