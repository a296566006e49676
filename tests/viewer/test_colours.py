"""State colours: distinguishable in normal vision and under simulated colour
blindness; the 3D legend keeps its pixel size and reads on its panel."""

import numpy as np
import pytest

from soam_core import UnitState

# Machado, Oliveira & Fernandes (2009), severity 1.0, on linear RGB
MACHADO = {
    "protanopia": np.array([[0.152286, 1.052583, -0.204868],
                            [0.114503, 0.786281, 0.099216],
                            [-0.003882, -0.048116, 1.051998]]),
    "deuteranopia": np.array([[0.367322, 0.860646, -0.227968],
                              [0.280085, 0.672501, 0.047413],
                              [-0.011820, 0.042940, 0.968881]]),
    "tritanopia": np.array([[1.255528, -0.076749, -0.178779],
                            [-0.078411, 0.930809, 0.147602],
                            [0.004733, 0.691367, 0.303900]]),
}
MIN_DELTA_E = 20.0  # CIE76; ~2.3 is a just noticeable difference


def _linear(rgb):
    c = np.asarray(rgb, float) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def _lab(lin):
    M = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722],
                  [0.0193, 0.1192, 0.9505]])
    xyz = lin @ M.T / np.array([0.95047, 1.0, 1.08883])
    d = 6 / 29
    f = np.where(xyz > d ** 3, np.cbrt(xyz), xyz / (3 * d * d) + 4 / 29)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]),
                     200 * (f[..., 1] - f[..., 2])], -1)


def _min_pair(rgb, vision):
    lin = _linear(rgb)
    if vision != "normal":
        lin = np.clip(lin @ MACHADO[vision].T, 0, 1)
    L = _lab(lin)
    d = np.linalg.norm(L[:, None] - L[None], axis=-1)
    iu = np.triu_indices(len(rgb), 1)
    k = int(np.argmin(d[iu]))
    return float(d[iu][k]), (int(iu[0][k]), int(iu[1][k]))


@pytest.mark.parametrize("vision", ["normal", "protanopia", "deuteranopia", "tritanopia"])
def test_all_eight_state_colours_are_distinguishable(vision):
    from soam_viewer.style import STATE_RGB

    rgb = np.array([STATE_RGB[s] for s in UnitState])
    d, (i, j) = _min_pair(rgb, vision)
    assert d >= MIN_DELTA_E, (vision, UnitState(i).name, UnitState(j).name, d)


def test_the_fig7_palette_would_fail_the_same_check():
    """The check can fail: Fig. 7's own colours (disk red vs patch dark red, and
    several pairs for colour-blind viewers) do not pass it."""
    from soam_viewer.style import FIG7_RGB

    rgb = np.array([FIG7_RGB[s] for s in UnitState])
    assert _min_pair(rgb, "deuteranopia")[0] < MIN_DELTA_E
    d, pair = _min_pair(rgb, "normal")
    assert d < 25 and {UnitState(k) for k in pair} == {UnitState.DISK, UnitState.PATCH}


def test_state_colours_keep_fig7_hues():
    import colorsys

    from soam_viewer.style import FIG7_RGB, STATE_RGB

    for s in UnitState:
        h0 = colorsys.rgb_to_hsv(*(np.array(FIG7_RGB[s]) / 255))[0]
        h1 = colorsys.rgb_to_hsv(*(np.array(STATE_RGB[s]) / 255))[0]
        dh = min(abs(h1 - h0), 1 - abs(h1 - h0)) * 360
        assert dh <= 10, (s.name, dh)


def test_colours_stand_out_from_the_backgrounds():
    from soam_viewer.style import BACKGROUND, LEGEND_BACKGROUND, STATE_RGB

    def hexrgb(h):
        return [int(h[k:k + 2], 16) for k in (1, 3, 5)]

    cols = _lab(_linear([STATE_RGB[s] for s in UnitState]))
    for bg in (hexrgb(BACKGROUND), [255, 255, 255],
               [round(255 * c) for c in LEGEND_BACKGROUND]):
        d = np.linalg.norm(cols - _lab(_linear(bg)), axis=-1)
        assert d.min() >= MIN_DELTA_E, bg


def _contrast(a, b):
    def lum(rgb):
        return float(_linear(rgb) @ np.array([0.2126, 0.7152, 0.0722]))
    la, lb = sorted((lum(a), lum(b)), reverse=True)
    return (la + 0.05) / (lb + 0.05)


def test_legend_labels_have_high_contrast():
    from soam_viewer.style import LEGEND_BACKGROUND, LEGEND_TEXT

    bg = [255 * c for c in LEGEND_BACKGROUND]
    assert _contrast([255 * c for c in LEGEND_TEXT], bg) >= 7  # WCAG AAA


def _legend_geometry(img):
    """From the top right corner of a view: the rows of the first and last bullets
    (active, singular) and the width of the white label text."""
    from soam_viewer.style import STATE_RGB

    h, w = img.shape[:2]
    q = img[:min(h, 230), max(0, w - 260):, :3].astype(int)  # the legend is 10 px in

    def rows(s):
        ys, _ = np.nonzero(np.abs(q - np.array(STATE_RGB[s])).sum(-1) < 30)
        assert len(ys) >= 20, s.name
        return ys.min(), ys.max()

    a, z = rows(UnitState.ACTIVE), rows(UnitState.SINGULAR)
    _, xs = np.nonzero(q.min(-1) > 200)
    return z[0] - a[0], a[1] - a[0], xs.max() - xs.min(), q


@pytest.mark.gui
def test_legend_keeps_its_pixel_size_and_shows_every_state(make_window, qtbot):
    from soam_viewer.style import STATE_RGB

    w = make_window("sphere", autoplay=False)
    sc = w.scene
    img = sc.screenshot()
    g1 = _legend_geometry(img)
    q = g1[3]
    for s in UnitState:  # each bullet's colour is drawn in the legend
        near = np.abs(q - np.array(STATE_RGB[s])).sum(-1) < 30
        assert near.sum() >= 20, s.name
    assert (q.min(-1) > 200).sum() > 100  # the labels, in white
    w.resize(900, 650)
    qtbot.waitUntil(lambda: sc.plotter.render_window.GetSize()[0] < img.shape[1] - 100,
                    timeout=5000)
    g2 = _legend_geometry(sc.screenshot())
    assert g1[:3] == g2[:3]  # same spacing, bullet size and text width in pixels
