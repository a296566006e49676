"""A run that stops without converging: the banner gives the diagnosis' cause and
what to try, and one click applies a remedy that is a setting."""

import pytest

from soam_core.runner import remedy_for
from soam_viewer.status import remedy_action

from viewer_helpers import wait_result

pytestmark = pytest.mark.gui


def test_remedy_action_parses_the_core_remedies():
    assert remedy_action("try: --set sample_jitter=1") == (
        "Apply sample_jitter = 1", "set", ("sample_jitter", 1))
    assert remedy_action("a coarser network (--set R=40)")[2] == ("R", 40)
    assert remedy_action("draw fresh points with --sampling surface")[1:] == (
        "sampling", "surface")
    assert remedy_action("no setting here") is None
    assert remedy_action(None) is None


def test_failure_banner_shows_cause_remedy_and_applies_it(make_window, qtbot):
    w = make_window("sphere", speed=2000, budget=6000)
    res = wait_result(qtbot, w)
    assert not res.converged
    why = res.diagnosis["explanation"]
    assert why in w.banner.text()
    # a remedy the core gives for sparse point clouds: a setting, applied in one click
    src = w.controller.source
    res.diagnosis["remedy"] = remedy_for("a", type("S", (), {
        "n_points": 100, "sampling": "", "faces": None})(),
        w.controller.params.replace(sample_jitter=0.5))
    assert "--set R=40" in res.diagnosis["remedy"]
    w._on_run_finished(res)
    assert "What to try: " + res.diagnosis["remedy"] in w.banner.text()
    b = w.remedy_button
    assert b.isVisible() and b.text() == "Apply R = 40"
    run0 = w.controller.worker.run_id
    b.click()
    assert w.controller.params.R == 40
    assert w.params_panel.rows["R"].value == 40
    assert w.controller.worker.run_id == run0 + 1 and w.controller.playing
    assert not b.isVisible()
    assert w.controller.source is src
