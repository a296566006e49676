"""The main window: composition and wiring only.

The window's parts live in mixins: actions.py (actions, toolbar, menus),
tabs.py (Summary and Display tabs), status.py (status bar, banner, summary
numbers), recording.py (screenshots, movies and other exports), dialogs.py
(errors, help).

Data flow: the :class:`~soam_viewer.controller.RunWorker` publishes the newest
Frame; a GUI timer (``ViewSettings.max_fps``) pulls it and hands it to the
scene, the chart, the status bar and the summary.  Parameters flow the
other way: ParamsPanel -> RunController -> worker (applied at the next batch).
"""

from __future__ import annotations

import random
import time
import traceback

from qtpy import QtCore, QtWidgets

import soam_core as sc

from . import _assets
from ._cputime import DrawClock
from ._polydata import projection_modes
from .actions import INPUT_FILTER, SHORTCUTS, ActionsMixin
from .controller import MAX_SPEED, Frame, RunController
from .dialogs import DialogsMixin, guarded as _guarded
from .export import MovieRecorder
from .panels.inspector import InspectorPanel
from .panels.params_panel import ParamsPanel
from .panels.stats_panel import StatsPanel
from .recording import ExportsMixin
from .replay import TimelineMixin
from .scene import SceneView, accept_local_file_drag, take_dropped_file
from .status import StatusMixin
from .style import ViewSettings
from .tabs import TabsMixin
from .tracking_mode import TrackingMixin
from .wheel import WheelGuard, guard_wheel

__all__ = ["MainWindow", "SHORTCUTS"]

#: what a snapshot costs the worker per unit (7.1 ms at 3,600 units, with triangles)
SNAPSHOT_S_PER_UNIT = 2e-6


