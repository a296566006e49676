"""The main window: composition and wiring only.

Data flow: the :class:`~soam_viewer.controller.RunWorker` publishes the newest
Frame; a GUI timer (``ViewSettings.max_fps``) pulls it and hands it to the
scene, the chart, the status bar and the summary.  Parameters flow the
other way: ParamsPanel -> RunController -> worker (applied at the next batch).
"""

from __future__ import annotations

import functools
import json
import random
import time
import traceback
from pathlib import Path

from qtpy import QtCore, QtGui, QtWidgets

import soam_core as sc
from soam_core.export import ExportError, atomic_write_text
from soam_core.io import INPUT_EXTENSIONS
from soam_core.runner import topology_text

from . import _assets, session
from ._cputime import DrawClock
from ._polydata import projection_modes
from .controller import MAX_SPEED, SPEEDS, Frame, RunController
from .export import MovieRecorder, save_network_file, write_png, write_qimage
from .panels.inspector import InspectorPanel
from .panels.params_panel import ParamsPanel
from .panels.stats_panel import StatsPanel
from .scene import SceneView, accept_local_file_drag, take_dropped_file
from .style import ViewSettings

__all__ = ["MainWindow", "SHORTCUTS"]

#: App shortcuts (QActions on the window).  Plain letters pyvista/VTK use in the
#: 3D view (q b v w s r f e p j t 3 C + -) are avoided.
SHORTCUTS = {
    "play": "Space", "step": "N", "reset": "Ctrl+R", "open": "Ctrl+O",
    "save_network": "Ctrl+S", "screenshot": "Ctrl+P", "screenshot_window": "Ctrl+Shift+P",
    "record": "Ctrl+M", "reset_camera": "Ctrl+0", "view_x": "Ctrl+1", "view_y": "Ctrl+2",
    "view_z": "Ctrl+3", "view_iso": "Ctrl+4", "toggle_faces": "Ctrl+T",
    "toggle_input": "Ctrl+I", "help": "F1", "quit": "Ctrl+Q",
}

_INPUT_FILTER = ("Inputs (" + " ".join("*" + e for e in INPUT_EXTENSIONS) + ");;"
                 "Meshes (*.ply *.obj *.off *.stl);;Point clouds (*.xyz *.txt *.csv *.npy);;"
                 "All files (*)")


def _guarded(title: str):
    """Decorator: an exception in a GUI action shows a dialog instead of escaping."""
    def deco(fn):
        @functools.wraps(fn)
        def wrapper(self, *a, **kw):
            try:
                return fn(self, *a, **kw)
            except (ExportError, sc.ParameterError, sc.InputError, OSError, ValueError) as e:
                self.show_error(title, str(e))
            except Exception as e:  # pragma: no cover - unexpected
                self.show_error(title, f"{type(e).__name__}: {e}", traceback.format_exc())
            return None
        return wrapper
    return deco


