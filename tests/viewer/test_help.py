"""The help page: the eight states with their colours, the parameters, the keys in words."""

import pytest

from soam_core import UnitState
from soam_viewer.style import STATE_LABELS, STATE_RGB

pytestmark = pytest.mark.gui


def test_help_page_explains_states_parameters_and_keys(make_window, qtbot):
    w = make_window(None, autoplay=False)
    w.actions_["help"].trigger()
    dlg = w.help_dialog
    qtbot.waitUntil(dlg.isVisible, timeout=3000)
    from qtpy import QtWidgets

    view = dlg.findChild(QtWidgets.QTextBrowser, "help_text")
    text = view.toPlainText()
    html = view.toHtml()
    for st in UnitState:
        assert STATE_LABELS[st] in text
        assert ("#%02x%02x%02x" % STATE_RGB[st]) in html.lower()
    assert "link is a cycle" in text and "link is a path" in text
    assert "τ_f" in text or "tau_f" in text
    assert "r_min" in text
    # keys in words, not internal names
    assert "Play or pause the run" in text and "Space" in text
    for internal in ("save_network", "toggle_faces", "screenshot_window"):
        assert internal not in text
    dlg.close()


def test_help_shows_whole_parameter_descriptions(make_window, qtbot):
    """Descriptions with "<" (e.g. "f < T_f") are escaped, not cut as HTML."""
    import soam_core as sc
    from qtpy import QtWidgets

    w = make_window(None, autoplay=False)
    dlg = w.show_help()
    text = dlg.findChild(QtWidgets.QTextBrowser, "help_text").toPlainText()
    for name in ("T_f", "R", "eta_b"):
        assert sc.SOAMParams.field_info()[name]["description"] in text, name
    dlg.close()
