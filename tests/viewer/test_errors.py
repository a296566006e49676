"""Errors never kill the app; closing while running leaves nothing behind."""

import gc
import weakref

import numpy as np
import pytest
from qtpy import QtCore, QtWidgets

import soam_core as sc
from soam_viewer.controller import MAX_SPEED

from viewer_helpers import frame_of

pytestmark = pytest.mark.gui


def _error_boxes(w):
    return [b for b in w.findChildren(QtWidgets.QMessageBox) if b.isVisible()]


def test_corrupt_file_shows_error_and_app_keeps_working(make_window, qtbot, tmp_path):
    w = make_window(None, speed=200)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)
    run_id = w.controller.worker.run_id
    bad = tmp_path / "broken.ply"
    bad.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n"
                    b"property float x\nend_header\n\x00\x01garbage")
    w.open_input(str(bad))
    qtbot.waitUntil(lambda: len(w.errors) == 1, timeout=20000)
    assert "broken.ply" in w.errors[0]
    boxes = _error_boxes(w)
    assert len(boxes) == 1 and "broken.ply" in boxes[0].informativeText()
    # the previous run is untouched and still running
    assert w.controller.worker.run_id == run_id and w.controller.playing
    s = frame_of(w).snapshot.signals
    qtbot.waitUntil(lambda: frame_of(w).snapshot.signals > s, timeout=10000)
    boxes[0].accept()
    # other bad inputs: missing file, text that is not numbers
    (tmp_path / "words.xyz").write_text("1 2 3\n4 five 6\n")
    w.open_input(str(tmp_path / "words.xyz"))
    qtbot.waitUntil(lambda: len(w.errors) == 2, timeout=20000)
    assert "words.xyz" in w.errors[1] and "line 2" in w.errors[1]
    w.open_input(str(tmp_path / "nope.obj"))
    qtbot.waitUntil(lambda: len(w.errors) == 3, timeout=20000)
    assert "no such file" in w.errors[2]
    for b in _error_boxes(w):
        b.accept()
    # and a good file still loads and runs
    w.open_input("sphere")
    qtbot.waitUntil(lambda: w.controller.source.name == "sphere", timeout=20000)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)


def test_failed_export_shows_error(make_window, qtbot, tmp_path):
    w = make_window(None, speed=200)
    qtbot.waitUntil(lambda: w.scene.frame is not None, timeout=20000)
    missing = tmp_path / "no_such_dir" / "net.ply"
    guarded = type(w)._on_save_network_triggered
    w._ask_save = lambda *a: str(missing)
    # the action handler is guarded: unguarded, the same call raises
    with pytest.raises(Exception, match="no_such_dir"):
        guarded.__wrapped__(w)
    guarded(w)
    assert w.errors and "no_such_dir" in w.errors[-1]
    assert not missing.parent.exists()
    w._ask_save = lambda *a: str(tmp_path / "x.mp4")
    w.recorder = None
    w._on_screenshot_triggered()  # .mp4 -> .mp4.png written fine
    assert (tmp_path / "x.mp4.png").exists()
    for b in _error_boxes(w):
        b.accept()


class _FailingSource(sc.PointSetSource):
    """Works for a few batches, then raises inside the worker."""

    def __init__(self):
        rng = np.random.default_rng(0)
        v = rng.normal(size=(2000, 3))
        super().__init__(v / np.linalg.norm(v, axis=1, keepdims=True), name="flaky")
        self.calls = 0

    def sample_full(self, n, rng, jitter=0.0, **kw):  # what the runner and the worker draw signals with
        self.calls += 1
        if self.calls > 5:
            raise RuntimeError("sensor unplugged")
        return super().sample_full(n, rng, jitter)


def test_exception_in_worker_shows_dialog_and_stops_cleanly(make_window, qtbot):
    w = make_window(None, speed=200)
    w.controller.set_source(_FailingSource(), autoplay=True)
    qtbot.waitUntil(lambda: bool(w.errors), timeout=20000)
    assert "sensor unplugged" in w.errors[-1]
    worker = w.controller.worker
    assert worker.wait(5000) and worker.isFinished()
    assert not w.controller.playing
    assert _error_boxes(w)
    for b in _error_boxes(w):
        b.accept()
    # the window is still usable
    w.open_input("torus")
    qtbot.waitUntil(lambda: w.controller.source.name == "torus" and frame_of(w) is not None,
                    timeout=20000)


def test_close_while_running_stops_worker(make_window, qtbot):
    w = make_window("sphere", speed=MAX_SPEED, params=sc.preset("default").replace(R=6.0))
    qtbot.waitUntil(lambda: frame_of(w) is not None and frame_of(w).snapshot.signals > 20000,
                    timeout=30000)
    assert w.controller.playing
    worker = w.controller.worker
    ref = weakref.ref(worker)
    assert worker.isRunning()
    w.close()
    assert worker.isFinished() and not worker.isRunning()
    assert w.controller.worker is None
    assert w.scene._closed and w.scene.plotter._closed
    del worker
    QtCore.QCoreApplication.sendPostedEvents(None, QtCore.QEvent.DeferredDelete)
    qtbot.wait(50)
    gc.collect()
    assert ref() is None  # nothing keeps the worker (and its network) alive


def test_drop_a_file_loads_it(make_window, qtbot):
    from soam_viewer import _assets

    w = make_window(None, autoplay=False)
    mime = QtCore.QMimeData()
    mime.setUrls([QtCore.QUrl.fromLocalFile(str(_assets.asset_path("trefoil.xyz")))])
    from qtpy import QtGui

    pos = QtCore.QPoint(50, 50)
    ev = QtGui.QDropEvent(QtCore.QPointF(pos), QtCore.Qt.CopyAction, mime,
                          QtCore.Qt.LeftButton, QtCore.Qt.NoModifier)
    w.scene.plotter.dropEvent(ev)
    qtbot.waitUntil(lambda: w.controller.source.name == "trefoil.xyz", timeout=20000)
