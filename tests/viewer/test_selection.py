"""The clicked unit itself is marked (not only its link)."""

import numpy as np
import pytest

from soam_viewer.controller import MAX_SPEED
from soam_viewer.style import HIGHLIGHT_COLOUR

from viewer_helpers import wait_result

pytestmark = pytest.mark.gui


def test_clicked_unit_is_drawn_in_the_highlight_colour(make_window, qtbot):
    w = make_window("sphere", speed=MAX_SPEED)
    wait_result(qtbot, w)
    sc = w.scene
    cam = np.array(sc.plotter.camera.position)
    X = sc._meshes["units"].points
    i = int(np.argmin(np.linalg.norm(X - cam, axis=1)))
    x, y = sc.unit_display_xy(i)
    orange = np.array([int(HIGHLIGHT_COLOUR[k:k + 2], 16) for k in (1, 3, 5)])

    def orange_px():
        img = sc.screenshot()[max(0, y - 12):y + 13, max(0, x - 12):x + 13, :3].astype(int)
        return int((np.abs(img - orange).sum(-1) < 40).sum())

    before = orange_px()
    assert sc.pick_at(x, y) >= 0
    qtbot.wait(200)
    after = orange_px()
    assert after >= 150  # a ball ~20 px across at the unit
    assert after > 5 * max(1, before)
