"""Screenshots, movies, chart and network export."""

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

import soam_core as sc
from soam_viewer.controller import MAX_SPEED
from soam_viewer.style import STATE_RGB

from viewer_helpers import frame_of, wait_result

pytestmark = pytest.mark.gui


def _near(img, rgb, tol=60):
    d = np.abs(img[..., :3].astype(int) - np.array(rgb)).sum(axis=-1)
    return int((d < tol).sum())


def _reddish(img):
    """Pixels of the red family (DISK red / PATCH dark red, shaded spheres)."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return int(((r > 90) & (g < 50) & (b < 50)).sum())


def test_screenshot_shows_state_colours(make_window, qtbot, tmp_path):
    w = make_window(None, speed=MAX_SPEED)
    wait_result(qtbot, w)
    qtbot.waitUntil(lambda: w.scene.frame is not None and w.scene.frame.result is not None,
                    timeout=5000)
    w.scene.set_legend_visible(False)  # count only the units' own pixels
    p = w.save_screenshot(tmp_path / "view.png")
    img = iio.imread(p)
    h, wd = img.shape[:2]
    assert (wd, h) == tuple(w.scene.plotter.render_window.GetSize())
    with_units = _reddish(img)
    # a converged network is all PATCH (dark red): many red pixels, on a grey background
    assert with_units > 300
    w.layer_boxes["units"].setChecked(False)
    img2 = iio.imread(w.save_screenshot(tmp_path / "view2.png"))
    assert _reddish(img2) < with_units / 10  # the red came from the units
    # the whole window, with the legend back: every state colour is in the legend
    w.layer_boxes["units"].setChecked(True)
    w.scene.set_legend_visible(True)
    pw = w.save_screenshot(tmp_path / "window.png", whole=True)
    win = iio.imread(pw)
    assert win.shape[1] == w.width() and win.shape[0] == w.height()
    for st, rgb in STATE_RGB.items():
        assert _near(win, rgb) > 5, st.name


def test_recorded_mp4_has_expected_frames(make_window, qtbot, tmp_path):
    w = make_window(None, speed=100)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)
    path = tmp_path / "run.mp4"
    rec = w.start_recording(path, fps=24)
    qtbot.waitUntil(lambda: rec.frames >= 15, timeout=30000)
    w.controller.pause()
    qtbot.wait(100)
    n = rec.frames
    assert w.stop_recording() == path
    assert not list(tmp_path.glob(".*part*"))  # the temporary file was renamed
    nframes, secs = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert nframes == n
    assert secs == pytest.approx(n / 24, abs=0.1)
    with open(path, "rb") as fh:
        assert fh.read(12)[4:8] == b"ftyp"  # an MP4 container
    # the frames show the scene (not black)
    first = next(iter(iio.imiter(path, plugin="FFMPEG")))
    assert first.mean() > 20


def test_recorded_gif(make_window, qtbot, tmp_path):
    w = make_window(None, speed=100)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)
    rec = w.start_recording(tmp_path / "run.gif", fps=10)
    qtbot.waitUntil(lambda: rec.frames >= 5, timeout=30000)
    w.controller.pause()
    qtbot.wait(100)
    n = rec.frames
    w.stop_recording()
    frames = iio.imread(tmp_path / "run.gif", index=None)
    assert (tmp_path / "run.gif").read_bytes()[:6] == b"GIF89a"
    # the GIF encoder merges consecutive identical frames (a step may not change the view)
    assert 2 <= frames.shape[0] <= n
    assert frames.shape[1:3] == iio.imread(tmp_path / "run.gif", index=0).shape[:2]


def test_save_network_ply_obj_vtp(make_window, qtbot, tmp_path):
    import pyvista as pv

    w = make_window(None, speed=MAX_SPEED)
    res = wait_result(qtbot, w)
    qtbot.waitUntil(lambda: w.scene.frame is not None and w.scene.frame.result is not None,
                    timeout=5000)
    s = w.scene.frame.snapshot
    for ext in ("ply", "obj", "vtp"):
        w.save_network(tmp_path / f"net.{ext}")
    ply = (tmp_path / "net.ply").read_bytes()
    assert b"property uchar state" in ply[:1000]
    src = sc.load_input(str(tmp_path / "net.ply"))
    assert src.n_points == s.n_units and src.reference.euler == res.topology.euler
    m = pv.read(tmp_path / "net.vtp")
    assert m.n_points == s.n_units
    assert set(np.unique(m.point_data["state"])) == {int(sc.UnitState.PATCH)}
    assert m.n_lines == len(s.edges) and m.n_cells == len(s.edges) + len(s.triangles)
    assert (tmp_path / "net.obj").read_text().count("\nf ") == len(s.triangles)


def test_chart_keeps_run_and_exports(make_window, qtbot, tmp_path):
    w = make_window(None, speed=MAX_SPEED)
    res = wait_result(qtbot, w)
    qtbot.waitUntil(lambda: len(w.chart.signals) and
                    w.chart.signals[-1] == res.snapshot.signals, timeout=5000)
    w.chart.export_csv(tmp_path / "c.csv")
    lines = (tmp_path / "c.csv").read_text().splitlines()
    assert lines[0] == "signals," + ",".join(sc.STATE_NAMES) + ",total"
    last = [int(x) for x in lines[-1].split(",")]
    assert last[0] == res.snapshot.signals and last[-1] == res.snapshot.n_units
    assert last[1 + int(sc.UnitState.PATCH)] == res.snapshot.n_units
    w.chart.export_png(tmp_path / "c.png")
    img = iio.imread(tmp_path / "c.png")
    assert _near(img, STATE_RGB[sc.UnitState.PATCH], 40) > 20


def test_chart_decimates_but_keeps_start():
    from soam_viewer.panels.stats_panel import StatsPanel

    c = StatsPanel(max_samples=100)
    c.append([(i * 10, np.full(8, i)) for i in range(1, 1001)])
    assert len(c.signals) <= 100
    assert c.signals[0] == 10 and c.signals[-1] == 10000
    assert np.all(np.diff(c.signals) > 0)


def test_fast_drawing_above_the_unit_threshold_keeps_state_colours(make_window, qtbot, tmp_path):
    """Level of detail: above ``fast_draw_units`` units are flat points, edges 1 px and
    the background plain, and the picture still shows the state colours."""
    w = make_window(None, speed=MAX_SPEED)
    wait_result(qtbot, w)
    qtbot.waitUntil(lambda: w.scene.frame is not None, timeout=5000)
    n = w.scene.frame.snapshot.n_units
    units = w.scene._actors["units"].GetProperty()
    edges = w.scene._actors["edges"].GetProperty()
    assert not w.scene.fast_drawing and units.GetRenderPointsAsSpheres()
    w.scene.set_fast_draw_units(n - 1)  # the network is now "large"
    assert w.scene.fast_drawing
    assert not units.GetRenderPointsAsSpheres() and edges.GetLineWidth() == 1.0
    assert not w.scene.plotter.renderer.GetGradientBackground()
    w.scene.set_legend_visible(False)
    img = iio.imread(w.save_screenshot(tmp_path / "fast.png"))
    assert _reddish(img) > 300
    w.scene.set_fast_draw_units(0)  # never: full detail at any size
    assert not w.scene.fast_drawing and units.GetRenderPointsAsSpheres()
    assert edges.GetLineWidth() == w.scene.settings.line_width
    assert w.scene.plotter.renderer.GetGradientBackground()
