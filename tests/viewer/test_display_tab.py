"""The Display tab scrolls instead of clipping, and the wheel changes a value only
on a focused control."""

import pytest
from qtpy import QtCore, QtGui, QtWidgets

pytestmark = pytest.mark.gui


def _wheel(widget, dy=-120):
    pos = QtCore.QPointF(widget.width() / 2, widget.height() / 2)
    ev = QtGui.QWheelEvent(pos, QtCore.QPointF(widget.mapToGlobal(pos.toPoint())),
                           QtCore.QPoint(0, 0), QtCore.QPoint(0, dy), QtCore.Qt.NoButton,
                           QtCore.Qt.NoModifier, QtCore.Qt.NoScrollPhase, False)
    QtWidgets.QApplication.sendEvent(widget, ev)


def _display_area(w):
    w.side_tabs.setCurrentIndex(2)
    return w.side_tabs.currentWidget()


def test_display_tab_scrolls_instead_of_clipping(make_window, qtbot):
    w = make_window(None, autoplay=False)
    w.resize(1100, 700)
    sa = _display_area(w)
    qtbot.wait(100)
    assert sa.horizontalScrollBarPolicy() != QtCore.Qt.ScrollBarAlwaysOff
    inner = sa.widget()
    # every control is either inside the visible width or reachable by scrolling
    need = inner.minimumSizeHint().width()
    assert need <= sa.viewport().width() or sa.horizontalScrollBar().maximum() > 0
    for b in inner.findChildren(QtWidgets.QPushButton):  # the camera buttons
        right = b.mapTo(inner, QtCore.QPoint(b.width(), 0)).x()
        assert right <= inner.width()


def test_wheel_over_an_unfocused_slider_scrolls_not_changes(make_window, qtbot):
    w = make_window(None, autoplay=False)
    w.resize(1280, 640)
    sa = _display_area(w)
    qtbot.wait(100)
    sl = w.opacity_slider
    v0 = sl.value()
    w.scene.setFocus()
    assert not sl.hasFocus()
    _wheel(sl)
    assert sl.value() == v0  # unfocused: the value stays
    row = w.params_panel.rows["R"]
    R0 = w.controller.params.R
    _wheel(row.slider)
    assert w.controller.params.R == R0
    # focused: the wheel does change it
    w.activateWindow()
    qtbot.waitUntil(w.isActiveWindow, timeout=3000)
    sl.setFocus()
    qtbot.waitUntil(sl.hasFocus, timeout=3000)
    _wheel(sl)
    assert sl.value() != v0
    assert sa is w.side_tabs.currentWidget()
