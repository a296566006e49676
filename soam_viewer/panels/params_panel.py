"""Parameter panel: a slider and a numeric field per SOAM parameter.

Rows are generated from ``SOAMParams.field_info()`` (bounds, paper symbol,
description), never from hard-coded defaults.  Every change goes through
``SOAMParams.replace``, which validates; an invalid value is refused where it
was typed (the field turns red and says why) and the running network never
sees it.  ``params_changed`` carries the new, valid SOAMParams.
"""

from __future__ import annotations

import math

from qtpy import QtCore, QtWidgets

import soam_core as sc

__all__ = ["ParamsPanel", "MAIN_FIELDS"]

#: The parameters shown first, in this order (the paper's main knobs).
MAIN_FIELDS = ("R", "r_min", "tau_f", "tau_fn", "tau_r_hab", "tau_r_dis", "T_f", "T_age",
               "eta_b", "eta_n", "eta_stable")

#: Slider ranges (the numeric field accepts the whole valid range) and scale.
#: These are UI choices only; the bounds of validity come from the core.
_SLIDER = {
    "R": (2.0, 120.0, True),
    "r_min": (0.05, 40.0, True),
    "tau_f": (1.01, 100.0, True),
    "tau_fn": (1.01, 200.0, True),
    "tau_r_hab": (1.01, 100.0, True),
    "tau_r_dis": (1.01, 100.0, True),
    "T_f": (0.01, 0.99, False),
    "T_age": (1, 500, True),
    "eta_b": (1e-4, 1.0, True),
    "eta_n": (1e-5, 0.1, True),
    "eta_stable": (1e-5, 0.5, True),
    "alpha_h": (1.01, 20.0, True),
    "r_min_spacing": (0.0, 10.0, False),
    "lfs_factor": (0.0, 10.0, False),
    "sample_jitter": (0.0, 3.0, False),
    "noise": (0.0, 10.0, False),
    "normal_lift": (0.0, 20.0, False),
    "lift_per_floor": (0.0, 3.0, False),
    "lift_blend": (0.0, 1.0, False),
    "normal_spread": (0.0, 1.0, False),
    "r_min_local": (0.0, 10.0, False),
    "recovery_wait": (0, 500, False),
    "hole_wins": (0, 300, False),
    "hole_spacing": (0.0, 10.0, False),
    "hole_loop": (0, 30, False),
    "inactivity_limit": (0, 500000, False),
    "max_units": (100, 200000, True),
    "convergence_hold": (0, 200000, False),
}
_STEPS = 1000


def _fmt(v, integer: bool) -> str:
    if integer:
        return str(int(v))
    if v == 0:
        return "0"
    return f"{v:.4g}"


