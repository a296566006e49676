"""Parameter panel: live changes reach the worker, invalid values are refused."""

import json

import pytest
from qtpy import QtCore, QtTest, QtWidgets

import soam_core as sc
from soam_viewer.controller import MAX_SPEED

from viewer_helpers import frame_of, wait_result

pytestmark = pytest.mark.gui


def test_slider_changes_parameter_the_worker_uses(make_window, qtbot):
    w = make_window(None, speed=200)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)
    p0 = frame_of(w).snapshot.params
    row = w.params_panel.rows["R"]
    pos = row.to_pos(p0.R * 0.5)
    row.slider.setValue(pos)  # as a drag does: valueChanged -> proposal
    want = row.from_pos(pos)
    assert want != p0.R
    assert w.controller.params.R == want
    qtbot.waitUntil(lambda: frame_of(w).snapshot.params.R == want, timeout=5000)
    s_changed = frame_of(w).snapshot.signals
    # and it stays in force in the following snapshots
    qtbot.waitUntil(lambda: frame_of(w).snapshot.signals > s_changed + 1000, timeout=10000)
    assert frame_of(w).snapshot.params.R == want
    assert row.edit.text() == f"{want:.4g}"


def test_lower_R_makes_a_denser_network(make_window, qtbot):
    """Drag R down after convergence: the network resumes and gets denser."""
    w = make_window(None, speed=MAX_SPEED)
    res = wait_result(qtbot, w)
    n0 = res.snapshot.n_units
    row = w.params_panel.rows["R"]
    row.slider.setValue(row.to_pos(res.params.R * 0.6))
    qtbot.waitUntil(lambda: w.controller.playing or w.controller.result is None, timeout=3000)
    qtbot.waitUntil(lambda: frame_of(w).snapshot.n_units > 1.5 * n0, timeout=60000)


def test_typed_values_are_validated_where_typed(make_window, qtbot):
    w = make_window(None, speed=200)
    before = w.controller.params
    row = w.params_panel.rows["tau_f"]
    row.edit.setFocus()
    row.edit.setText("0.5")  # below its valid range (1, ...]
    QtTest.QTest.keyClick(row.edit, QtCore.Qt.Key_Return)
    assert w.controller.params == before
    assert "tau_f" in w.params_panel.message.text()
    assert "ffd0d0" in row.edit.styleSheet()  # marked red where it was typed
    # not a number
    row.edit.setText("abc")
    QtTest.QTest.keyClick(row.edit, QtCore.Qt.Key_Return)
    assert "not a number" in w.params_panel.message.text()
    assert w.controller.params == before
    # inconsistent with another parameter: r_min must stay below R
    r = w.params_panel.rows["r_min"]
    r.edit.setText(str(before.R * 2))
    QtTest.QTest.keyClick(r.edit, QtCore.Qt.Key_Return)
    assert "r_min" in w.params_panel.message.text()
    assert w.controller.params == before
    # a valid value is accepted and clears the mark
    row.edit.setText("4.5")
    QtTest.QTest.keyClick(row.edit, QtCore.Qt.Key_Return)
    assert w.controller.params.tau_f == 4.5
    assert row.edit.styleSheet() == ""
    assert w.params_panel.message.text() == ""


def test_every_main_parameter_has_symbol_and_tooltip(make_window):
    w = make_window(None, autoplay=False)
    info = sc.SOAMParams.field_info()
    for name in ("R", "r_min", "tau_f", "tau_fn", "tau_r_hab", "tau_r_dis", "T_f", "T_age",
                 "eta_b", "eta_n", "eta_stable"):
        row = w.params_panel.rows[name]
        assert row.label.text() == info[name]["symbol"]
        assert info[name]["description"] in row.slider.toolTip()
        assert row.value == getattr(w.controller.params, name)


def test_presets_and_json_round_trip(make_window, qtbot, tmp_path):
    w = make_window(None, speed=200)
    box = w.params_panel.preset_box
    i = box.findText("paper")
    box.setCurrentIndex(i)
    box.activated.emit(i)
    assert w.controller.params == sc.preset("paper").replace(dim=2)
    qtbot.waitUntil(lambda: frame_of(w) is not None and
                    frame_of(w).snapshot.params.eta_b == sc.preset("paper").eta_b, timeout=5000)
    path = tmp_path / "p.json"
    w.controller.params.to_json(path)
    w.params_panel.rows["R"].slider.setValue(50)
    assert w.controller.params != sc.preset("paper").replace(dim=2)
    w.load_params(path)
    assert w.controller.params == sc.preset("paper").replace(dim=2)
    assert w.params_panel.rows["R"].value == sc.preset("paper").R
    # the run's report records the parameters
    rp = tmp_path / "report.json"
    w.save_report(rp)
    rep = json.loads(rp.read_text())
    assert rep["params"]["eta_b"] == sc.preset("paper").eta_b


def test_switching_the_normal_lift_restarts_the_run(make_window, qtbot):
    """normal_lift fixes the network's space when it starts, so switching it off
    (or on) starts the run again; the new run's snapshots carry the new value."""
    from soam_viewer import _assets

    w = make_window(str(_assets.asset_path("torus.ply")), speed=200)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)
    first = frame_of(w)
    assert first.snapshot.params.normal_lift > 0
    assert first.snapshot.positions.shape[1] == 3
    adv = [g for g in w.params_panel.findChildren(QtWidgets.QGroupBox)
           if g.title() == "Advanced"][0]
    adv.setChecked(True)  # as a click on its check box: the advanced rows show
    row = w.params_panel.rows["normal_lift"]
    qtbot.waitUntil(row.edit.isVisible, timeout=2000)
    row.edit.setFocus()
    row.edit.setText("0")
    QtTest.QTest.keyClick(row.edit, QtCore.Qt.Key_Return)
    assert w.controller.params.normal_lift == 0

    def restarted():
        f = frame_of(w)  # None between the reset and the new run's first frame
        return f is not None and f.run_id != first.run_id and f.snapshot.params.normal_lift == 0

    qtbot.waitUntil(restarted, timeout=10000)