class MainWindow(QtWidgets.QMainWindow):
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
        v.addWidget(self.banner)
        v.addWidget(self.scene, 1)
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
            sa.setHorizontalScrollBarPolicy(QtCore.Qt.ScrollBarAlwaysOff)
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

        # ---- actions, toolbar, menus, status bar
        self._build_actions()
        self._build_toolbar()
        self._build_menus()
        self._build_status()

        # ---- wiring
        c.source_loaded.connect(self._on_source_loaded)
        c.load_failed.connect(lambda msg: self.show_error("Cannot open the input", msg))
        c.run_started.connect(self._on_run_started)
        c.run_finished.connect(self._on_run_finished)
        c.run_failed.connect(self._on_run_failed)
        c.playing_changed.connect(self._on_playing_changed)
        c.loading_changed.connect(self._on_loading_changed)
        self.params_panel.params_changed.connect(self._on_params_changed)
        self.params_panel.refused.connect(lambda m: self.statusBar().showMessage(
            "Refused: " + m, 6000))
        self.scene.unit_picked.connect(self._on_unit_picked)
        self.scene.file_dropped.connect(self.open_input)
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

    def _build_summary(self):
        w = QtWidgets.QWidget()
        grid = QtWidgets.QGridLayout(w)
        grid.setVerticalSpacing(3)
        grid.setHorizontalSpacing(8)
        self.summary_fields = {}
        items = (("input", "Input"), ("space", "Space, k"), ("reference", "Input topology"),
                 ("signals", "Signals"), ("units", "Units"), ("edges", "Edges / tri."),
                 ("rate", "Signals/s"), ("stable", "Stable"),
                 ("euler", "χ (Euler)"), ("orientable", "Orientable"), ("genus", "Genus"),
                 ("converged", "Converged"), ("homeomorphic", "Homeomorphic"))
        wide = {"input", "reference"}
        r = col = 0
        for key, label in items:
            lab = QtWidgets.QLabel("–")
            lab.setObjectName(f"summary_{key}")
            lab.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
            name = QtWidgets.QLabel(label)
            name.setStyleSheet("color: #555;")
            if key in wide:
                if col:
                    r, col = r + 1, 0
                grid.addWidget(name, r, 0)
                grid.addWidget(lab, r, 1, 1, 3)
                r += 1
            else:
                grid.addWidget(name, r, 2 * col)
                grid.addWidget(lab, r, 2 * col + 1)
                col ^= 1
                if col == 0:
                    r += 1
            self.summary_fields[key] = lab
        grid.setRowStretch(r + 1, 1)
        grid.setColumnStretch(1, 1)
        grid.setColumnStretch(3, 1)
        return w

    def _build_display(self):
        w = QtWidgets.QWidget()
        form = QtWidgets.QFormLayout(w)
        s = self.settings
        self.layer_boxes = {}
        for key, label in (("units", "Units (state colours)"), ("edges", "Edges"),
                           ("faces", "Triangles"), ("input", "Input points")):
            b = QtWidgets.QCheckBox(label)
            b.setObjectName(f"show_{key}")
            b.setChecked(getattr(s, "show_" + key))
            b.toggled.connect(functools.partial(self.scene.set_visible, key))
            form.addRow(b)
            self.layer_boxes[key] = b
        leg = QtWidgets.QCheckBox("Legend")
        leg.setChecked(s.show_legend)
        leg.toggled.connect(self.scene.set_legend_visible)
        form.addRow(leg)
        sph = QtWidgets.QCheckBox("Units as spheres (slower on software GL)")
        sph.setChecked(s.points_as_spheres)
        sph.toggled.connect(self.scene.set_points_as_spheres)
        form.addRow(sph)
        lod = QtWidgets.QSpinBox()
        lod.setObjectName("fast_draw_units")
        lod.setRange(0, 10_000_000)
        lod.setSingleStep(500)
        lod.setSpecialValueText("never")
        lod.setValue(s.fast_draw_units)
        lod.setToolTip("Above this many units, draw units as flat points and edges 1 px wide "
                       "(much faster on software OpenGL); 'never' keeps full detail")
        lod.valueChanged.connect(self.scene.set_fast_draw_units)
        form.addRow("Fast drawing above (units)", lod)
        self.opacity_slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.opacity_slider.setObjectName("face_opacity")
        self.opacity_slider.setRange(5, 100)
        self.opacity_slider.setValue(int(round(100 * s.face_opacity)))
        self.opacity_slider.valueChanged.connect(lambda v: self.scene.set_face_opacity(v / 100))
        form.addRow("Triangle opacity", self.opacity_slider)
        ps = QtWidgets.QDoubleSpinBox()
        ps.setRange(1, 40)
        ps.setValue(s.point_size)
        ps.valueChanged.connect(self.scene.set_point_size)
        form.addRow("Unit size (px)", ps)
        self.projection_box = QtWidgets.QComboBox()
        self.projection_box.setObjectName("projection_box")
        self.projection_box.setToolTip("Inputs in R^d, d > 3, are shown through three chosen "
                                       "coordinates or their principal axes (PCA)")
        self.projection_box.activated.connect(
            lambda i: self.scene.set_projection(self.projection_box.itemText(i)))
        form.addRow("Projection to 3D", self.projection_box)
        cam = QtWidgets.QHBoxLayout()
        for label, name in (("Reset", None), ("+X", "+x"), ("−X", "-x"), ("+Y", "+y"),
                            ("+Z", "+z"), ("Iso", "iso")):
            b = QtWidgets.QPushButton(label)
            b.setFocusPolicy(QtCore.Qt.NoFocus)
            b.clicked.connect(self.scene.reset_camera if name is None
                              else functools.partial(self.scene.view, name))
            cam.addWidget(b)
        form.addRow("Camera", cam)
        return w

    def _action(self, text, slot, shortcut=None, tip=None, checkable=False):
        a = QtWidgets.QAction(text, self)
        if shortcut:
            a.setShortcut(QtGui.QKeySequence(shortcut))
            a.setShortcutContext(QtCore.Qt.WindowShortcut)
        if tip:
            a.setToolTip(tip)
            a.setStatusTip(tip)
        a.setCheckable(checkable)
        a.triggered.connect(slot)
        self.addAction(a)
        return a

    def _build_actions(self):
        S = SHORTCUTS
        A = self.actions_ = {}
        A["play"] = self._action("Play", self.toggle_play, S["play"], "Play / pause (Space)")
        A["step"] = self._action("Step", self.controller.step, S["step"],
                                 "Run one batch of `speed` signals, then pause (N)")
        A["reset"] = self._action("Reset", self.reset, S["reset"],
                                  "New network on the same input, with the seed (Ctrl+R)")
        A["open"] = self._action("Open…", self._on_open_triggered, S["open"],
                                 "Open a mesh or point cloud (Ctrl+O)")
        A["save_network"] = self._action("Save network…", self._on_save_network_triggered,
                                         S["save_network"], "PLY with state, OBJ or VTP")
        A["save_report"] = self._action("Save run report…", self._on_save_report_triggered)
        A["open_session"] = self._action("Open session…", lambda: session.open_session_dialog(
            self), tip="Continue a saved run (a soam run --checkpoint file works too)")
        A["save_session"] = self._action("Save session…", lambda: session.save_session_dialog(
            self), tip="Save the whole run, to continue it later (Open session, soam run --resume)")
        A["load_params"] = self._action("Load parameters…", self._on_load_params_triggered)
        A["save_params"] = self._action("Save parameters…", self._on_save_params_triggered)
        A["screenshot"] = self._action("Screenshot of the 3D view…",
                                       self._on_screenshot_triggered, S["screenshot"])
        A["screenshot_window"] = self._action(
            "Screenshot of the window…", lambda: self._on_screenshot_triggered(whole=True),
            S["screenshot_window"])
        A["record"] = self._action("Record movie…", self._on_record_triggered, S["record"],
                                   "Start/stop recording the 3D view (MP4 or GIF)")
        A["chart_png"] = self._action("Export chart as PNG…", self._on_chart_png_triggered)
        A["chart_csv"] = self._action("Export chart as CSV…", self._on_chart_csv_triggered)
        A["quit"] = self._action("Quit", self.close, S["quit"])
        A["reset_camera"] = self._action("Reset camera", self.scene.reset_camera,
                                         S["reset_camera"])
        for key, name, label in (("view_x", "+x", "View along +X"),
                                 ("view_y", "+y", "View along +Y"),
                                 ("view_z", "+z", "View along +Z"),
                                 ("view_iso", "iso", "Isometric view")):
            A[key] = self._action(label, functools.partial(self.scene.view, name), S[key])
        A["toggle_faces"] = self._action("Triangles", lambda on: self.layer_boxes[
            "faces"].setChecked(on), S["toggle_faces"], checkable=True)
        A["toggle_faces"].setChecked(self.settings.show_faces)
        A["toggle_input"] = self._action("Input points", lambda on: self.layer_boxes[
            "input"].setChecked(on), S["toggle_input"], checkable=True)
        A["toggle_input"].setChecked(self.settings.show_input)
        self.layer_boxes["faces"].toggled.connect(A["toggle_faces"].setChecked)
        self.layer_boxes["input"].toggled.connect(A["toggle_input"].setChecked)
        A["help"] = self._action("Shortcuts…", self.show_help, S["help"])

    def _build_toolbar(self):
        tb = self.addToolBar("Run")
        tb.setObjectName("run_toolbar")
        tb.setMovable(False)
        st = self.style()
        self.play_button = QtWidgets.QToolButton()
        self.play_button.setObjectName("play_button")
        self.play_button.setDefaultAction(self.actions_["play"])
        self.play_button.setToolButtonStyle(QtCore.Qt.ToolButtonTextBesideIcon)
        self.play_button.setMinimumWidth(78)
        tb.addWidget(self.play_button)
        self.actions_["step"].setIcon(st.standardIcon(QtWidgets.QStyle.SP_MediaSeekForward))
        self.actions_["reset"].setIcon(st.standardIcon(QtWidgets.QStyle.SP_BrowserReload))
        for k in ("step", "reset"):
            b = QtWidgets.QToolButton()
            b.setDefaultAction(self.actions_[k])
            b.setToolButtonStyle(QtCore.Qt.ToolButtonTextBesideIcon)
            b.setObjectName(f"{k}_button")
            tb.addWidget(b)
        tb.addSeparator()
        tb.addWidget(QtWidgets.QLabel(" Seed "))
        self.seed_box = QtWidgets.QSpinBox()
        self.seed_box.setObjectName("seed_box")
        self.seed_box.setRange(0, 2**31 - 1)
        self.seed_box.setValue(self.controller.seed)
        self.seed_box.setToolTip("Seed of the signals; applies at Reset")
        self.seed_box.valueChanged.connect(self.controller.set_seed)
        tb.addWidget(self.seed_box)
        dice = QtWidgets.QToolButton()
        dice.setText("Random")
        dice.setToolTip("Random seed, then reset")
        dice.clicked.connect(self._on_random_seed_clicked)
        tb.addWidget(dice)
        tb.addWidget(QtWidgets.QLabel("  Speed "))
        self.speed_box = QtWidgets.QComboBox()
        self.speed_box.setObjectName("speed_box")
        self.speed_box.setToolTip("Signals per drawn frame (max: as fast as the core runs)")
        for s in SPEEDS:
            self.speed_box.addItem("max" if s == MAX_SPEED else f"{s:,}/frame", s)
        i = self.speed_box.findData(self.controller.speed)
        if i < 0:
            self.speed_box.addItem(f"{self.controller.speed:,}/frame", self.controller.speed)
            i = self.speed_box.count() - 1
        self.speed_box.setCurrentIndex(i)
        self.speed_box.currentIndexChanged.connect(
            lambda i: self.controller.set_speed(self.speed_box.itemData(i)))
        tb.addWidget(self.speed_box)
        tb.addWidget(QtWidgets.QLabel("  Budget "))
        self.budget_box = QtWidgets.QSpinBox()
        self.budget_box.setObjectName("budget_box")
        self.budget_box.setRange(0, 2_000_000_000)
        self.budget_box.setSingleStep(100_000)
        self.budget_box.setSpecialValueText("unlimited")
        self.budget_box.setGroupSeparatorShown(True)
        self.budget_box.setValue(self.controller.budget or 0)
        self.budget_box.setToolTip("Stop after this many signals (0 = unlimited)")
        self.budget_box.valueChanged.connect(lambda v: self.controller.set_budget(v or None))
        tb.addWidget(self.budget_box)
        tb.addSeparator()
        tb.addWidget(QtWidgets.QLabel(" Dimension "))
        self.dim_box = QtWidgets.QComboBox()
        self.dim_box.setObjectName("dim_box")
        self.dim_box.addItem("1: curve", 1)
        self.dim_box.addItem("2: surface", 2)
        self.dim_box.setToolTip("Manifold dimension the network assumes (resets the run)")
        self.dim_box.activated.connect(self._on_dim_activated)
        tb.addWidget(self.dim_box)
        tb.addWidget(QtWidgets.QLabel("  Sampling "))
        self.sampling_box = QtWidgets.QComboBox()
        self.sampling_box.setObjectName("sampling_box")
        self.sampling_box.addItem("mesh vertices", "vertices")
        self.sampling_box.addItem("on the surface", "surface")
        self.sampling_box.setToolTip("Meshes: draw signals from the vertices (the paper) or "
                                     "uniformly on the triangles")
        self.sampling_box.activated.connect(self._on_sampling_activated)
        tb.addWidget(self.sampling_box)
        tb.addSeparator()
        rec = QtWidgets.QToolButton()
        rec.setDefaultAction(self.actions_["record"])
        tb.addWidget(rec)
        shot = QtWidgets.QToolButton()
        shot.setDefaultAction(self.actions_["screenshot"])
        shot.setText("Screenshot")
        tb.addWidget(shot)
        for w in tb.findChildren(QtWidgets.QToolButton):
            w.setFocusPolicy(QtCore.Qt.NoFocus)

    def _build_menus(self):
        A = self.actions_
        mb = self.menuBar()
        m = mb.addMenu("&File")
        m.addAction(A["open"])
        m.addActions([A["open_session"], A["save_session"]])
        m.addSeparator()
        for k in ("save_network", "save_report", "screenshot", "screenshot_window", "record",
                  "chart_png", "chart_csv"):
            m.addAction(A[k])
        m.addSeparator()
        m.addAction(A["load_params"])
        m.addAction(A["save_params"])
        m.addSeparator()
        m.addAction(A["quit"])
        self.samples_menu = mb.addMenu("&Samples")
        for name, (label, dim) in _assets.available_samples().items():
            a = self.samples_menu.addAction(label)
            a.setData(str(_assets.asset_path(name)))
            a.triggered.connect(functools.partial(self.open_input, str(_assets.asset_path(name)),
                                                  dim=dim))
        self.samples_menu.addSeparator()
        for name, spec in sc.SHAPES.items():
            a = self.samples_menu.addAction(f"Built-in: {name} — {spec.description}")
            a.triggered.connect(functools.partial(self.open_input, name, dim=None))
        m = mb.addMenu("&Run")
        for k in ("play", "step", "reset"):
            m.addAction(A[k])
        m = mb.addMenu("&View")
        for k in ("reset_camera", "view_x", "view_y", "view_z", "view_iso"):
            m.addAction(A[k])
        m.addSeparator()
        m.addAction(A["toggle_faces"])
        m.addAction(A["toggle_input"])
        m = mb.addMenu("&Help")
        m.addAction(A["help"])

    def _build_status(self):
        sb = self.statusBar()
        self.status_fields = {}
        for key, width in (("state", 150), ("signals", 130), ("units", 90), ("rate", 130),
                           ("stable", 100), ("topology", 230), ("rec", 110)):
            lab = QtWidgets.QLabel("")
            lab.setObjectName(f"status_{key}")
            lab.setMinimumWidth(width)
            sb.addPermanentWidget(lab)
            self.status_fields[key] = lab

    # ================================================================== inputs
    def open_input(self, spec: str, dim: int | None = None, sampling: str | None = None,
                   autoplay: bool = True) -> None:
        """Load a file or shape name in the background; errors show a dialog."""
        self.statusBar().showMessage(f"Loading {spec} …")
        self.controller.load(spec, dim=dim, sampling=sampling or "vertices", autoplay=autoplay)

    def _on_loading_changed(self, loading: bool) -> None:
        if loading:
            QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.BusyCursor)
        else:
            QtWidgets.QApplication.restoreOverrideCursor()

    def _on_source_loaded(self, src) -> None:
        c = self.controller
        self.statusBar().showMessage(f"Loaded {src.name}", 4000)
        self.setWindowTitle(f"SOAM Explorer — {src.name}")
        modes = projection_modes(src.ambient_dim)
        self.projection_box.clear()
        self.projection_box.addItems(modes)
        self.projection_box.setEnabled(len(modes) > 1)
        self.scene.set_source(src, modes[0])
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
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Open input", "", _INPUT_FILTER)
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

    def _on_playing_changed(self, playing: bool):
        a = self.actions_["play"]
        a.setText("Pause" if playing else "Play")
        a.setIcon(self.style().standardIcon(QtWidgets.QStyle.SP_MediaPause if playing
                                            else QtWidgets.QStyle.SP_MediaPlay))
        self._update_state_label()

    def _update_state_label(self):
        c = self.controller
        if c.worker is None:
            txt = "no input"
        elif c.result is not None:
            txt = "converged" if c.result.converged else "stopped (budget)"
        else:
            txt = "running" if c.playing else "paused"
        self.status_fields["state"].setText("● " + txt)

    def _on_run_started(self, run_id):
        self._drawn = None
        self._topology = None
        self.chart.clear()
        self.banner.setVisible(False)
        self.scene.clear_selection()
        self.inspector.show_unit(None, -1)
        self._update_state_label()

    def _on_run_finished(self, result):
        r = result.report()
        self._topology = (result.snapshot.signals, result.topology)
        topo = topology_text(r)  # χ, orientability, boundary loops if any, genus
        if r["converged"]:
            h = r["homeomorphic"]
            if h is True:
                txt, bg = (f"✔ Converged after {r['signals']:,} signals, {r['units']} units: "
                           f"{topo} — homeomorphic to the input."), "#1e7b34"
            elif h is False:
                ref = r["reference"]
                txt, bg = (f"Converged after {r['signals']:,} signals: {topo} — NOT "
                           f"homeomorphic to the input (input {topology_text(ref)})."), "#b36b00"
            else:
                txt, bg = (f"✔ Converged after {r['signals']:,} signals, {r['units']} units: "
                           f"{topo} (the input's own topology is unknown)."), "#1e7b34"
        else:
            why = (r.get("diagnosis") or {}).get("explanation", "")
            txt, bg = (f"Stopped after {r['signals']:,} signals without converging"
                       + (f": {why}" if why else ".")), "#7a2020"
        self.banner.setText(txt)
        self.banner.setStyleSheet(f"QLabel#banner {{ background: {bg}; color: white; "
                                  "font-weight: bold; padding: 6px; }")
        self.banner.setVisible(True)
        self.statusBar().showMessage(result.verdict(), 10000)
        self._update_state_label()

    def _on_run_failed(self, msg, tb):
        self.show_error("The run stopped", msg, tb)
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
        f = c.take_latest() if self._may_draw(now) else None
        if f is None or f is self._drawn or self._closing or self.scene.projection is None:
            if chart_due:
                self.chart.refresh()
                self._last_chart = now
            return
        self._draw_mark = (self._draw_clock.clock(), now)
        self._drawn = f
        if f.topology is not None:
            self._topology = (f.snapshot.signals, f.topology)
        self.scene.show_frame(f)
        if flat_out or now - self._last_chart > 0.15:
            self.chart.refresh()
            self._last_chart = now
        self._update_numbers(f)
        if self.recorder is not None:
            self.status_fields["rec"].setText(f"● REC {self.recorder.frames} frames")
        if self.scene.selected >= 0:
            self.inspector.show_unit(f, self.scene.selected)
            if f.link_types is None and not c.playing:
                c.request_details()

    def _update_numbers(self, f: Frame):
        s = f.snapshot
        F = self.summary_fields
        S = self.status_fields
        F["signals"].setText(f"{s.signals:,}")
        F["units"].setText(f"{s.n_units:,}")
        F["edges"].setText(f"{len(s.edges):,} / {len(s.triangles):,}")
        rate = f"{f.signals_per_s:,.0f}" if self.controller.playing else "–"
        F["rate"].setText(rate)
        F["stable"].setText(f"{100 * s.stable_fraction:.1f} %")
        S["signals"].setText(f"signals {s.signals:,}")
        S["units"].setText(f"units {s.n_units:,}")
        S["rate"].setText(f"{rate} signals/s")
        S["stable"].setText(f"stable {100 * s.stable_fraction:.0f} %")
        if self._topology is not None:
            sig, t = self._topology
            g = "–" if t.genus is None else str(t.genus)
            F["euler"].setText(str(t.euler))
            F["orientable"].setText("yes" if t.orientable else "no")
            F["genus"].setText(g)
            S["topology"].setText(f"χ {t.euler}, {'orientable' if t.orientable else 'non-or.'}"
                                  f", genus {g}")
        res = self.controller.result
        F["converged"].setText(
            "yes" if (res is not None and res.converged) else
            ("no (budget spent)" if res is not None else
             ("all units stable" if s.converged else "not yet")))
        if res is not None and res.converged:
            h = res.homeomorphic
            F["homeomorphic"].setText({True: "yes", False: "NO", None: "n/a"}[h])
        else:
            F["homeomorphic"].setText("–")

    def _on_unit_picked(self, i):
        self.inspector.show_unit(self.scene.frame, i)
        if i >= 0:
            self.side_tabs.setCurrentIndex(1)
            f = self.scene.frame
            if f is not None and f.link_types is None:
                self.controller.request_details()

    # ================================================================== exports
    def save_screenshot(self, path, whole: bool = False) -> Path:
        """Write a PNG of the 3D view (or of the whole window)."""
        if whole:
            write_qimage(path, self.grab())
        else:
            write_png(path, self.scene.screenshot())
        self.statusBar().showMessage(f"Saved {path}", 5000)
        return Path(path)

    def _ask_save(self, title, filt, default):
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, title, default, filt)
        return path or None

    @_guarded("Screenshot failed")
    def _on_screenshot_triggered(self, checked=False, whole=False):
        p = self._ask_save("Save screenshot", "PNG image (*.png)",
                           "soam_window.png" if whole else "soam_view.png")
        if p:
            if not p.lower().endswith(".png"):
                p += ".png"
            self.save_screenshot(p, whole=whole)

    def start_recording(self, path, fps: int = 30) -> MovieRecorder:
        if self.recorder is not None:
            self.stop_recording()
        rec = MovieRecorder(path, fps=fps)
        rec.start(self.scene.plotter)
        self.recorder = rec
        self.scene.recorder = rec
        self.actions_["record"].setText("Stop recording")
        self.status_fields["rec"].setText("● REC 0 frames")
        self.status_fields["rec"].setStyleSheet("color: #c00000; font-weight: bold;")
        return rec

    def stop_recording(self):
        rec, self.recorder = self.recorder, None
        self.scene.recorder = None
        self.actions_["record"].setText("Record movie…")
        self.status_fields["rec"].setText("")
        if rec is None:
            return None
        path = rec.close()
        if path:
            self.statusBar().showMessage(f"Saved {path} ({rec.frames} frames)", 6000)
        return path

    @_guarded("Movie recording failed")
    def _on_record_triggered(self, checked=False):
        if self.recorder is not None:
            self.stop_recording()
            return
        p = self._ask_save("Record movie", "MP4 video (*.mp4);;Animated GIF (*.gif)",
                           "soam_run.mp4")
        if p:
            if Path(p).suffix.lower() not in (".mp4", ".gif"):
                p += ".mp4"
            self.start_recording(p)

    def save_network(self, path) -> None:
        f = self.scene.frame
        if f is None:
            raise ExportError(f"{path}: there is no network yet")
        save_network_file(path, f.snapshot)
        self.statusBar().showMessage(f"Saved {path}", 5000)

    @_guarded("Saving the network failed")
    def _on_save_network_triggered(self, checked=False):
        p = self._ask_save("Save network", "PLY with state (*.ply);;Wavefront OBJ (*.obj);;"
                           "VTK PolyData (*.vtp)", "soam_network.ply")
        if p:
            if Path(p).suffix.lower() not in (".ply", ".obj", ".vtp"):
                p += ".ply"
            self.save_network(p)

    def run_report(self) -> dict:
        """The finished run's report, or a report of the run so far."""
        res = self.controller.result
        if res is not None:
            r = res.report()
            r["seed"] = self.controller.seed
            return r
        f = self._drawn
        src = self.controller.source
        r = {"input": src.describe() if src else None, "finished": False,
             "params": self.controller.params.to_dict(), "seed": self.controller.seed}
        if f is not None:
            s = f.snapshot
            r.update(signals=s.signals, units=s.n_units, edges=int(len(s.edges)),
                     triangles=int(len(s.triangles)), counts=s.counts_by_name(),
                     converged=bool(s.converged))
            if self._topology is not None:
                r["topology"] = {"at_signals": self._topology[0], **self._topology[1].to_dict()}
        return r

    def save_report(self, path) -> None:
        atomic_write_text(path, json.dumps(self.run_report(), indent=2, default=str) + "\n")

    @_guarded("Saving the report failed")
    def _on_save_report_triggered(self, checked=False):
        p = self._ask_save("Save run report", "JSON (*.json)", "soam_report.json")
        if p:
            self.save_report(p)

    @_guarded("Saving the parameters failed")
    def _on_save_params_triggered(self, checked=False):
        p = self._ask_save("Save parameters", "JSON (*.json)", "soam_params.json")
        if p:
            self.controller.params.to_json(p)

    def load_params(self, path) -> sc.SOAMParams:
        p = sc.SOAMParams.from_json(path)
        src = self.controller.source
        if src is not None and p.dim >= src.ambient_dim:
            p = p.replace(dim=self.controller.params.dim)
        self.params_panel.set_params(p, emit=False)
        self._on_params_changed(p)
        self.dim_box.setCurrentIndex(self.dim_box.findData(p.dim))
        return p

    @_guarded("Loading the parameters failed")
    def _on_load_params_triggered(self, checked=False):
        path, _ = QtWidgets.QFileDialog.getOpenFileName(self, "Load parameters", "",
                                                        "JSON (*.json);;All files (*)")
        if path:
            self.load_params(path)

    @_guarded("Chart export failed")
    def _on_chart_png_triggered(self, checked=False):
        p = self._ask_save("Export chart", "PNG image (*.png)", "soam_chart.png")
        if p:
            self.chart.export_png(p)

    @_guarded("Chart export failed")
    def _on_chart_csv_triggered(self, checked=False):
        p = self._ask_save("Export chart data", "CSV (*.csv)", "soam_chart.csv")
        if p:
            self.chart.export_csv(p)

    # ================================================================== errors, help
    def show_error(self, title: str, message: str, details: str | None = None) -> None:
        """A non-blocking dialog naming the problem; the window stays usable."""
        self.errors.append(message)
        self.statusBar().showMessage(f"{title}: {message}", 10000)
        if self._closing:
            return
        box = QtWidgets.QMessageBox(self)
        box.setObjectName("error_box")
        box.setIcon(QtWidgets.QMessageBox.Critical)
        box.setWindowTitle(title)
        box.setText(title)
        box.setInformativeText(message)
        if details:
            box.setDetailedText(details)
        box.setAttribute(QtCore.Qt.WA_DeleteOnClose)
        box.open()
        self.error_box = box

    def show_help(self, checked=False):
        rows = "".join(f"<tr><td><b>{QtGui.QKeySequence(v).toString()}</b></td><td>{k}</td></tr>"
                       for k, v in SHORTCUTS.items())
        QtWidgets.QMessageBox.information(
            self, "Shortcuts",
            "<table>" + rows + "</table><p>In the 3D view (pyvista/VTK): left-drag rotate, "
            "middle-drag or Shift+drag pan, wheel zoom, <b>r</b> reset camera, <b>v</b> "
            "isometric, <b>w</b>/<b>s</b> wireframe/surface, <b>+</b>/<b>−</b> point size. "
            "Click a unit to inspect it.</p>")

    # ================================================================== closing
    def closeEvent(self, ev):  # noqa: N802
        """Stop the worker before the render window goes (VIEWER_NOTES pitfall 8)."""
        self._closing = True
        self.timer.stop()
        try:
            self.stop_recording()
        except Exception as e:  # the movie is lost, the app still closes cleanly
            self.errors.append(str(e))
        self.controller.shutdown()
        self.scene.close_scene()
        super().closeEvent(ev)
