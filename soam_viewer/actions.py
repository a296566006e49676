"""Actions, shortcuts, toolbar and menus of the main window (a mixin of MainWindow)."""

from __future__ import annotations

import functools

from qtpy import QtCore, QtGui, QtWidgets

import soam_core as sc
from soam_core.io import INPUT_EXTENSIONS

from . import _assets, session
from .controller import MAX_SPEED, SPEEDS

__all__ = ["SHORTCUTS", "INPUT_FILTER", "ActionsMixin"]


#: App shortcuts (QActions on the window).  Plain letters pyvista/VTK use in the
#: 3D view (q b v w s r f e p j t 3 C + -) are avoided.
SHORTCUTS = {
    "play": "Space", "step": "N", "reset": "Ctrl+R", "open": "Ctrl+O",
    "save_network": "Ctrl+S", "screenshot": "Ctrl+P", "screenshot_window": "Ctrl+Shift+P",
    "record": "Ctrl+M", "reset_camera": "Ctrl+0", "view_x": "Ctrl+1", "view_y": "Ctrl+2",
    "view_z": "Ctrl+3", "view_iso": "Ctrl+4", "toggle_faces": "Ctrl+T",
    "toggle_input": "Ctrl+I", "help": "F1", "quit": "Ctrl+Q",
}

INPUT_FILTER = ("Inputs (" + " ".join("*" + e for e in INPUT_EXTENSIONS) + ");;"
                 "Meshes (*.ply *.obj *.off *.stl);;Point clouds (*.xyz *.txt *.csv *.npy);;"
                 "All files (*)")


class ActionsMixin:
    """Builds ``actions_``, the toolbar and the menus."""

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
        A["step"] = self._action("Step", self.step, S["step"],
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
        A["help"] = self._action("Help…", self.show_help, S["help"],
                                 "The eight states, the parameters and the keys (F1)")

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
        self.seed_box.setMaximumWidth(96)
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
        self.budget_box.setMaximumWidth(112)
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
        self.actions_["record"].setIconText("Record")
        tb.addWidget(shot)
        for w in tb.findChildren(QtWidgets.QToolButton):
            w.setFocusPolicy(QtCore.Qt.NoFocus)

    def _build_menus(self):
        A = self.actions_
        mb = self.menuBar()
        m = mb.addMenu("&File")
        m.addAction(A["open"])
        m.addActions([A["open_session"], A["save_session"]])
        sep = m.addSeparator()
        self._build_tracking_menu(m, sep)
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
