"""Tracking in the main window (issue 13): a morph from the File menu, the frame bar,
the banner's χ against the frame's, the chart's frame-change lines, and a movie."""

import imageio_ffmpeg
import pytest

from soam_core.tracking import TrackSource

pytestmark = pytest.mark.gui


def _open(w, qtbot, name, frames, **kw):
    w.open_morph(name, frames=frames, **kw)
    qtbot.waitUntil(lambda: isinstance(w.controller.source, TrackSource)
                    and w.controller.worker is not None and not w.controller.loading,
                    timeout=60_000)
    return w.controller.source


def test_the_file_menu_offers_the_morphs_and_a_sequence(make_window):
    w = make_window(None, autoplay=False)
    texts = [a.text() for a in w.morph_menu.actions()]
    assert [t.split(" ")[0] for t in texts] == ["rigid", "torus-fill", "spheres-merge"]
    assert "open_sequence" in w.actions_
    assert not w.track_bar.isVisible()  # not tracking: no frame bar


def test_spheres_merge_banner_and_chart_follow_the_frames(make_window, qtbot):
    w = make_window(None, autoplay=False)
    w.controller.set_speed(5000)
    src = _open(w, qtbot, "spheres-merge", 3)
    assert w.track_bar.isVisible() and w.track_slider.maximum() == 2
    w.track_spf.setValue(60_000)
    seen = []

    def reached_last_and_matches():
        t = w.banner.text()
        if not seen or seen[-1] != t:
            seen.append(t)
        return "frame 3/3" in t and "matches the frame" in t

    qtbot.waitUntil(reached_last_and_matches, timeout=180_000)
    # the first frame: two spheres, reached by the network before the frames moved on
    assert any("frame 1/3: network χ = 4, 2 components — frame's χ = 4, 2 components" in t
               and "matches the frame" in t for t in seen)
    # the last: one blob, and the network says so
    assert "network χ = 2, 1 component — frame's χ = 2, 1 component" in seen[-1]
    assert src.index == 2 and w.track_slider.value() == 2
    marks = w.chart.marks
    assert [k for _, k in marks] == [1, 2]
    assert 0 < marks[0][0] < marks[1][0] and marks[1][0] - marks[0][0] >= 60_000
    assert [ln.value() for ln in w.chart._mark_lines] == [float(s) for s, _ in marks]
    assert w.chart._mark_lines[1].label.format == "3"
    assert "frame 3: χ = 2, 1 component(s)" in w.summary_fields["reference"].text()
    assert "frame 3/3 · network chi = 2, 1 component" in w.scene.caption_note
    assert w.errors == []


def test_the_slider_moves_the_signals_to_another_frame(make_window, qtbot):
    w = make_window(None, autoplay=False)
    src = _open(w, qtbot, "rigid", 3, base="sphere", autoplay=False)
    w.track_play.setChecked(False)
    x0 = w.scene._input_points[:, 0].mean()
    w.track_slider.setValue(2)  # paused: the worker takes it between batches
    qtbot.waitUntil(lambda: src.index == 2, timeout=20_000)
    w.controller.step()
    qtbot.waitUntil(lambda: w._drawn is not None and w._drawn.track_frame == 2,
                    timeout=20_000)
    assert "frame 3/3" in w.banner.text()
    from soam_core.export import ExportError
    from soam_viewer import session

    with pytest.raises(ExportError, match="a tracking run cannot be saved as a session"):
        session.save_session(w.controller, "unused.npz")
    # the input shown is the frame's: the sphere two steps of 12.5 along x on
    assert w.scene._input_points[:, 0].mean() - x0 == pytest.approx(25.0, abs=1.0)
    assert [k for _, k in w._drawn.frame_marks] == [2]


def test_a_movie_records_the_tracking(make_window, qtbot, tmp_path):
    w = make_window(None, autoplay=False)
    w.controller.set_speed(5000)
    _open(w, qtbot, "spheres-merge", 2)
    w.track_spf.setValue(20_000)
    path = tmp_path / "track.mp4"
    rec = w.start_recording(path, fps=24)
    notes = set()

    def changed_frame():
        notes.add(w.scene.caption_note.split(" · ")[0])
        return bool(w.chart.marks) and "frame 2/2" in w.scene.caption_note

    qtbot.waitUntil(changed_frame, timeout=180_000)
    n0 = rec.frames
    qtbot.waitUntil(lambda: rec.frames >= n0 + 3, timeout=30_000)
    w.controller.pause()
    assert {"frame 1/2", "frame 2/2"} <= notes  # both frames were drawn while recording
    n = rec.frames
    assert w.stop_recording() == path
    nframes, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert nframes == n


def test_scrubbing_back_shows_the_frame_a_keyframe_came_from(make_window, qtbot):
    """A keyframe of an earlier frame, shown from the timeline, brings back that
    frame's banner, caption, slider position and input points (the worker's frame
    stays where it is); going live brings back the live frame's."""
    w = make_window(None, autoplay=False)
    src = _open(w, qtbot, "rigid", 3, base="sphere", autoplay=False)
    w.track_play.setChecked(False)
    x0 = w.scene._input_points[:, 0].mean()
    w.controller.step()
    qtbot.waitUntil(lambda: any(f.track_frame == 0 for f in w.keyframes.frames()),
                    timeout=20_000)
    w.track_slider.setValue(2)
    qtbot.waitUntil(lambda: src.index == 2, timeout=20_000)
    w.controller.step()
    qtbot.waitUntil(lambda: w._drawn is not None and w._drawn.track_frame == 2
                    and w.keyframes.frames()[-1].track_frame == 2, timeout=20_000)
    assert "frame 3/3" in w.banner.text()
    first = next(i for i, f in enumerate(w.keyframes.frames()) if f.track_frame == 0)
    w.show_keyframe(first)
    assert "frame 1/3" in w.banner.text() and "frame 1/3" in w.scene.caption_note
    assert w.track_slider.value() == 0 and src.index == 2  # shown, not moved to
    assert w.scene._input_points[:, 0].mean() == pytest.approx(x0, abs=1.0)
    w.go_live()
    assert "frame 3/3" in w.banner.text() and "frame 3/3" in w.scene.caption_note
    assert w.track_slider.value() == 2
    assert w.scene._input_points[:, 0].mean() - x0 == pytest.approx(25.0, abs=1.0)
    assert w.errors == []
