"""Recording a movie while the 3D view changes size, and after a write error."""

import imageio.v3 as iio
import imageio_ffmpeg
import numpy as np
import pytest

from viewer_helpers import frame_of

pytestmark = pytest.mark.gui


def _frame_sizes(path):
    return {f.shape[:2] for f in iio.imiter(path, plugin="FFMPEG")}


def test_movie_survives_the_view_changing_size(make_window, qtbot, tmp_path):
    """The banner and a resized window change the 3D view's size mid-recording:
    every frame keeps the first frame's size and the movie is saved."""
    w = make_window(None, speed=100)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)
    path = tmp_path / "run.mp4"
    rec = w.start_recording(path, fps=24)
    qtbot.waitUntil(lambda: rec.frames >= 5, timeout=30000)
    size0 = tuple(w.scene.plotter.render_window.GetSize())
    w.resize(1000, 700)  # smaller window, then a banner as at convergence
    w.banner.setText("a banner as at the end of a run")
    w.banner.setVisible(True)
    qtbot.waitUntil(lambda: tuple(w.scene.plotter.render_window.GetSize()) != size0,
                    timeout=10000)
    n0 = rec.frames
    qtbot.waitUntil(lambda: rec.frames >= n0 + 5, timeout=30000)
    w.controller.pause()
    qtbot.wait(100)
    assert w.errors == []
    assert w.recorder is rec
    assert rec.fitted > 0  # some frames really had another size
    n = rec.frames
    assert w.stop_recording() == path
    nframes, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert nframes == n
    sizes = _frame_sizes(path)
    assert len(sizes) == 1
    (h, wd), = sizes
    assert (wd, h) == rec.size


def test_fit_letterboxes_to_the_first_size():
    from soam_viewer.export import MovieRecorder

    rec = MovieRecorder("/tmp/never_written.mp4")
    try:
        a = np.full((100, 200, 3), 200, np.uint8)
        assert rec.fit(a).shape == (100, 200, 3)
        tall = np.full((150, 150, 3), 250, np.uint8)
        out = rec.fit(tall)
        assert out.shape == (100, 200, 3)
        assert (out[:, 50:150] > 240).all()  # scaled into the middle ...
        assert (out[:, :40] == rec.pad_rgb).all()  # ... padded with the background
        assert rec.fitted == 1
    finally:
        rec.abort()


def test_write_error_keeps_frames_and_leaves_the_window_consistent(make_window, qtbot,
                                                                   tmp_path):
    w = make_window(None, speed=100)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)
    path = tmp_path / "run.mp4"
    rec = w.start_recording(path, fps=24)
    qtbot.waitUntil(lambda: rec.frames >= 4, timeout=30000)
    writer = rec._writer
    real = writer.append_data

    def failing(img):
        raise OSError("disk full (simulated)")

    writer.append_data = failing
    qtbot.waitUntil(lambda: w.recorder is None, timeout=10000)
    n = rec.frames
    assert n >= 4
    assert w.actions_["record"].text() == "Record movie…"
    assert w.status_fields["rec"].text() == ""
    assert w.scene.recorder is None
    assert any("writing frame" in e and "disk full" in e for e in w.errors)
    assert f"first {n} frames were saved" in w.errors[-1]
    writer.append_data = real
    nframes, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert nframes == n
    assert not list(tmp_path.glob(".*part*"))
    # the window keeps drawing, and a new recording works
    rec2 = w.start_recording(tmp_path / "again.mp4", fps=24)
    qtbot.waitUntil(lambda: rec2.frames >= 2, timeout=30000)
    assert w.stop_recording() == tmp_path / "again.mp4"


def test_stopping_a_gif_encodes_in_the_background_with_progress(make_window, qtbot,
                                                                 tmp_path):
    import time

    w = make_window(None, speed=100)
    qtbot.waitUntil(lambda: frame_of(w) is not None, timeout=20000)
    path = tmp_path / "run.gif"
    rec = w.start_recording(path, fps=10)
    qtbot.waitUntil(lambda: rec.frames >= 40, timeout=60000)
    w.controller.pause()
    qtbot.wait(100)
    t0 = time.perf_counter()
    assert w.stop_recording(background=True) is None  # returns at once ...
    returned = time.perf_counter() - t0
    assert rec.pending or path.exists()
    # ... and the GUI keeps handling events (this wait runs the event loop) meanwhile
    qtbot.waitUntil(lambda: not w._encoding, timeout=60000)
    assert returned < 0.5
    assert path.read_bytes()[:6] == b"GIF89a"
    frames = iio.imread(path, index=None)
    assert 2 <= frames.shape[0] <= rec.frames
    assert "Saved" in w.statusBar().currentMessage()
    assert not w.encode_bar.isVisible()
    assert rec.progress == 1.0
