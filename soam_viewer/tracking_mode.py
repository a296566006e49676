"""Tracking in the main window (issue 13): a frame sequence or a built-in morph.

A mixin of MainWindow.  When the input is a :class:`~soam_core.tracking.TrackSource`
a frame bar appears under the 3D view: a slider that picks the frame the signals
come from (the network carries on, never reset), *Play frames*, which moves on
every N signals, and N.  The worker changes the frame between batches (see
``RunWorker.set_track_frame``); every drawn frame then updates the banner (the
network's χ and components against the frame's), the chart's frame-change lines,
the input points and the 3D view's caption, which a recorded movie keeps.
"""

from __future__ import annotations

import functools

from qtpy import QtCore, QtWidgets

from soam_core.states import UnitState
from soam_core.topology import homeomorphic
from soam_core.tracking import MORPHS, TrackSource

from .controller import DEFAULT_SIGNALS_PER_FRAME
from .dialogs import guarded as _guarded

__all__ = ["TrackingMixin", "tracking_verdict"]


def tracking_verdict(snap, topo, ref, frame_start: int, stable_states=(UnitState.PATCH,)):
    """(stable, matches, text) of a tracking network against its frame's topology
    ``ref``: stable when every unit is stable and has won a signal of this frame
    (one that has not is stranded where the surface was, as in ``soam track``)."""
    n_stable = int(sum(int((snap.states == s).sum()) for s in stable_states))
    unvisited = int((snap.last_win <= frame_start).sum()) if frame_start else 0
    stable = snap.n_units > 0 and n_stable == snap.n_units and unvisited == 0
    same = bool(stable and topo is not None and ref is not None and homeomorphic(topo, ref))
    if stable:
        state = "all units stable"
    elif n_stable < snap.n_units:
        state = f"{snap.n_units - n_stable} units not stable"
    else:
        state = f"{unvisited} units not yet reached by this frame"
    return stable, same, state


