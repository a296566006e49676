"""The window runs the bundled sample, stays responsive, and reports the topology."""

import time

import numpy as np
import pytest
from qtpy import QtCore, QtTest

import soam_core as sc
from soam_viewer import _assets
from soam_viewer.controller import MAX_SPEED

from viewer_helpers import frame_of, wait_result

pytestmark = pytest.mark.gui


def test_opens_on_bundled_sample_and_converges(make_window, qtbot):
    w = make_window(None, speed=MAX_SPEED)
    assert w.controller.spec == str(_assets.asset_path(_assets.DEFAULT_SAMPLE))
    assert w.controller.source.name == "torus.ply"
    res = wait_result(qtbot, w)
    assert res.converged
    qtbot.waitUntil(lambda: w.summary_fields["euler"].text() == "0", timeout=5000)
    assert w.summary_fields["orientable"].text() == "yes"
    assert w.summary_fields["genus"].text() == "1"
    assert w.summary_fields["homeomorphic"].text() == "yes"
    assert w.banner.isVisible()
    assert "homeomorphic to the input" in w.banner.text()
    assert "χ = 0" in w.banner.text()
    assert w.scene.frames_drawn > 0
    assert len(w.chart.signals) > 1
    assert "χ 0" in w.status_fields["topology"].text()


def test_built_in_sphere_summary_chi_2(make_window, qtbot):
    w = make_window("sphere", speed=MAX_SPEED)
    res = wait_result(qtbot, w)
    assert res.converged
    qtbot.waitUntil(lambda: w.summary_fields["euler"].text() == "2", timeout=5000)
    assert w.summary_fields["genus"].text() == "0"


def test_curve_input_runs_with_dimension_1(make_window, qtbot):
    w = make_window(str(_assets.asset_path("trefoil.xyz")), dim=1, speed=MAX_SPEED)
    assert w.controller.params.dim == 1
    assert w.dim_box.currentData() == 1
    res = wait_result(qtbot, w)
    assert res.converged and res.topology.euler == 0


def test_play_pause_step_reset(make_window, qtbot):
    w = make_window(None, speed=200, autoplay=False)
    qtbot.wait(200)
    assert not w.controller.playing
    assert frame_of(w) is None  # nothing runs while paused
    # Step: exactly one batch of `speed` signals, then paused
    w.actions_["step"].trigger()
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=10000)
    s1 = frame_of(w).snapshot.signals
    w.actions_["step"].trigger()
    qtbot.waitUntil(lambda: frame_of(w).snapshot.signals > s1, timeout=10000)
    assert frame_of(w).snapshot.signals == s1 + 200
    assert not w.controller.playing
    # Space plays (the shortcut is a window action, also with focus in the 3D view)
    w.activateWindow()
    qtbot.waitUntil(w.isActiveWindow, timeout=5000)
    w.scene.plotter.setFocus()
    QtTest.QTest.keyClick(w.scene.plotter, QtCore.Qt.Key_Space)
    qtbot.waitUntil(lambda: w.controller.playing, timeout=3000)
    qtbot.waitUntil(lambda: frame_of(w).snapshot.signals > s1 + 2000, timeout=20000)
    QtTest.QTest.keyClick(w.scene.plotter, QtCore.Qt.Key_Space)
    qtbot.waitUntil(lambda: not w.controller.playing, timeout=3000)
    # Reset: same input, a new network
    run_before = w.controller.worker.run_id
    w.actions_["reset"].trigger()
    assert w.controller.worker.run_id == run_before + 1
    assert w.controller.source.name == "torus.ply"
    assert frame_of(w) is None and len(w.chart.signals) == 0


def test_gui_stays_responsive_while_running_flat_out(make_window, qtbot):
    """Clicks answer within 100 ms while the core runs as fast as it can."""
    w = make_window("sphere", speed=MAX_SPEED,
                    params=sc.preset("default").replace(R=8.0))
    qtbot.waitUntil(lambda: frame_of(w) is not None and frame_of(w).snapshot.n_units > 300,
                    timeout=30000)
    lat = []
    box = w.layer_boxes["edges"]
    s0 = frame_of(w).snapshot.signals
    for _ in range(8):
        t0 = time.perf_counter()
        qtbot.mouseClick(box, QtCore.Qt.LeftButton)
        # the click is handled synchronously once the event loop gets to it:
        # measure the time until a zero-delay timer fires after the toggle
        fired = []
        QtCore.QTimer.singleShot(0, lambda: fired.append(time.perf_counter()))
        qtbot.waitUntil(lambda: bool(fired), timeout=2000)
        lat.append(fired[0] - t0)
        qtbot.wait(30)
    # the core ran flat out all along (R = 8 is far from converging)
    assert w.controller.playing and w.controller.result is None
    assert frame_of(w).snapshot.signals > s0
    assert np.median(lat) < 0.1, lat
    assert box.isChecked() == w.settings.show_edges


def test_inspector_shows_clicked_unit_and_link(make_window, qtbot):
    w = make_window(None, speed=MAX_SPEED)
    wait_result(qtbot, w)
    qtbot.waitUntil(lambda: w.scene.frame is not None and w.scene.frame.result is not None,
                    timeout=5000)
    snap = w.scene.frame.snapshot
    # the unit nearest the camera, so nothing hides it
    cam = np.array(w.scene.plotter.camera.position)
    X = w.scene._meshes["units"].points
    i = int(np.argmin(np.linalg.norm(X - cam, axis=1)))
    x, y = w.scene.unit_display_xy(i)
    with qtbot.waitSignal(w.scene.unit_picked, timeout=3000) as sig:
        qtbot.mouseClick(w.scene.plotter, QtCore.Qt.LeftButton, pos=QtCore.QPoint(x, y))
    picked = sig.args[0]
    assert picked >= 0
    assert np.linalg.norm(X[picked] - X[i]) < 15  # that unit or a touching one
    f = w.inspector.fields
    assert sc.UnitState(int(snap.states[picked])).name in f["state"].text()
    assert f["degree"].text() == str(len(snap.neighbours(picked)))
    assert "sphere" in f["link"].text()  # converged torus: every link is a cycle
    assert f["firing"].text() != "–" and f["threshold"].text() != "–"
    assert f["last_win"].text().replace(",", "").isdigit()
    assert w.scene._meshes["link"].n_lines >= 3  # its link cycle is highlighted


def test_projection_for_inputs_in_r4(make_window, qtbot):
    w = make_window(str(_assets.asset_path("klein4d.npy")), speed=MAX_SPEED)
    modes = [w.projection_box.itemText(i) for i in range(w.projection_box.count())]
    assert "pca" in modes and "coords 0,1,3" in modes
    assert w.projection_box.isEnabled()
    qtbot.waitUntil(lambda: w.scene.frame is not None, timeout=20000)
    i = modes.index("coords 1,2,3")
    w.projection_box.setCurrentIndex(i)
    w.projection_box.activated.emit(i)
    assert w.scene.projection.mode == "coords 1,2,3"
    f = w.scene.frame
    P = w.scene._meshes["units"].points
    np.testing.assert_allclose(P, f.snapshot.positions[:, 1:4], rtol=1e-5, atol=1e-3)
    assert "coords 1,2,3" in w.scene._caption.GetText(0)
