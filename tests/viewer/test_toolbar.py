"""The toolbar fits a 1400 px window: Record and Screenshot are not hidden in "»"."""

import pytest
from qtpy import QtWidgets

pytestmark = pytest.mark.gui


@pytest.mark.parametrize("width", [1400])
def test_record_and_screenshot_buttons_visible_at(make_window, qtbot, width):
    w = make_window(None, autoplay=False)
    w.resize(width, 860)
    qtbot.waitUntil(lambda: w.width() == width, timeout=3000)
    qtbot.wait(100)
    tb = w.findChild(QtWidgets.QToolBar, "run_toolbar")
    for key in ("record", "screenshot"):
        b = [x for x in tb.findChildren(QtWidgets.QToolButton)
             if x.defaultAction() is w.actions_[key]]
        assert b and b[0].isVisible(), key
        assert b[0].geometry().right() <= tb.width(), key