class _NumericRow(QtCore.QObject):
    """Label + slider + line edit for one numeric parameter."""

    proposed = QtCore.Signal(str, object)  # (name, value)

    def __init__(self, name: str, info: dict, value, parent_widget):
        super().__init__(parent_widget)
        self.name = name
        self.info = info
        self.integer = bool(info.get("integer"))
        lo, hi, log = _SLIDER.get(name, (info["minimum"], min(info["maximum"], 1e6), False))
        lo = max(lo, info["minimum"])
        hi = min(hi, info["maximum"])
        self.log = bool(log) and lo > 0
        self.lo, self.hi = float(lo), float(hi)
        sym = info.get("symbol", name)
        tip = (f"<b>{sym}</b> ({name})<br>{info.get('description', '')}<br>"
               f"valid: {'(' if info.get('exclusive_minimum') else '['}{info['minimum']}, "
               f"{info['maximum']}]")
        self.label = QtWidgets.QLabel(sym)
        self.label.setToolTip(tip)
        self.slider = QtWidgets.QSlider(QtCore.Qt.Horizontal)
        self.slider.setRange(0, _STEPS)
        self.slider.setToolTip(tip)
        self.slider.setObjectName(f"slider_{name}")
        # fine keyboard steps (arrows: 1/1000 of the range, PgUp/PgDn: 1/50), ticks at
        # tenths, and the value beside the handle while dragging
        self.slider.setSingleStep(1)
        self.slider.setPageStep(_STEPS // 50)
        self.slider.setTickPosition(QtWidgets.QSlider.TicksBelow)
        self.slider.setTickInterval(_STEPS // 10)
        self.slider.sliderMoved.connect(self._show_drag_value)
        self.edit = QtWidgets.QLineEdit()
        self.edit.setObjectName(f"edit_{name}")
        self.edit.setToolTip(tip)
        self.edit.setFixedWidth(72)
        self.edit.setAlignment(QtCore.Qt.AlignRight)
        #: a typed value refused as inconsistent with the others (e.g. r_min >= R); it
        #: is applied as soon as another change makes it valid
        self.pending = None
        self._typing = False
        self.set_value(value)
        self.slider.valueChanged.connect(self._on_slider_value)
        self.edit.editingFinished.connect(self._on_edit_finished)

    # value <-> slider position
    def to_pos(self, v: float) -> int:
        v = min(max(float(v), self.lo), self.hi)
        if self.log:
            t = (math.log(v) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        else:
            t = (v - self.lo) / (self.hi - self.lo) if self.hi > self.lo else 0.0
        return int(round(t * _STEPS))

    def from_pos(self, pos: int):
        t = pos / _STEPS
        if self.log:
            v = math.exp(math.log(self.lo) + t * (math.log(self.hi) - math.log(self.lo)))
        else:
            v = self.lo + t * (self.hi - self.lo)
        if self.integer:
            return int(round(v))
        return float(f"{v:.3g}") if v != 0 else 0.0

    def set_value(self, v) -> None:
        self.value = v
        self.move_slider(v)
        self.edit.setText(_fmt(v, self.integer))
        self.pending = None
        self.set_error(None)

    def move_slider(self, v) -> None:
        """Put the slider at ``v`` without emitting (a step off is left alone, so a
        drag is not fought by the rounding of the value it set)."""
        pos = self.to_pos(v)
        if abs(pos - self.slider.value()) > 1 or not self.slider.isSliderDown():
            self.slider.blockSignals(True)
            self.slider.setValue(pos)
            self.slider.blockSignals(False)

    def set_error(self, msg: str | None) -> None:
        if msg:
            self.edit.setStyleSheet("QLineEdit { background: #ffd0d0; color: #800000; }")
            self.edit.setToolTip(msg)
        else:
            self.edit.setStyleSheet("")
            self.edit.setToolTip(self.label.toolTip())

    def drag_text(self, pos: int) -> str:
        return f"{self.info.get('symbol', self.name)} = {_fmt(self.from_pos(pos), self.integer)}"

    def _show_drag_value(self, pos: int) -> None:
        sl = self.slider
        x = int(sl.width() * pos / _STEPS)
        QtWidgets.QToolTip.showText(sl.mapToGlobal(QtCore.QPoint(x, -sl.height())),
                                    self.drag_text(pos), sl)

    def _on_slider_value(self, pos: int) -> None:
        self.proposed.emit(self.name, self.from_pos(pos))

    def _on_edit_finished(self) -> None:
        text = self.edit.text().strip().replace(",", ".")
        try:
            v = float(text)
        except ValueError:
            self.parent().refuse(self, f"{self.info.get('symbol', self.name)}: "
                                       f"{text!r} is not a number")
            return
        if self.integer:
            if v != int(v):
                self.parent().refuse(self, f"{self.name} = {text} must be an integer")
                return
            v = int(v)
        if v == self.value:
            self.pending = None
            self.set_error(None)
            return
        self._typing = True
        try:
            self.proposed.emit(self.name, v)
        finally:
            self._typing = False


class ParamsPanel(QtWidgets.QWidget):
    """All parameters, presets, and JSON load/save hooks."""

    params_changed = QtCore.Signal(object)  # SOAMParams
    #: a value was refused: message (also shown under the panel)
    refused = QtCore.Signal(str)

    def __init__(self, params: sc.SOAMParams, parent=None):
        super().__init__(parent)
        self.params = params
        self.rows: dict[str, _NumericRow] = {}
        self.choices: dict[str, QtWidgets.QComboBox] = {}
        info = sc.SOAMParams.field_info()
        outer = QtWidgets.QVBoxLayout(self)
        outer.setContentsMargins(4, 4, 4, 4)
        top = QtWidgets.QHBoxLayout()
        top.addWidget(QtWidgets.QLabel("Preset"))
        self.preset_box = QtWidgets.QComboBox()
        self.preset_box.setObjectName("preset_box")
        self.preset_box.addItem("(custom)")
        self.preset_box.addItems(list(sc.PRESETS))
        self.preset_box.setToolTip("Load a preset (keeps the manifold dimension of the input)")
        self.preset_box.activated.connect(self._on_preset_activated)
        top.addWidget(self.preset_box, 1)
        outer.addLayout(top)

        main = QtWidgets.QGroupBox("Parameters (live)")
        grid = QtWidgets.QGridLayout(main)
        grid.setVerticalSpacing(2)
        for r, name in enumerate(n for n in MAIN_FIELDS if n in info):
            self._add_row(grid, r, name, info[name])
        outer.addWidget(main)

        adv = QtWidgets.QGroupBox("Advanced")
        adv.setCheckable(True)
        adv.setChecked(False)
        agrid = QtWidgets.QGridLayout()
        agrid.setVerticalSpacing(2)
        inner = QtWidgets.QWidget()
        inner.setLayout(agrid)
        inner.setVisible(False)
        adv.toggled.connect(inner.setVisible)
        QtWidgets.QVBoxLayout(adv).addWidget(inner)
        r = 0
        for name, md in info.items():
            if name in MAIN_FIELDS or name == "dim":
                continue
            if "choices" in md:
                lab = QtWidgets.QLabel(name)
                lab.setToolTip(md.get("description", ""))
                box = QtWidgets.QComboBox()
                box.setObjectName(f"choice_{name}")
                box.setToolTip(md.get("description", ""))
                for c in md["choices"]:
                    box.addItem(str(c), c)
                box.setCurrentIndex(list(md["choices"]).index(getattr(params, name)))
                box.activated.connect(lambda i, n=name, b=box: self.propose(n, b.itemData(i)))
                agrid.addWidget(lab, r, 0)
                agrid.addWidget(box, r, 1, 1, 2)
                self.choices[name] = box
            else:
                self._add_row(agrid, r, name, md)
            r += 1
        outer.addWidget(adv)
        self.message = QtWidgets.QLabel("")
        self.message.setObjectName("params_message")
        self.message.setWordWrap(True)
        self.message.setStyleSheet("color: #b00000;")
        outer.addWidget(self.message)
        outer.addStretch(1)
        self._sync_preset()

    def _add_row(self, grid, r, name, md) -> None:
        row = _NumericRow(name, md, getattr(self.params, name), self)
        row.proposed.connect(self.propose)
        grid.addWidget(row.label, r, 0)
        grid.addWidget(row.slider, r, 1)
        grid.addWidget(row.edit, r, 2)
        self.rows[name] = row

    # ------------------------------------------------------------------ changes
    def propose(self, name: str, value) -> bool:
        """Try ``name = value``; emit params_changed if valid, refuse otherwise."""
        try:
            new = self.params.replace(**{name: value})
        except sc.ParameterError as e:
            row = self.rows.get(name)
            if row is not None:
                self.refuse(row, str(e))
                if row._typing:
                    row.pending = value
                    row.edit.setText(_fmt(value, row.integer))
            else:
                self._show_refusal(str(e))
            return False
        self.message.setText("")
        if name in self.rows:
            self.rows[name].set_value(getattr(new, name))  # the field and its slider
        if new != self.params:
            self.params = new
            self._sync_preset()
            self._retry_pending(new, name)
            self.params_changed.emit(self.params)
        return True

    def _retry_pending(self, params, changed: str) -> None:
        """Fields refused as inconsistent that the change made valid are applied now
        (and lose their red); the others stay refused."""
        for name, row in self.rows.items():
            if name == changed or row.pending is None:
                continue
            try:
                new = self.params.replace(**{name: row.pending})
            except sc.ParameterError as e:
                row.set_error(str(e))
                continue
            self.params = new
            row.set_value(getattr(new, name))
        self._sync_preset()

    def refuse(self, row: _NumericRow, msg: str) -> None:
        """Refuse a typed/dragged value: mark the field, put the slider back."""
        row.slider.blockSignals(True)
        row.slider.setValue(row.to_pos(row.value))
        row.slider.blockSignals(False)
        row.set_error(msg)
        self._show_refusal(msg)

    def _show_refusal(self, msg: str) -> None:
        self.message.setText("Refused: " + msg)
        self.refused.emit(msg)

    def set_params(self, params: sc.SOAMParams, *, emit: bool = True) -> None:
        """Show ``params`` (e.g. a preset or a loaded file)."""
        changed = params != self.params
        self.params = params
        for name, row in self.rows.items():
            row.set_value(getattr(params, name))
        for name, box in self.choices.items():
            box.setCurrentIndex(box.findData(getattr(params, name)))
        self.message.setText("")
        self._sync_preset()
        if emit and changed:
            self.params_changed.emit(params)

    def _on_preset_activated(self, index: int) -> None:
        name = self.preset_box.itemText(index)
        if name not in sc.PRESETS:
            return
        try:
            p = sc.preset(name).replace(dim=self.params.dim)
        except sc.ParameterError as e:
            self._show_refusal(str(e))
            return
        self.set_params(p)

    def _sync_preset(self) -> None:
        for i in range(self.preset_box.count()):
            name = self.preset_box.itemText(i)
            if name in sc.PRESETS and sc.PRESETS[name].replace(dim=self.params.dim) == self.params:
                self.preset_box.setCurrentIndex(i)
                return
        self.preset_box.setCurrentIndex(0)
