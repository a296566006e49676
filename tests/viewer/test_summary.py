"""The Summary tab agrees with the run's result."""

import pytest

from soam_viewer.controller import MAX_SPEED

from viewer_helpers import wait_result

pytestmark = pytest.mark.gui


def test_summary_matches_the_result_even_if_its_frame_is_not_drawn(make_window, qtbot):
    """At convergence the Summary must show the result (χ, stable 100 %), not the
    last frame that happened to be drawn (a drawing error used to leave it stale)."""
    w = make_window("sphere", speed=MAX_SPEED)
    real = w.scene.show_frame

    def show_frame(f):
        if f.result is not None:
            raise RuntimeError("simulated failure drawing the final frame")
        real(f)

    w.scene.show_frame = show_frame
    res = wait_result(qtbot, w)
    qtbot.wait(300)
    F = w.summary_fields
    r = res.report()
    assert res.converged
    assert F["signals"].text() == f"{r['signals']:,}"
    assert F["units"].text() == f"{r['units']:,}"
    assert F["stable"].text() == "100.0 %"
    assert F["euler"].text() == str(r["euler"]) == "2"
    assert F["orientable"].text() == "yes"
    assert F["converged"].text() == "yes"
    assert F["homeomorphic"].text() == "yes"
    assert w.status_fields["topology"].text().startswith(f"χ {r['euler']}, orientable")
    assert any("simulated failure" in e for e in w.errors)  # reported, once
    assert sum("simulated failure" in e for e in w.errors) == 1
