"""Loading shows progress with the controls disabled; error dialogs are wide
enough for their title; status bar fields keep apart."""

import pytest
from qtpy import QtWidgets

pytestmark = pytest.mark.gui


def test_controls_disabled_with_a_busy_bar_while_loading(make_window, qtbot):
    w = make_window("assets/spot.ply", wait_loaded=False)
    assert w.controller.loading
    assert w.loading_bar.isVisible()
    assert w.loading_bar.maximum() == 0  # busy indicator
    for k in ("play", "step", "reset", "record"):
        assert not w.actions_[k].isEnabled(), k
    assert not w.params_panel.isEnabled()
    assert "Loading" in w.statusBar().currentMessage()
    qtbot.waitUntil(lambda: not w.controller.loading and w.controller.worker is not None,
                    timeout=30000)
    assert not w.loading_bar.isVisible()
    for k in ("play", "step", "reset", "record"):
        assert w.actions_[k].isEnabled(), k
    assert w.params_panel.isEnabled()
    assert w.sampling_box.isEnabled()  # a mesh: vertices or surface


def test_error_dialog_is_wide_enough_for_its_title(make_window, qtbot, tmp_path):
    w = make_window(None, autoplay=False)
    w.show_error("Cannot open the input", "x.ply: not a mesh")
    box = w.error_box
    qtbot.waitUntil(box.isVisible, timeout=3000)
    assert box.width() >= box.fontMetrics().horizontalAdvance("Cannot open the input") * 2
    box.close()


def test_status_fields_have_a_gap(make_window):
    w = make_window(None, autoplay=False)
    for lab in w.status_fields.values():
        assert "padding-left" in lab.styleSheet()
        assert isinstance(lab, QtWidgets.QLabel)