class MainWindow(ActionsMixin, TabsMixin, StatusMixin, ExportsMixin, DialogsMixin,
                 TimelineMixin, TrackingMixin, QtWidgets.QMainWindow):
    """SOAM Explorer.  ``MainWindow(input_spec)`` opens ready to play."""

    def __init__(self, input_spec: str | None = None, *, params: sc.SOAMParams | None = None,
                 seed: int = 0, speed: int = 500, budget: int | None = 3_000_000,
                 dim: int | None = None, autoplay: bool = True,
                 settings: ViewSettings | None = None, parent=None):
        super().__init__(parent)
        self.settings = settings or ViewSettings()
        self.setWindowTitle("SOAM Explorer")
        self.setAcceptDrops(True)
        self.errors: list[str] = []
        self.error_box: QtWidgets.QMessageBox | None = None
        self._drawn: Frame | None = None
        self._topology = None  # (signals, Topology) last known
        self._last_chart = 0.0
        # flat-out pacing: drawing CPU time (the GUI thread + the software rasterizer's
        # threads, if any) and wall time at the last drawn frame
        self._draw_clock = DrawClock()
        self._draw_mark = (0.0, 0.0)
        self._closing = False
        self._draw_failed = False  # a drawing error was reported (once)
        self._last_keyframe_t = 0.0
        self.recorder: MovieRecorder | None = None

        self.controller = RunController(params or sc.preset("default"), self)
        c = self.controller
        c.seed, c.speed, c.budget = int(seed), int(speed), budget

        # ---- central: banner + 3D view
        self.scene = SceneView(self.settings, self)
        for key in ("q", "b", "C"):  # pyvista: quit, box zoom, cell picking
            self.scene.plotter.clear_events_for_key(key)
        self.banner = QtWidgets.QLabel("")
        self.banner.setObjectName("banner")
        self.banner.setWordWrap(True)
        self.banner.setVisible(False)
        central = QtWidgets.QWidget()
        v = QtWidgets.QVBoxLayout(central)
        v.setContentsMargins(0, 0, 0, 0)
        v.setSpacing(0)
        # the banner, and beside it the one-click remedy of a failed run
        self.remedy_button = QtWidgets.QPushButton("")
        self.remedy_button.setObjectName("remedy_button")
        self.remedy_button.setVisible(False)
        self.remedy_button.clicked.connect(self._on_remedy_clicked)
        bar = QtWidgets.QHBoxLayout()
        bar.setContentsMargins(0, 0, 0, 0)
        bar.setSpacing(0)
        bar.addWidget(self.banner, 1)
        bar.addWidget(self.remedy_button)
        v.addLayout(bar)
        v.addWidget(self.scene, 1)
        self._timeline_layout = v
        self.setCentralWidget(central)

        # ---- docks
        self.params_panel = ParamsPanel(c.params)
        scroll = QtWidgets.QScrollArea()
        scroll.setWidget(self.params_panel)
        scroll.setWidgetResizable(True)
        self.params_dock = self._dock("Parameters", scroll, QtCore.Qt.RightDockWidgetArea)
        self.inspector = InspectorPanel()
        self.summary = self._build_summary()
        self.display = self._build_display()
        tabs = QtWidgets.QTabWidget()
        for widget, label in ((self.summary, "Summary"), (self.inspector, "Inspector"),
                              (self.display, "Display")):
            sa = QtWidgets.QScrollArea()
            sa.setWidget(widget)
            sa.setWidgetResizable(True)
            sa.setFrameShape(QtWidgets.QFrame.NoFrame)
            sa.setHorizontalScrollBarPolicy(QtCore.Qt.ScrollBarAsNeeded)
            tabs.addTab(sa, label)
        self.side_tabs = tabs
        self.chart = StatsPanel(self.settings.chart_max_samples)
        self.chart_dock = self._dock("Units per state (Fig. 11)", self.chart,
                                     QtCore.Qt.BottomDockWidgetArea)
        self.info_dock = self._dock("Run", tabs, QtCore.Qt.BottomDockWidgetArea)
        self.splitDockWidget(self.chart_dock, self.info_dock, QtCore.Qt.Horizontal)
        self.setCorner(QtCore.Qt.BottomRightCorner, QtCore.Qt.RightDockWidgetArea)
        self.resizeDocks([self.params_dock], [340], QtCore.Qt.Horizontal)
        self.resizeDocks([self.chart_dock, self.info_dock], [540, 400], QtCore.Qt.Horizontal)
        self.resizeDocks([self.chart_dock], [270], QtCore.Qt.Vertical)

        self._timeline_layout.addWidget(self._build_tracking_bar())
        self._timeline_layout.addWidget(self._build_timeline())

        # ---- actions, toolbar, menus, status bar
        self._build_actions()
        self._build_toolbar()
        self._build_menus()
        self._build_status()

        # the wheel changes values only on focused controls (it scrolls the panels)
        self._wheel_guard = WheelGuard(self)
        guard_wheel(self, self._wheel_guard)

        # ---- wiring
        c.source_loaded.connect(self._on_source_loaded)
        c.load_failed.connect(lambda msg: self.show_error("Cannot open the input", msg))
        c.run_started.connect(self._on_run_started)
        c.run_started.connect(self._on_tracking_run_started)
        c.run_finished.connect(self._on_run_finished)
        c.run_failed.connect(self._on_run_failed)
        c.playing_changed.connect(self._on_playing_changed)
        c.loading_changed.connect(self._on_loading_changed)
        self.params_panel.params_changed.connect(self._on_params_changed)
        self.params_panel.refused.connect(lambda m: self.statusBar().showMessage(
            "Refused: " + m, 6000))
        self.scene.unit_picked.connect(self._on_unit_picked)
        self.scene.file_dropped.connect(self.open_input)
        self.scene.recording_failed.connect(self._on_recording_failed)
        self.timer = QtCore.QTimer(self)
        self.timer.setInterval(max(1, int(1000 / self.settings.max_fps)))
        self.timer.timeout.connect(self._on_frame_tick)
        self.timer.start()

        self.resize(1400, 900)
        self.open_input(input_spec or _assets.default_input(), dim=dim, autoplay=autoplay)

    # ================================================================== building
    def _dock(self, title, widget, area):
        d = QtWidgets.QDockWidget(title, self)
        d.setObjectName(title)
        d.setWidget(widget)
        d.setFeatures(QtWidgets.QDockWidget.DockWidgetMovable |
                      QtWidgets.QDockWidget.DockWidgetFloatable)
        self.addDockWidget(area, d)
        return d

    # ================================================================== inputs
    def open_input(self, spec: str, dim: int | None = None, sampling: str | None = None,
                   autoplay: bool = True) -> None:
        """Load a file or shape name in the background; errors show a dialog."""
        self.statusBar().showMessage(f"Loading {spec} …")
        self.controller.load(spec, dim=dim, sampling=sampling or "vertices", autoplay=autoplay)

    def _on_loading_changed(self, loading: bool) -> None:
        """While an input loads (meshes take seconds), say so with a busy bar and
        disable what would act on the old network or on nothing yet."""
        if loading:
            QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.BusyCursor)
        else:
            QtWidgets.QApplication.restoreOverrideCursor()
        self.loading_bar.setVisible(loading)
        for k in ("play", "step", "reset", "record", "save_network", "save_report"):
            self.actions_[k].setEnabled(not loading)
        for wdg in (self.params_panel, self.dim_box, self.sampling_box, self.seed_box,
                    self.timeline):
            wdg.setEnabled(not loading)
        if not loading:  # the sampling box is enabled for meshes only (source_loaded)
            src = self.controller.source
            self.sampling_box.setEnabled(bool(src is not None and src.faces is not None
                                              and src.ambient_dim == 3))

    def _on_source_loaded(self, src) -> None:
        c = self.controller
        self.statusBar().showMessage(f"Loaded {src.name}", 4000)
        self.setWindowTitle(f"SOAM Explorer — {src.name}")
        modes = projection_modes(src.ambient_dim)
        self.projection_box.clear()
        self.projection_box.addItems(modes)
        self.projection_box.setEnabled(len(modes) > 1)
        self.scene.set_source(src, modes[0])
        self._on_tracking_source(src)
        up = self.auto_up_axis()
        if up != self.scene.up_axis or up == "y":
            self.scene.set_up_axis(up)
        self.dim_box.setCurrentIndex(self.dim_box.findData(c.params.dim))
        self.dim_box.model().item(1).setEnabled(src.ambient_dim > 2)
        is_mesh = src.faces is not None and src.ambient_dim == 3
        self.sampling_box.setEnabled(is_mesh)
        self.sampling_box.setCurrentIndex(self.sampling_box.findData(c.sampling))
        self.params_panel.set_params(c.params, emit=False)
        ref = src.reference
        self.summary_fields["input"].setText(f"{src.name}" + (f"  ({src.n_points:,} points)"
                                                              if src.n_points else ""))
        self.summary_fields["space"].setText(f"R^{src.ambient_dim}, k = {c.params.dim}")
        if ref is not None:
            g = ref.genus
            self.summary_fields["reference"].setText(
                f"χ = {ref.euler}, {'orientable' if ref.orientable else 'non-orientable'}"
                + (f", genus {g}" if g is not None and c.params.dim == 2 else ""))
        else:
            self.summary_fields["reference"].setText("unknown (point cloud)")

    @_guarded("Cannot open the input")
    def _on_open_triggered(self, checked=False):
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open input", "", INPUT_FILTER)
        if path:
            self.open_input(path)

    def dragEnterEvent(self, ev):  # noqa: N802
        accept_local_file_drag(ev)

    def dropEvent(self, ev):  # noqa: N802
        path = take_dropped_file(ev)
        if path:
            self.open_input(path)

    # ================================================================== run control
    def toggle_play(self, checked=False):
        self.controller.toggle()

    def step(self, checked=False):
        """One batch, then pause; a keyframe being shown gives way to the live network."""
        self.go_live()
        self.controller.step()

    def reset(self, checked=False):
        self.controller.reset(autoplay=self.controller.playing)

    def _on_random_seed_clicked(self):
        self.seed_box.setValue(random.randrange(0, 2**31 - 1))
        self.reset()

    def _on_dim_activated(self, i):
        d = self.dim_box.itemData(i)
        src = self.controller.source
        if src is not None and d >= src.ambient_dim:
            self.show_error("Dimension", f"a {d}-manifold does not fit in R^{src.ambient_dim}")
            self.dim_box.setCurrentIndex(self.dim_box.findData(self.controller.params.dim))
            return
        p = self.controller.params.replace(dim=d)
        self.params_panel.set_params(p, emit=False)
        self.controller.set_params(p)  # dim changed: resets
        if src is not None:
            self.summary_fields["space"].setText(f"R^{src.ambient_dim}, k = {d}")

    def _on_sampling_activated(self, i):
        spec = self.controller.spec
        if spec:
            self.open_input(spec, dim=self.controller.params.dim,
                            sampling=self.sampling_box.itemData(i))

    def _on_params_changed(self, p):
        was_done = self.controller.result is not None
        self.controller.set_params(p)
        if was_done and p.dim == self.controller.params.dim:
            self.banner.setVisible(False)
            self.controller.play()  # the network was finished: let it adapt


    def _on_run_started(self, run_id):
        """A new network: nothing of the old one stays on screen, even while paused."""
        self._drawn = None
        self._topology = None
        self.chart.clear()
        self._clear_timeline()
        self.banner.setVisible(False)
        self.remedy_button.setVisible(False)
        self.scene.clear_network()
        self.inspector.show_unit(None, -1)
        self._clear_numbers()
        self._update_state_label()

    # ================================================================== frames
    def _flat_out(self) -> bool:
        c = self.controller
        return c.speed == MAX_SPEED and c.playing

    def _may_draw(self, now: float) -> bool:
        """While the core runs flat out, draw only if the CPU time spent drawing since
        the previous drawn frame (the GUI thread's render, compositing, chart and
        widgets, plus llvmpipe's rasterizer threads) is within ``flat_out_cpu_share``
        of the wall time, and at most ``flat_out_fps``."""
        if not self._flat_out():
            return True
        cpu0, t0 = self._draw_mark
        elapsed = now - t0
        if elapsed < 1.0 / max(0.1, self.settings.flat_out_fps):
            return False
        share = self.settings.flat_out_cpu_share
        return share >= 1 or self._draw_clock.clock() - cpu0 <= share * elapsed

    def _keyframe_interval(self) -> float:
        """Seconds between the flat-out timeline snapshots (see ViewSettings)."""
        s = self.settings
        n = self._drawn.snapshot.n_units if self._drawn is not None else 0
        return max(s.timeline_flat_out_s, n * SNAPSHOT_S_PER_UNIT
                   / max(1e-3, s.timeline_flat_out_share))

    def _on_frame_tick(self):
        c = self.controller
        samples = c.drain_samples()
        if samples:
            self.chart.append(samples)
        now = time.perf_counter()
        flat_out = self._flat_out()
        # the chart is redrawn ~7 times a second; flat out, only with a drawn frame
        # (or at least every 2 s), since its redraw counts in the GUI's CPU share
        chart_due = now - self._last_chart > (2.0 if flat_out else 0.15)
        if self.scrubbing:  # a keyframe is shown: the live frames wait
            if chart_due:
                self.chart.refresh()
                self._last_chart = now
            return
        if self._may_draw(now):
            f = c.take_latest()
        else:
            f = None
            if flat_out and now - self._last_keyframe_t >= self._keyframe_interval():
                # flat out, frames are drawn about once a second: take the newest
                # snapshot for the timeline alone, a few times a second
                k = c.take_latest()
                if k is not None and k is not self._drawn:
                    self._last_keyframe_t = now
                    self._record_keyframe(k)
        if f is None or f is self._drawn or self._closing or self.scene.projection is None:
            if chart_due:
                self.chart.refresh()
                self._last_chart = now
            return
        self._draw_mark = (self._draw_clock.clock(), now)
        self._drawn = f
        if f.topology is not None:
            self._topology = (f.snapshot.signals, f.topology)
        self._update_tracking(f)  # before drawing: the caption goes into a movie frame
        try:
            self.scene.show_frame(f)
        except Exception as e:  # the numbers below must not go stale with the picture
            if not self._draw_failed:
                self._draw_failed = True
                self.show_error("Drawing failed", f"{type(e).__name__}: {e}",
                                traceback.format_exc())
        if flat_out or now - self._last_chart > 0.15:
            self.chart.refresh()
            self._last_chart = now
        self._update_numbers(f)
        self._last_keyframe_t = now
        self._record_keyframe(f)
        if self.recorder is not None:
            self.status_fields["rec"].setText(f"● REC {self.recorder.frames} frames")
        if self.scene.selected >= 0:
            self.inspector.show_unit(f, self.scene.selected)
            if f.link_types is None and not c.playing:
                c.request_details()

    def _on_unit_picked(self, i):
        self.inspector.show_unit(self.scene.frame, i)
        if i >= 0:
            self.side_tabs.setCurrentIndex(1)
            f = self.scene.frame
            if f is not None and f.link_types is None:
                self.controller.request_details()

    # ================================================================== closing
    def closeEvent(self, ev):  # noqa: N802
        """Stop the worker before the render window goes (VIEWER_NOTES pitfall 8)."""
        self._closing = True
        self.timer.stop()
        try:
            self.stop_recording()
            for rec in list(self._encoding):  # GIFs still encoding: let them finish
                rec.wait(120)
        except Exception as e:  # the movie is lost, the app still closes cleanly
            self.errors.append(str(e))
        self.controller.shutdown()
        self.scene.close_scene()
        super().closeEvent(ev)
