"""Meshes from files come up Y-up (as most are), built-in shapes Z-up; the Display
tab switches."""

import numpy as np
import pytest

pytestmark = pytest.mark.gui


def _up(w):
    return np.round(np.asarray(w.scene.plotter.camera.up, float), 3)


def test_mesh_file_opens_y_up_and_the_box_switches(make_window, qtbot):
    w = make_window("assets/torus.ply", autoplay=False)  # its axis is Y: flat when Y-up
    assert w.scene.up_axis == "y"
    assert tuple(_up(w)) == (0, 1, 0)
    w.up_box.setCurrentIndex(w.up_box.findData("z"))
    w.up_box.activated.emit(w.up_box.currentIndex())
    assert w.scene.up_axis == "z" and tuple(_up(w)) == (0, 0, 1)
    w.up_box.setCurrentIndex(w.up_box.findData("y"))
    w.up_box.activated.emit(w.up_box.currentIndex())
    w.scene.view("+y")  # looking along the up axis: another up, not a degenerate view
    assert abs(_up(w)[1]) < 1e-6


def test_built_in_shape_opens_z_up(make_window):
    w = make_window("sphere", autoplay=False)
    assert w.scene.up_axis == "z"
    assert tuple(_up(w)) == (0, 0, 1)
