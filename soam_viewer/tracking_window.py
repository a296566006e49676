"""A minimal tracking window: one network following a built-in morph (issue 13).

    python -m soam_viewer.tracking_window [--morph torus-fill|spheres-merge|rigid]
                                          [--input sphere] [--frames 5] [--seed 0]

A frame slider picks the frame the signals come from (the network follows it,
never reset); *Play* moves to the next frame every ``--signals-per-frame``
signals.  The banner shows the network's χ and components against the
frame's own, and whether every unit is stable.  Kept apart from the main
window on purpose: it uses only ``soam_core`` and pyvista/pyvistaqt.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pyvista as pv
from pyvistaqt import QtInteractor
from qtpy import QtCore, QtWidgets

from soam_core import load_input, preset
from soam_core.runner import feed, make_model
from soam_core.states import UnitState
from soam_core.topology import analyse, homeomorphic, orient_triangles
from soam_core.tracking import TrackSource, make_morph

__all__ = ["TrackWindow", "main"]

#: unit colours per state (ACTIVE ... SINGULAR)
_STATE_RGB = np.array([[0.75, 0.75, 0.75], [0.55, 0.55, 0.85], [0.95, 0.35, 0.2],
                       [0.95, 0.65, 0.2], [0.5, 0.8, 0.4], [0.3, 0.7, 0.9],
                       [0.2, 0.6, 0.3], [0.85, 0.1, 0.6]])


class TrackWindow(QtWidgets.QMainWindow):
    """The network tracking ``source``; a timer feeds ``signals_per_tick`` signals per tick."""

    def __init__(self, source: TrackSource, params=None, *, seed: int = 0,
                 signals_per_tick: int = 20_000, signals_per_frame: int = 300_000,
                 interval_ms: int = 30, parent=None):
        super().__init__(parent)
        self.source = source
        self.params = params or preset("default")
        self.model = make_model(source, self.params, seed=seed)
        self.rng = np.random.default_rng(seed)
        self.per_tick = int(signals_per_tick)
        self.per_frame = int(signals_per_frame)
        self.frame_start = 0
        self.playing = False
        self.setWindowTitle(f"SOAM tracking: {source.name}")
        w = QtWidgets.QWidget()
        lay = QtWidgets.QVBoxLayout(w)
        self.banner = QtWidgets.QLabel()
        self.banner.setTextFormat(QtCore.Qt.RichText)
        self.banner.setStyleSheet("font-size: 15px; padding: 4px;")
        lay.addWidget(self.banner)
        self.plotter = QtInteractor(w, multi_samples=0)
        self.plotter.set_background("white")
        lay.addWidget(self.plotter.interactor, 1)
        row = QtWidgets.QHBoxLayout()
        self.play_button = QtWidgets.QPushButton("Play")
        self.play_button.setCheckable(True)
        self.play_button.toggled.connect(self._toggle_play)
        row.addWidget(self.play_button)
        row.addWidget(QtWidgets.QLabel("Frame"))
        self.slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.slider.setRange(0, len(source) - 1)
        self.slider.valueChanged.connect(self.set_frame)
        row.addWidget(self.slider, 1)
        self.frame_label = QtWidgets.QLabel()
        row.addWidget(self.frame_label)
        lay.addLayout(row)
        self.setCentralWidget(w)
        self.resize(900, 760)
        self._net_actor = None
        self._input_actor = None
        self.last_topology = None
        self._show_input()
        self.timer = QtCore.QTimer(self)
        self.timer.timeout.connect(self.tick)
        self.timer.start(interval_ms)

    # ------------------------------------------------------------ frames
    @property
    def signals(self) -> int:
        try:
            return self.model.n_signals_
        except Exception:
            return 0

    def set_frame(self, k: int) -> None:
        """Signals come from frame ``k`` from now on (the network carries on)."""
        if k == self.source.index:
            return
        self.source.set_frame(int(k))
        self.frame_start = self.signals
        if self.slider.value() != k:
            self.slider.blockSignals(True)
            self.slider.setValue(int(k))
            self.slider.blockSignals(False)
        self._show_input()
        if self._net_actor is not None:
            self.redraw()

    def _toggle_play(self, on: bool) -> None:
        self.playing = bool(on)
        self.play_button.setText("Pause" if on else "Play")
        self.frame_start = self.signals

    def _show_input(self) -> None:
        X = self.source.frame.sample(6000, np.random.default_rng(0))[0][:, :3]
        if self._input_actor is not None:
            self.plotter.remove_actor(self._input_actor, render=False)
        self._input_actor = self.plotter.add_points(pv.PolyData(X), color="#b0b0b0",
                                                    point_size=2, opacity=0.35,
                                                    reset_camera=False, render=False)
        self.frame_label.setText(f"{self.source.index + 1} / {len(self.source)}")

    # ------------------------------------------------------------ running
    def tick(self) -> None:
        if self.playing and self.signals - self.frame_start >= self.per_frame:
            self.set_frame((self.source.index + 1) % len(self.source))
        feed(self.model, self.source, self.per_tick, self.rng)
        self.redraw()

    def redraw(self) -> None:
        m = self.model
        snap = m.snapshot()
        P = snap.positions[:, :3].astype(np.float32)
        tris = orient_triangles(snap.triangles)[0] if len(snap.triangles) else snap.triangles
        topo = analyse(snap.n_units, snap.edges, tris, self.params.dim)
        self.last_topology = topo
        mesh = pv.PolyData(P)
        if len(snap.triangles):
            mesh.faces = np.hstack([np.full((len(snap.triangles), 1), 3),
                                    snap.triangles]).astype(np.int64).ravel()
        if len(snap.edges):
            mesh.lines = np.hstack([np.full((len(snap.edges), 1), 2),
                                    snap.edges]).astype(np.int64).ravel()
        mesh.point_data["rgb"] = (_STATE_RGB[snap.states] * 255).astype(np.uint8)
        first = self._net_actor is None
        if self._net_actor is not None:
            self.plotter.remove_actor(self._net_actor, render=False)
        self._net_actor = self.plotter.add_mesh(mesh, scalars="rgb", rgb=True, show_edges=True,
                                                edge_color="#404040", point_size=5,
                                                render_points_as_spheres=False,
                                                reset_camera=False, render=False)
        if first:
            self.plotter.reset_camera(render=False)
        self.plotter.render()
        self.banner.setText(self.banner_text(snap, topo))

    def banner_text(self, snap, topo) -> str:
        ref = self.source.frame.reference
        n_stable = int(np.isin(snap.states, [UnitState.PATCH]).sum())
        # as in soam track: a unit that has not won since the frame changed is stranded
        unvisited = int((snap.last_win <= self.frame_start).sum()) if self.frame_start else 0
        stable = snap.n_units > 0 and n_stable == snap.n_units and unvisited == 0
        state = ("all units stable" if stable else
                 f"{snap.n_units - n_stable} units not stable" if n_stable < snap.n_units else
                 f"{unvisited} units not yet reached by this frame")
        same = bool(stable and ref is not None and homeomorphic(topo, ref))
        colour = "#1a7f37" if same else "#9a6700" if not stable else "#cf222e"
        refs = "" if ref is None else (f" &nbsp;·&nbsp; frame: χ = {ref.euler}, "
                                      f"{ref.n_components} component(s)")
        verdict = "matches the frame" if same else "settling" if not stable else "differs"
        return (f"<b>frame {self.source.index + 1}/{len(self.source)}</b> &nbsp;·&nbsp; "
                f"network: <b>χ = {topo.euler}</b>, {topo.n_components} component(s), "
                f"{snap.n_units} units{refs} &nbsp;·&nbsp; {state} &nbsp;·&nbsp; "
                f"<span style='color:{colour}'><b>{verdict}</b></span> &nbsp;·&nbsp; "
                f"{snap.signals:,} signals")

    def closeEvent(self, event):
        self.timer.stop()
        self.plotter.close()
        super().closeEvent(event)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="SOAM tracking a built-in morph")
    ap.add_argument("--morph", default="torus-fill")
    ap.add_argument("--input", default="sphere", help="for --morph rigid")
    ap.add_argument("--frames", type=int)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--signals-per-frame", type=int, default=300_000)
    a = ap.parse_args(argv)
    base = load_input(a.input) if a.morph == "rigid" else None
    src = make_morph(a.morph, base, frames=a.frames)
    app = QtWidgets.QApplication.instance() or QtWidgets.QApplication(sys.argv)
    w = TrackWindow(src, seed=a.seed, signals_per_frame=a.signals_per_frame)
    w.show()
    return app.exec_()


if __name__ == "__main__":
    sys.exit(main())
