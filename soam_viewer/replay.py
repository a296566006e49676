"""The timeline in the main window (a mixin of MainWindow): keyframes are kept
as frames are drawn; while the run is paused the slider under the 3D view (or a
click on the chart) shows an earlier keyframe, Replay plays them back, and
"Movie…" writes them as a movie without re-running."""

from __future__ import annotations

from pathlib import Path

from qtpy import QtCore, QtWidgets

from .dialogs import guarded as _guarded
from .export import MovieRecorder
from .timeline import Keyframes, TimelineBar

__all__ = ["TimelineMixin"]


class TimelineMixin:
    def _build_timeline(self) -> TimelineBar:
        self.keyframes = Keyframes(self.settings.timeline_recent, self.settings.timeline_sparse)
        #: the keyframe shown (None: the live network)
        self.keyframe_index: int | None = None
        self._live_topology = None
        bar = TimelineBar()
        bar.seek.connect(self.show_keyframe)
        bar.live_requested.connect(self.go_live)
        bar.export_requested.connect(self._on_timeline_export_triggered)
        bar.replay_button.toggled.connect(self._on_replay_toggled)
        self._replay_timer = QtCore.QTimer(self)
        self._replay_timer.timeout.connect(self._on_replay_tick)
        self.chart.clicked.connect(self._on_chart_clicked)
        self.timeline = bar
        self._sync_timeline()
        return bar

    @property
    def scrubbing(self) -> bool:
        return self.keyframe_index is not None

    def _sync_timeline(self) -> None:
        if hasattr(self, "status_fields"):  # (built after the timeline)
            self._update_state_label()
        can = (not self.controller.playing) and len(self.keyframes) > 0
        self.timeline.set_scrubbing(self.scrubbing, can)
        n = len(self.keyframes)
        if self.scrubbing:
            f = self.keyframes.frames()[self.keyframe_index]
            self.timeline.label.setText(f"signals {f.snapshot.signals:,} · keyframe "
                                        f"{self.keyframe_index + 1}/{n}")
        else:
            self.timeline.label.setText(f"live · {n} keyframes" if n else "")

    def _record_keyframe(self, f) -> None:
        """A live frame was drawn: keep it (GUI thread; the frame is immutable)."""
        if f.run_id != getattr(self.controller.worker, "run_id", None):
            return
        if self.keyframes.add(f):
            self.timeline.set_count(len(self.keyframes))
            self._sync_timeline()

    def _clear_timeline(self) -> None:
        self._stop_replay()
        self.keyframes.clear()
        self.keyframe_index = None
        self.timeline.set_count(0)
        self.chart.set_cursor(None)
        self._sync_timeline()

    # ------------------------------------------------------------------ scrubbing
    def show_keyframe(self, i: int) -> None:
        """Show keyframe ``i`` (pauses the run first)."""
        frames = self.keyframes.frames()
        if not frames:
            return
        if self.controller.playing:
            self.controller.pause()
        i = max(0, min(int(i), len(frames) - 1))
        if not self.scrubbing:
            self._live_topology = self._topology
        self.keyframe_index = i
        f = frames[i]
        self._topology = self._topology_at(frames, i)
        self._show_recorded(f)
        self._update_numbers(f)
        self.chart.set_cursor(f.snapshot.signals)
        self.timeline.set_count(len(frames), i)
        self._sync_timeline()

    @staticmethod
    def _topology_at(frames, i):
        """(signals, topology) newest among ``frames[:i + 1]``, or None."""
        for g in reversed(frames[:i + 1]):
            if g.topology is not None:
                return (g.snapshot.signals, g.topology)
        return None

    def _show_recorded(self, f) -> None:
        """Draw a kept frame as it was: with a tracking run, the banner, caption,
        input points and chart marks of the frame its signals came from too."""
        self._update_tracking(f)
        self.scene.show_frame(f)

    def go_live(self) -> None:
        """Back to the network as it is now."""
        self._stop_replay()
        if not self.scrubbing:
            return
        self.keyframe_index = None
        self._topology = self._live_topology
        self.chart.set_cursor(None)
        if self._drawn is not None:
            self._show_recorded(self._drawn)
            self._update_numbers(self._drawn)
        self.timeline.set_count(len(self.keyframes))
        self._sync_timeline()

    def _on_chart_clicked(self, signals: float) -> None:
        i = self.keyframes.nearest(signals)
        if i >= 0:
            self.show_keyframe(i)

    # ------------------------------------------------------------------ replay
    def _on_replay_toggled(self, on: bool) -> None:
        if on:
            n = len(self.keyframes)
            if n == 0:
                self.timeline.replay_button.setChecked(False)
                return
            if not self.scrubbing or self.keyframe_index >= n - 1:
                self.show_keyframe(0)
            self._replay_timer.start(max(1, int(1000 / self.timeline.fps)))
        else:
            self._replay_timer.stop()

    def _on_replay_tick(self) -> None:
        n = len(self.keyframes)
        if not self.scrubbing or self.keyframe_index >= n - 1:
            self._stop_replay()
            return
        self.show_keyframe(self.keyframe_index + 1)

    def _stop_replay(self) -> None:
        self._replay_timer.stop()
        b = self.timeline.replay_button
        if b.isChecked():
            b.blockSignals(True)
            b.setChecked(False)
            b.blockSignals(False)

    # ------------------------------------------------------------------ movie
    def export_timeline_movie(self, path, fps: int | None = None, first: int = 0,
                              last: int | None = None) -> Path | None:
        """Write keyframes ``first..last`` as a movie at ``fps`` (default: the bar's
        speed), drawing each one in the 3D view; the view shown before comes back."""
        every = self.keyframes.frames()
        frames = every[first:None if last is None else last + 1]
        if not frames:
            raise ValueError("the timeline has no keyframes yet")
        if self.controller.playing:
            self.controller.pause()
        fps = int(fps or self.timeline.fps)
        rec = MovieRecorder(path, fps=fps)
        rec.start()
        live_rec, self.scene.recorder = self.scene.recorder, None  # not into a live movie
        shown = self.keyframe_index
        kept_topology = self._topology
        sb = self.statusBar()
        try:
            for k, f in enumerate(frames):
                self._topology = self._topology_at(every, first + k)
                self._show_recorded(f)
                rec.append(self.scene.screenshot())
                if k % 5 == 0:
                    sb.showMessage(f"Writing the timeline movie: frame {k + 1}/{len(frames)}")
                    QtWidgets.QApplication.processEvents(
                        QtCore.QEventLoop.ExcludeUserInputEvents)
            out = rec.close()
        except BaseException:
            rec.abort()
            raise
        finally:
            self.scene.recorder = live_rec
            self._topology = kept_topology
            if shown is not None:
                self.show_keyframe(shown)
            elif self._drawn is not None:
                self._show_recorded(self._drawn)
        sb.showMessage(f"Saved {out} ({rec.frames} frames at {fps} fps)", 8000)
        return out

    @_guarded("Timeline movie failed")
    def _on_timeline_export_triggered(self, checked=False):
        p = self._ask_save("Movie of the timeline", "MP4 video (*.mp4);;Animated GIF (*.gif)",
                           "soam_timeline.mp4")
        if p:
            if Path(p).suffix.lower() not in (".mp4", ".gif"):
                p += ".mp4"
            self.export_timeline_movie(p)
