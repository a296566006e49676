"""Fixtures for the viewer tests: a real MainWindow under Xvfb.

Run with ``python -m pytest --xvfb-backend xvfb tests/viewer`` (pytest-xvfb
starts the X server; see docs/VIEWER.md).
"""

import gc
import os
import tempfile
import weakref

import pytest

os.environ.setdefault("QT_API", "pyqt5")
if "XDG_RUNTIME_DIR" not in os.environ:
    _rt = tempfile.mkdtemp(prefix="xdg-")
    os.chmod(_rt, 0o700)
    os.environ["XDG_RUNTIME_DIR"] = _rt

pv = pytest.importorskip("pyvista")
pytest.importorskip("pyvistaqt")
pv.global_theme.multi_samples = 0
pv.OFF_SCREEN = False


@pytest.fixture
def make_window(qtbot):
    """Factory: ``make_window(input_spec, **kw)`` -> shown MainWindow.

    At teardown every window is closed (worker stopped before the render
    window, as the app does) and no worker thread may be left running.
    """
    from soam_viewer.main_window import MainWindow
    from soam_viewer.style import ViewSettings

    made = []

    def factory(spec=None, *, wait_loaded=True, **kw):
        kw.setdefault("settings", ViewSettings(multi_samples=0))
        w = MainWindow(spec, **kw)
        w.resize(1280, 860)
        qtbot.addWidget(w, before_close_func=lambda win: None)
        w.show()
        qtbot.waitExposed(w)
        made.append(w)
        if wait_loaded:
            qtbot.waitUntil(lambda: w.controller.worker is not None
                            and not w.controller.loading, timeout=30000)
        return w

    yield factory
    for w in made:
        if not w._closing:
            w.close()
        assert w.controller.worker is None
    qtbot.wait(10)
    gc.collect()
