"""Reset while paused or converged clears the old network and numbers at once."""

import pytest

from soam_viewer.controller import MAX_SPEED

from viewer_helpers import frame_of, wait_result

pytestmark = pytest.mark.gui


def _assert_fresh(w):
    assert w.scene.frame is None
    assert w.scene._meshes["units"].n_points == 0
    assert w.scene._meshes["faces"].n_cells == 0
    assert not w.banner.isVisible()
    F = w.summary_fields
    assert F["signals"].text() == "0"
    assert F["units"].text() == "0"
    assert F["euler"].text() == "–"
    assert F["converged"].text() == "not yet"
    assert F["homeomorphic"].text() == "–"
    assert w.status_fields["topology"].text() == ""
    assert w.status_fields["signals"].text() == "signals 0"
    assert w.status_fields["state"].text() == "● paused"
    assert len(w.chart.signals) == 0


def test_reset_after_convergence_clears_the_old_network(make_window, qtbot):
    w = make_window("sphere", speed=MAX_SPEED)
    wait_result(qtbot, w)
    qtbot.waitUntil(lambda: w.scene._meshes["units"].n_points > 0, timeout=5000)
    w.actions_["reset"].trigger()
    qtbot.wait(200)
    assert not w.controller.playing
    _assert_fresh(w)


def test_reset_while_paused_clears_the_old_network(make_window, qtbot):
    w = make_window("sphere", speed=1000)
    qtbot.waitUntil(lambda: w.scene.frame is not None and w.scene.frame.snapshot.n_units > 20,
                    timeout=20000)
    w.controller.pause()
    qtbot.wait(100)
    w.actions_["reset"].trigger()
    qtbot.wait(200)
    _assert_fresh(w)
    # and Play grows the new network
    w.actions_["play"].trigger()
    qtbot.waitUntil(lambda: w.scene.frame is not None, timeout=10000)
    assert w.scene.frame.run_id == w.controller.worker.run_id
