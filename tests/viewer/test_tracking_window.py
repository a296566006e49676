"""The minimal tracking window (issue 13): a morph, a frame slider, the banner's χ vs the frame's."""

import numpy as np
import pytest

from soam_core import load_input, preset
from soam_core.tracking import make_morph

pytestmark = pytest.mark.gui


def test_tracking_window_follows_the_slider_and_compares_chi(qtbot):
    from soam_viewer.tracking_window import TrackWindow

    src = make_morph("rigid", load_input("sphere"), frames=3)
    w = TrackWindow(src, preset("default").replace(R=35), seed=2, signals_per_tick=40_000,
                    interval_ms=1)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitUntil(lambda: "all units stable" in w.banner.text(), timeout=60_000)
    assert "frame 1/3" in w.banner.text() and "frame: χ = 2" in w.banner.text()
    assert w.last_topology.euler == 2
    before = w.model.snapshot().positions[:, 0].mean()
    w.slider.setValue(2)
    assert src.index == 2 and "3 / 3" in w.frame_label.text()
    start = w.signals
    qtbot.waitUntil(lambda: w.signals > start + 200_000, timeout=60_000)
    assert "frame 3/3" in w.banner.text()
    # the network follows the sphere, two steps of 17.5 along x away (stable units move
    # slowly, so it lags; a network that did not follow would stay put)
    assert w.model.snapshot().positions[:, 0].mean() - before > 0.25 * 35
    w.close()
