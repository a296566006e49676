"""Typed values move their sliders; a refused field is applied once it becomes valid."""

import pytest
from qtpy import QtCore, QtTest

pytestmark = pytest.mark.gui


def _type(row, text):
    row.edit.setFocus()
    row.edit.setText(text)
    QtTest.QTest.keyClick(row.edit, QtCore.Qt.Key_Return)


def test_typed_value_moves_its_slider(make_window, qtbot):
    w = make_window(None, autoplay=False)
    row = w.params_panel.rows["R"]
    row.slider.setValue(row.to_pos(5.13))  # the slider dragged down, then 40 typed
    assert w.controller.params.R == pytest.approx(5.13, rel=0.01)
    _type(row, "40")
    assert w.controller.params.R == 40
    assert row.slider.value() == row.to_pos(40)
    # the next touch of the slider starts from there instead of jumping back
    row.slider.setFocus()
    QtTest.QTest.keyClick(row.slider, QtCore.Qt.Key_Right)
    R = w.controller.params.R
    assert 40 < R < 43


def test_refused_field_is_applied_and_cleared_once_valid(make_window, qtbot):
    w = make_window(None, autoplay=False)
    p0 = w.controller.params
    r = w.params_panel.rows["r_min"]
    R = w.params_panel.rows["R"]
    want = round(p0.R * 2, 3)
    _type(r, str(want))  # r_min must stay below R: refused
    assert "ffd0d0" in r.edit.styleSheet()
    assert w.controller.params.r_min == p0.r_min
    assert r.edit.text() == f"{want:.4g}"  # what was typed stays visible
    _type(R, str(round(p0.R * 4, 3)))  # now r_min = 2 R_old is below R
    assert w.controller.params.R == pytest.approx(p0.R * 4)
    assert w.controller.params.r_min == pytest.approx(want)
    assert r.edit.styleSheet() == ""
    assert r.slider.value() == r.to_pos(want)
    # a field that stays invalid stays red
    _type(r, str(p0.R * 100))
    _type(R, str(round(p0.R * 5, 3)))
    assert "ffd0d0" in r.edit.styleSheet()
    assert w.controller.params.r_min == pytest.approx(want)


def test_R_slider_has_ticks_fine_keys_and_shows_the_value_while_dragging(make_window, qtbot):
    from qtpy import QtWidgets

    w = make_window(None, autoplay=False)
    row = w.params_panel.rows["R"]
    sl = row.slider
    assert sl.tickPosition() == QtWidgets.QSlider.TicksBelow
    assert sl.tickInterval() > 0
    R0 = w.controller.params.R
    sl.setFocus()
    QtTest.QTest.keyClick(sl, QtCore.Qt.Key_Left)
    R1 = w.controller.params.R
    assert R1 < R0 and (R0 - R1) / R0 < 0.01  # one key press: under 1 %
    QtTest.QTest.keyClick(sl, QtCore.Qt.Key_PageDown)
    R2 = w.controller.params.R
    assert R2 < R1 and (R1 - R2) / R1 < 0.15
    # dragging: the value is shown beside the handle
    sl.setSliderDown(True)
    sl.setSliderPosition(sl.value() - 100)
    qtbot.waitUntil(lambda: QtWidgets.QToolTip.isVisible(), timeout=3000)
    assert QtWidgets.QToolTip.text() == row.drag_text(sl.value())
    assert QtWidgets.QToolTip.text().startswith("R = ")
    sl.setSliderDown(False)
