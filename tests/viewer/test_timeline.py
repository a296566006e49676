"""The timeline: bounded keyframes, scrubbing while paused, the chart's cursor
and click, replay, and a movie of the keyframes without re-running."""

import imageio_ffmpeg
import numpy as np
import pytest
from qtpy import QtCore, QtTest

from soam_viewer.timeline import Keyframes

from viewer_helpers import wait_result


class _Snap:
    def __init__(self, signals, n=10):
        self.signals = signals
        self.positions = np.zeros((n, 3), np.float32)
        self.states = np.zeros(n, np.uint8)
        self.edges = np.zeros((0, 2), np.int32)
        self.triangles = np.zeros((0, 3), np.int32)


class _Frame:
    def __init__(self, signals, n=10):
        self.snapshot = _Snap(signals, n)


def test_keyframes_are_bounded_and_cover_the_whole_run():
    k = Keyframes(recent=50, sparse=40)
    for s in range(0, 1_000_000, 100):
        k.add(_Frame(s))
    sig = k.signals()
    assert len(sig) <= 50 + 40
    assert sig[0] == 0  # the start is never lost
    assert sig[-50:] == list(range(1_000_000 - 5000, 1_000_000, 100))  # the ring
    sparse = [s for s in sig if s < 1_000_000 - 5000]
    assert len(sparse) >= 20
    gaps = np.diff(sparse)
    assert gaps.max() <= 2.5 * 1_000_000 / 40  # an even sample
    assert sig == sorted(sig)
    assert not k.add(_Frame(5))  # older than the last: ignored
    assert k.nearest(123_456) == int(np.argmin(np.abs(np.array(sig) - 123_456)))


def test_keyframes_respect_the_memory_budget():
    budget = 8 * 2 ** 20
    k = Keyframes(recent=300, sparse=200, max_bytes=budget)
    for s in range(3000):
        k.add(_Frame(s, n=20000))  # ~260 kB each: 300 + 200 of them would be 130 MB
    assert k.nbytes() <= budget
    assert len(k) >= 16 + 8
    assert k.signals()[0] == 0 and k.signals()[-1] == 2999


@pytest.mark.gui
def test_scrub_back_while_paused_with_chart_cursor_and_click(make_window, qtbot):
    w = make_window("sphere", speed=200)
    qtbot.waitUntil(lambda: len(w.keyframes) >= 30, timeout=30000)
    assert not w.timeline.slider.isEnabled()  # running: nothing to scrub
    w.controller.pause()
    qtbot.waitUntil(lambda: w.timeline.slider.isEnabled(), timeout=5000)
    live = w.scene.frame
    frames = w.keyframes.frames()
    assert w.timeline.slider.maximum() == len(frames) - 1
    w.timeline.slider.setValue(3)
    assert w.scrubbing and w.keyframe_index == 3
    f = frames[3]
    assert w.scene.frame is f
    assert w.scene._meshes["units"].n_points == f.snapshot.n_units < live.snapshot.n_units
    assert w.summary_fields["signals"].text() == f"{f.snapshot.signals:,}"
    assert w.chart.cursor.isVisible() and w.chart.cursor.value() == f.snapshot.signals
    assert "keyframe 4/" in w.timeline.label.text()
    assert w.status_fields["state"].text() == "● timeline (paused)"
    # the live frames do not overwrite the keyframe shown
    qtbot.wait(300)
    assert w.scene.frame is f
    # a click on the chart jumps to the nearest keyframe
    target = frames[len(frames) // 2].snapshot.signals
    vb = w.chart.plot.plotItem.vb
    yr = vb.viewRange()[1]
    scene_pt = vb.mapViewToScene(QtCore.QPointF(target, (yr[0] + yr[1]) / 2))
    px = w.chart.plot.mapFromScene(scene_pt)
    QtTest.QTest.mouseClick(w.chart.plot.viewport(), QtCore.Qt.LeftButton, pos=px)
    qtbot.waitUntil(lambda: w.keyframe_index != 3, timeout=3000)
    shown = w.scene.frame.snapshot.signals
    spacing = np.diff(w.keyframes.signals()).max()
    assert abs(shown - target) <= spacing
    assert w.timeline.slider.value() == w.keyframe_index
    assert w.chart.cursor.value() == shown
    # Play: back to live, and the run goes on
    w.actions_["play"].trigger()
    qtbot.waitUntil(lambda: w.scene.frame is not None and
                    w.scene.frame.snapshot.signals > live.snapshot.signals, timeout=10000)
    assert not w.scrubbing and not w.chart.cursor.isVisible()


@pytest.mark.gui
def test_replay_and_timeline_movie_without_rerunning(make_window, qtbot, tmp_path):
    w = make_window("sphere", speed=2000)
    res = wait_result(qtbot, w)
    qtbot.waitUntil(lambda: w.keyframes.signals()[-1] == res.snapshot.signals, timeout=5000)
    n = len(w.keyframes)
    assert n >= 10
    signals_fed = w.controller.worker.signals_fed
    # replay from the start
    w.timeline.fps_box.setCurrentIndex(w.timeline.fps_box.findData(60))
    w.timeline.replay_button.click()
    assert w.keyframe_index == 0
    qtbot.waitUntil(lambda: w.keyframe_index is not None and w.keyframe_index >= 5,
                    timeout=5000)
    qtbot.waitUntil(lambda: not w.timeline.replay_button.isChecked(), timeout=20000)
    assert w.keyframe_index == n - 1
    # a movie of the keyframes, at a chosen speed
    path = tmp_path / "timeline.mp4"
    assert w.export_timeline_movie(path, fps=12) == path
    nframes, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert nframes == n
    assert secs == pytest.approx(n / 12, abs=0.15)
    assert w.controller.worker.signals_fed == signals_fed  # nothing was re-run
    assert w.keyframe_index == n - 1  # the view shown before is back
    w.timeline.live_button.click()
    assert not w.scrubbing


@pytest.mark.gui
def test_step_while_scrubbing_goes_live(make_window, qtbot):
    w = make_window("sphere", speed=500)
    qtbot.waitUntil(lambda: len(w.keyframes) >= 5, timeout=30000)
    w.controller.pause()
    qtbot.waitUntil(lambda: w.timeline.slider.isEnabled(), timeout=5000)
    w.timeline.slider.setValue(1)
    assert w.scrubbing
    last = w.keyframes.signals()[-1]
    w.actions_["step"].trigger()
    assert not w.scrubbing
    qtbot.waitUntil(lambda: w.scene.frame.snapshot.signals > last, timeout=10000)


@pytest.mark.gui
def test_flat_out_timeline_gets_keyframes_between_drawn_frames(make_window, qtbot):
    """At speed max a frame is drawn about once a second; the timeline still gets a
    keyframe a few times a second."""
    import soam_core as sc
    from soam_viewer.controller import MAX_SPEED

    from soam_viewer.style import ViewSettings

    # at most one drawn frame a second, as on a loaded machine with software GL
    w = make_window("sphere", speed=MAX_SPEED, params=sc.preset("default").replace(R=8.0),
                    settings=ViewSettings(multi_samples=0, flat_out_fps=1.0))
    qtbot.wait(4000)
    w.controller.pause()
    qtbot.wait(200)
    drawn = w.scene.frames_drawn
    n = len(w.keyframes)
    assert n >= drawn + 3, (n, drawn)
    s = w.keyframes.signals()
    assert s == sorted(s) and len(set(s)) == len(s)