class TrackingMixin:
    """The frame bar, the tracking banner, and the File menu's tracking entries."""

    def _build_tracking_bar(self) -> QtWidgets.QWidget:
        bar = QtWidgets.QWidget()
        bar.setObjectName("track_bar")
        h = QtWidgets.QHBoxLayout(bar)
        h.setContentsMargins(6, 2, 6, 2)
        self.track_play = QtWidgets.QPushButton("Play frames")
        self.track_play.setObjectName("track_play")
        self.track_play.setCheckable(True)
        self.track_play.setToolTip("Move on to the next frame every N signals")
        self.track_play.toggled.connect(self._on_track_play_toggled)
        h.addWidget(self.track_play)
        h.addWidget(QtWidgets.QLabel("Frame"))
        self.track_slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.track_slider.setObjectName("track_slider")
        self.track_slider.setToolTip("The frame the signals come from (the network carries on)")
        self.track_slider.valueChanged.connect(self.set_track_frame)
        h.addWidget(self.track_slider, 1)
        self.track_label = QtWidgets.QLabel("")
        self.track_label.setObjectName("track_label")
        self.track_label.setMinimumWidth(150)
        h.addWidget(self.track_label)
        h.addWidget(QtWidgets.QLabel("N"))
        self.track_spf = QtWidgets.QSpinBox()
        self.track_spf.setObjectName("track_spf")
        self.track_spf.setRange(1_000, 100_000_000)
        self.track_spf.setSingleStep(50_000)
        self.track_spf.setGroupSeparatorShown(True)
        self.track_spf.setValue(DEFAULT_SIGNALS_PER_FRAME)
        self.track_spf.setToolTip("Signals per frame while the frames play")
        self.track_spf.valueChanged.connect(
            lambda v: self._on_track_play_toggled(self.track_play.isChecked()))
        h.addWidget(self.track_spf)
        bar.setVisible(False)
        self.track_bar = bar
        return bar

    def _build_tracking_menu(self, file_menu: QtWidgets.QMenu, before) -> None:
        a = QtWidgets.QAction("Open frame sequence…", self)
        a.setToolTip("Track a folder of meshes or point clouds, in name order")
        a.triggered.connect(self._on_open_sequence_triggered)
        file_menu.insertAction(before, a)
        self.actions_["open_sequence"] = a
        m = QtWidgets.QMenu("Track a morph", self)
        m.setObjectName("morph_menu")
        for name, spec in MORPHS.items():
            act = m.addAction(f"{name} — {spec.description.replace('--', '')}")
            act.triggered.connect(functools.partial(self.open_morph, name))
        file_menu.insertMenu(before, m)
        self.morph_menu = m

    # ------------------------------------------------------------ opening
    @property
    def tracking(self) -> bool:
        return isinstance(self.controller.source, TrackSource)

    def open_morph(self, name: str, checked=False, *, frames: int | None = None,
                   base: str | None = None, autoplay: bool = True) -> None:
        """Track a built-in morph; ``rigid`` moves ``base`` (default: the current input,
        or the sphere)."""
        track = ("morph", name)
        spec = name
        if MORPHS[name].needs_input:
            c = self.controller
            base = base or (c.spec if c.source is not None and not self.tracking else "sphere")
            track, spec = ("morph", name, base), f"{name}({base})"
        self.statusBar().showMessage(f"Preparing the frames of {spec} …")
        self.controller.load_track(track, spec=spec, frames=frames, autoplay=autoplay)

    def open_sequence(self, paths, autoplay: bool = True) -> None:
        """Track a frame sequence: a folder, a glob, or files in order."""
        paths = [str(p) for p in ([paths] if isinstance(paths, str) else paths)]
        self.statusBar().showMessage(f"Loading the frames of {paths[0]} …")
        self.controller.load_track(("sequence", paths), spec=paths[0], autoplay=autoplay)

    @_guarded("Cannot open the frame sequence")
    def _on_open_sequence_triggered(self, checked=False):
        path = QtWidgets.QFileDialog.getExistingDirectory(self, "Open a folder of frames")
        if path:
            self.open_sequence(path)

    def _on_tracking_source(self, src) -> None:
        """A new input: the frame bar for a TrackSource, none otherwise."""
        on = isinstance(src, TrackSource)
        self.track_bar.setVisible(on)
        self.scene.set_caption_note("")
        self._track_shown = -1
        if not on:
            return
        self.sampling_box.setEnabled(False)  # the frames were sampled as they were opened
        self.track_slider.blockSignals(True)
        self.track_slider.setRange(0, len(src) - 1)
        self.track_slider.setValue(0)
        self.track_slider.blockSignals(False)
        self.track_label.setText(f"frame 1 / {len(src)}")
        self.track_play.setChecked(True)  # a morph plays through its frames

    def _on_tracking_run_started(self, run_id) -> None:
        if self.tracking:
            self.track_slider.blockSignals(True)
            self.track_slider.setValue(0)
            self.track_slider.blockSignals(False)
            self._track_shown = -1
            self._on_track_play_toggled(self.track_play.isChecked())

    # ------------------------------------------------------------ frames
    def set_track_frame(self, k: int) -> None:
        """The signals come from frame ``k`` from the next batch on."""
        w = self.controller.worker
        if w is not None and self.tracking:
            self.go_live()
            w.set_track_frame(int(k))

    def _on_track_play_toggled(self, on: bool) -> None:
        self.track_play.setText("Pause frames" if on else "Play frames")
        w = self.controller.worker
        if w is not None and self.tracking:
            w.set_frames_playing(on, self.track_spf.value())

    def _update_tracking(self, f) -> None:
        """Before a frame is drawn: slider, label, input points, caption, chart marks
        and the banner, for the frame its signals came from."""
        if f.track_frame < 0 or not self.tracking:
            return
        src = self.controller.source
        k = f.track_frame
        ref = src.frames[k].reference
        if k != getattr(self, "_track_shown", -1):
            self._track_shown = k
            self.scene.set_input_points(src.frames[k])
            self.track_slider.blockSignals(True)
            self.track_slider.setValue(k)
            self.track_slider.blockSignals(False)
            if ref is not None:
                self.summary_fields["reference"].setText(
                    f"frame {k + 1}: χ = {ref.euler}, {ref.n_components} component(s)"
                    + (f", genus {ref.genus}" if ref.genus is not None else ""))
        snap = f.snapshot
        topo = f.topology
        if topo is None and self._topology is not None and self._topology[0] >= f.frame_start:
            topo = self._topology[1]  # the last known, if taken on this frame
        p = self.controller.params
        st = (UnitState.PATCH, UnitState.BOUNDARY) if p.boundary_stable is True \
            else (UnitState.PATCH,)
        stable, same, state = tracking_verdict(snap, topo, ref, f.frame_start, st)
        net = "χ = ?" if topo is None else (f"χ = {topo.euler}, {topo.n_components} "
                                            f"component{'s' if topo.n_components != 1 else ''}")
        frm = "" if ref is None else (f"frame's χ = {ref.euler}, {ref.n_components} "
                                      f"component{'s' if ref.n_components != 1 else ''}")
        verdict = ("matches the frame" if same else "settling" if not stable
                   else "topology not yet computed" if topo is None
                   else "differs from the frame" if ref is not None else "stable")
        bg = ("#1e7b34" if same else "#7a5a00" if not stable or topo is None
              else "#b36b00")
        into = snap.signals - f.frame_start
        self.track_label.setText(f"frame {k + 1} / {len(src)}  ({into:,} signals)")
        self.banner.setText(f"Tracking {src.name}, frame {k + 1}/{len(src)}: network {net}"
                            + (f" — {frm}" if frm else "") + f" · {state} · {verdict}")
        self.banner.setStyleSheet(f"QLabel#banner {{ background: {bg}; color: white; "
                                  "font-weight: bold; padding: 6px; }")
        self.banner.setVisible(True)
        # (VTK's caption font has no χ)
        self.scene.set_caption_note((f"frame {k + 1}/{len(src)} · network {net}"
                                     + (f" · {frm}" if frm else "")).replace("χ", "chi"))
        self.chart.set_marks(f.frame_marks)
