"""Keyframes of a run, to scrub back through and replay while it is paused.

:class:`Keyframes` keeps the drawn frames with bounded memory: a ring of the
last ``recent`` frames (fine detail of what just happened) plus a sparse sample
of the whole run, at most ``sparse`` frames: when the sample is full, every
other frame is dropped and the spacing doubles, so the start of the run is
never lost and the sample stays even.  Frames are immutable (their snapshot
arrays are never written), so keeping one costs no copy.

:class:`TimelineBar` is the slider under the 3D view; the main window does the
drawing (see ``main_window.MainWindow.show_keyframe``).
"""

from __future__ import annotations

from collections import deque

from qtpy import QtCore, QtWidgets

__all__ = ["Keyframes", "TimelineBar", "REPLAY_FPS"]

#: replay / movie speeds offered, in keyframes per second
REPLAY_FPS = (5, 10, 20, 30, 60)


def frame_bytes(frame) -> int:
    s = frame.snapshot
    n = 0
    for a in (s.positions, s.states, s.edges, s.triangles, getattr(s, "firing", None),
              getattr(s, "thresholds", None)):
        n += int(getattr(a, "nbytes", 0))
    return n


class Keyframes:
    """Frames of one run, ordered by signals, with bounded memory."""

    def __init__(self, recent: int = 300, sparse: int = 200,
                 max_bytes: int = 400 * 2 ** 20):
        self.recent_max = int(recent)
        self.sparse_max = int(sparse)
        self.max_bytes = int(max_bytes)
        self.clear()

    def clear(self) -> None:
        self._recent: deque = deque()
        self._sparse: list = []
        self._step = 0  # signals between sparse frames (0: every frame, until full)
        self._last = -1
        self._merged = None

    def add(self, frame) -> bool:
        """Keep ``frame`` if it is newer than the last one kept."""
        sig = int(frame.snapshot.signals)
        if sig <= self._last:
            return False
        self._last = sig
        self._recent.append(frame)
        limit, sparse_max = self.recent_max, self.sparse_max
        if self.max_bytes:
            # a big network: fewer frames, so that the ring and the sample each stay
            # within half of max_bytes
            per = max(1, frame_bytes(frame))
            limit = max(8, min(limit, self.max_bytes // 2 // per))
            sparse_max = max(16, min(sparse_max, self.max_bytes // 2 // per))
        while len(self._recent) > limit:
            self._recent.popleft()
        if not self._sparse or sig - int(self._sparse[-1].snapshot.signals) >= self._step:
            self._sparse.append(frame)
            while len(self._sparse) > sparse_max:
                self._sparse = self._sparse[::2]  # keeps the first frame
                s0, s1 = (int(f.snapshot.signals) for f in (self._sparse[0], self._sparse[-1]))
                self._step = max(1, (s1 - s0) // max(1, len(self._sparse) - 1))
        self._merged = None
        return True

    def frames(self) -> list:
        """All kept frames, ordered by signals (the ring and the sample merged)."""
        if self._merged is None:
            by = {int(f.snapshot.signals): f for f in self._sparse}
            by.update((int(f.snapshot.signals), f) for f in self._recent)
            self._merged = [by[k] for k in sorted(by)]
        return self._merged

    def signals(self) -> list[int]:
        return [int(f.snapshot.signals) for f in self.frames()]

    def nearest(self, signals: float) -> int:
        """Index of the kept frame closest to ``signals`` (-1: none kept)."""
        s = self.signals()
        if not s:
            return -1
        import bisect

        i = bisect.bisect_left(s, signals)
        if i == 0:
            return 0
        if i >= len(s):
            return len(s) - 1
        return i if s[i] - signals < signals - s[i - 1] else i - 1

    def __len__(self) -> int:
        return len(self.frames())

    def nbytes(self) -> int:
        return sum(frame_bytes(f) for f in self.frames())


class TimelineBar(QtWidgets.QWidget):
    """Slider over the keyframes, with Live, Replay, speed and movie export."""

    #: the user picked keyframe i
    seek = QtCore.Signal(int)
    live_requested = QtCore.Signal()
    export_requested = QtCore.Signal()

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("timeline")
        lay = QtWidgets.QHBoxLayout(self)
        lay.setContentsMargins(6, 2, 6, 2)
        lab = QtWidgets.QLabel("Timeline")
        lab.setToolTip("Keyframes of this run: pause, then drag to go back; click the chart "
                       "to jump to a moment")
        lay.addWidget(lab)
        self.replay_button = QtWidgets.QToolButton()
        self.replay_button.setObjectName("timeline_replay")
        self.replay_button.setText("Replay")
        self.replay_button.setCheckable(True)
        self.replay_button.setToolTip("Replay the keyframes from the one shown")
        lay.addWidget(self.replay_button)
        self.slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.slider.setObjectName("timeline_slider")
        self.slider.setRange(0, 0)
        self.slider.setPageStep(10)
        self.slider.valueChanged.connect(self.seek)
        lay.addWidget(self.slider, 1)
        self.label = QtWidgets.QLabel("")
        self.label.setObjectName("timeline_label")
        self.label.setMinimumWidth(230)
        lay.addWidget(self.label)
        self.fps_box = QtWidgets.QComboBox()
        self.fps_box.setObjectName("timeline_fps")
        self.fps_box.setToolTip("Replay and movie speed (keyframes per second)")
        for f in REPLAY_FPS:
            self.fps_box.addItem(f"{f} fps", f)
        self.fps_box.setCurrentIndex(REPLAY_FPS.index(20))
        lay.addWidget(self.fps_box)
        self.live_button = QtWidgets.QToolButton()
        self.live_button.setObjectName("timeline_live")
        self.live_button.setText("Live")
        self.live_button.setToolTip("Back to the network as it is now")
        self.live_button.clicked.connect(self.live_requested)
        lay.addWidget(self.live_button)
        self.export_button = QtWidgets.QToolButton()
        self.export_button.setObjectName("timeline_export")
        self.export_button.setText("Movie…")
        self.export_button.setToolTip("Write the keyframes as a movie (MP4 or GIF) at the "
                                      "chosen speed, without re-running")
        self.export_button.clicked.connect(self.export_requested)
        lay.addWidget(self.export_button)
        for w in (self.replay_button, self.live_button, self.export_button):
            w.setFocusPolicy(QtCore.Qt.NoFocus)

    @property
    def fps(self) -> int:
        return int(self.fps_box.currentData())

    def set_count(self, n: int, index: int | None = None) -> None:
        """``n`` keyframes; put the handle at ``index`` (default: the last), silently."""
        self.slider.blockSignals(True)
        self.slider.setRange(0, max(0, n - 1))
        self.slider.setValue(n - 1 if index is None else index)
        self.slider.blockSignals(False)

    def set_scrubbing(self, on: bool, can: bool) -> None:
        """``can``: the run is paused (scrubbing allowed); ``on``: a keyframe is shown."""
        self.slider.setEnabled(can)
        self.replay_button.setEnabled(can)
        self.live_button.setEnabled(on)
        self.export_button.setEnabled(can)
