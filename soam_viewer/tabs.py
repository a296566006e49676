"""The Summary and Display tabs of the main window (a mixin of MainWindow)."""

from __future__ import annotations

import functools

from qtpy import QtCore, QtWidgets

__all__ = ["TabsMixin"]


class TabsMixin:
    """Builds the Summary grid and the Display form."""

    def auto_up_axis(self) -> str:
        """The up axis the box asks for; "auto": Y for mesh files, else Z."""
        want = self.up_box.currentData()
        if want != "auto":
            return want
        src = self.controller.source
        spec = str(self.controller.spec or "")
        is_file_mesh = (src is not None and src.faces is not None and src.ambient_dim == 3
                        and "." in spec.rsplit("/", 1)[-1])
        return "y" if is_file_mesh else "z"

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
        form.setRowWrapPolicy(QtWidgets.QFormLayout.WrapLongRows)
        form.setFieldGrowthPolicy(QtWidgets.QFormLayout.AllNonFixedFieldsGrow)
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
        cam = QtWidgets.QGridLayout()  # two rows: fits a narrow tab
        cam.setSpacing(2)
        for label, name in (("Reset", None), ("+X", "+x"), ("−X", "-x"), ("+Y", "+y"),
                            ("+Z", "+z"), ("Iso", "iso")):
            b = QtWidgets.QPushButton(label)
            b.setFocusPolicy(QtCore.Qt.NoFocus)
            b.clicked.connect(self.scene.reset_camera if name is None
                              else functools.partial(self.scene.view, name))
            k = cam.count()
            cam.addWidget(b, k // 3, k % 3)
        form.addRow("Camera", cam)
        self.up_box = QtWidgets.QComboBox()
        self.up_box.setObjectName("up_box")
        self.up_box.addItem("auto (Y for mesh files)", "auto")
        self.up_box.addItem("Z up", "z")
        self.up_box.addItem("Y up", "y")
        self.up_box.setToolTip("Which axis points up on screen. Mesh files (PLY, OBJ, ...) "
                               "are usually Y-up, built-in shapes and point clouds Z-up")
        self.up_box.activated.connect(lambda i: self.scene.set_up_axis(self.auto_up_axis()))
        form.addRow("Up axis", self.up_box)
        return w
