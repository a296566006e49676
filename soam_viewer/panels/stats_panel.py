"""Live chart like [P09] Fig. 11: units in each state against signals.

pyqtgraph draws it (a few ms per update, versus ~30 ms for matplotlib; see
docs/VIEWER.md).  The curves are created once and fed with ``setData``.  The
whole run is kept: when the history reaches ``max_samples`` every other
sample is dropped (the latest is always kept), so the resolution halves as
the run grows but its start is never lost.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from qtpy import QtCore, QtWidgets

from soam_core import UnitState

from ..export import history_csv, write_qimage
from ..style import STATE_LABELS, STATE_RGB, TOTAL_COLOUR

__all__ = ["StatsPanel", "SignalsAxis", "format_count"]


def format_count(v: float) -> str:
    """Axis labels in the "1.2 M" style: 0, 500, 20 k, 1.2 M, 3 G."""
    a = abs(v)
    for div, unit in ((1e9, " G"), (1e6, " M"), (1e3, " k")):
        if a >= div:
            x = v / div
            txt = f"{x:.1f}".rstrip("0").rstrip(".") if abs(x) < 10 else f"{x:.0f}"
            return txt + unit
    return f"{v:.0f}"


class SignalsAxis(pg.AxisItem):
    """An axis labelled 0, 500 k, 1.2 M ... instead of pyqtgraph's 1e+06 notation."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.enableAutoSIPrefix(False)

    def tickStrings(self, values, scale, spacing):  # noqa: N802 - pyqtgraph API
        if self.logMode:
            return [format_count(10 ** v) for v in values]
        return [format_count(v * scale) for v in values]


class StatsPanel(QtWidgets.QWidget):
    #: a click on the plot: the signals under the mouse
    clicked = QtCore.Signal(float)

    def __init__(self, max_samples: int = 2000, parent=None):
        super().__init__(parent)
        self.max_samples = int(max_samples)
        self.signals = np.zeros(0, dtype=np.int64)
        self.counts = np.zeros((0, 8), dtype=np.int64)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.setSpacing(2)
        pg.setConfigOptions(antialias=False, background="w", foreground="k")
        # the legend is a strip above the plot, so it never covers the curves
        self.legend = QtWidgets.QWidget()
        self.legend.setObjectName("chart_legend")
        grid = QtWidgets.QGridLayout(self.legend)
        grid.setContentsMargins(4, 0, 4, 0)
        grid.setHorizontalSpacing(10)
        grid.setVerticalSpacing(0)
        entries = [("#%02x%02x%02x" % STATE_RGB[st], STATE_LABELS[st], "■") for st in UnitState]
        entries.append((TOTAL_COLOUR, "total", "┅"))
        for k, (col, label, mark) in enumerate(entries):
            lab = QtWidgets.QLabel(f'<span style="color:{col}; font-size:13px">{mark}</span> '
                                   f'{label}')
            lab.setObjectName(f"chart_legend_{k}")
            grid.addWidget(lab, k // 5, k % 5)
        self.log_box = QtWidgets.QCheckBox("log")
        self.log_box.setObjectName("chart_log")
        self.log_box.setToolTip("Logarithmic unit counts (small states stay visible)")
        self.log_box.toggled.connect(self.set_log)
        grid.addWidget(self.log_box, 1, 5)
        grid.setColumnStretch(6, 1)
        lay.addWidget(self.legend)
        self.plot = pg.PlotWidget(axisItems={"bottom": SignalsAxis("bottom")})
        self.plot.setObjectName("state_chart")
        self.plot.setLabel("bottom", "signals")
        self.plot.setLabel("left", "units")
        self.plot.showGrid(x=True, y=True, alpha=0.25)
        self.plot.setMouseEnabled(x=False, y=False)
        self.plot.hideButtons()
        self.curves = {}
        for st in UnitState:
            pen = pg.mkPen(STATE_RGB[st], width=2)
            self.curves[int(st)] = self.plot.plot([], [], pen=pen, name=STATE_LABELS[st],
                                                  connect="finite")
        self.total = self.plot.plot([], [], pen=pg.mkPen(TOTAL_COLOUR, width=2,
                                                          style=QtCore.Qt.DashLine),
                                    name="total", connect="finite")
        lay.addWidget(self.plot, 1)
        self.log = False
        # the timeline's cursor: the keyframe shown
        self.cursor = pg.InfiniteLine(angle=90, movable=False,
                                      pen=pg.mkPen("#ff8c00", width=2))
        self.cursor.setZValue(20)
        self.cursor.setVisible(False)
        self.plot.addItem(self.cursor, ignoreBounds=True)
        self.plot.scene().sigMouseClicked.connect(self._on_scene_clicked)
        self._dirty = False
        # tracking: a vertical line at each frame change, labelled with the new frame
        self.marks: list[tuple[int, int]] = []
        self._mark_lines: list = []

    def clear(self) -> None:
        self.signals = np.zeros(0, dtype=np.int64)
        self.counts = np.zeros((0, 8), dtype=np.int64)
        self.set_marks([])
        self._dirty = True
        self.refresh()

    def set_marks(self, marks) -> None:
        """Frame changes of a tracking run: (signals, frame) pairs, one vertical line
        each, labelled with the frame (1-based) the signals come from after it."""
        marks = [(int(s), int(k)) for s, k in marks]
        if marks == self.marks:
            return
        for line in self._mark_lines[len(marks):]:
            self.plot.removeItem(line)
        del self._mark_lines[len(marks):]
        self.marks = marks
        for i, (sig, k) in enumerate(marks):
            if i < len(self._mark_lines):
                line = self._mark_lines[i]
            else:
                line = pg.InfiniteLine(angle=90, movable=False,
                                       pen=pg.mkPen("#505050", width=1,
                                                    style=QtCore.Qt.DashLine),
                                       label="", labelOpts={"position": 0.95,
                                                            "color": "#303030"})
                line.setZValue(10)
                self.plot.addItem(line, ignoreBounds=True)
                self._mark_lines.append(line)
            line.setValue(float(sig))
            line.label.setFormat(str(k + 1))  # the frame's number: lines may be close
            line.label.setPosition(0.95 if i % 2 == 0 else 0.85)

    def append(self, samples) -> None:
        """Add (signals, counts(8)) samples (in order)."""
        if not samples:
            return
        s = np.fromiter((x[0] for x in samples), dtype=np.int64, count=len(samples))
        c = np.stack([np.asarray(x[1], dtype=np.int64) for x in samples])
        keep = s > (self.signals[-1] if len(self.signals) else -1)
        if not keep.any():
            return
        self.signals = np.concatenate([self.signals, s[keep]])
        self.counts = np.concatenate([self.counts, c[keep]])
        while len(self.signals) > self.max_samples:
            idx = np.unique(np.r_[np.arange(0, len(self.signals), 2), len(self.signals) - 1])
            self.signals = self.signals[idx]
            self.counts = self.counts[idx]
        self._dirty = True

    def set_log(self, on: bool) -> None:
        """Logarithmic (counts of 0 are left out) or linear unit counts."""
        self.log = bool(on)
        if self.log_box.isChecked() != self.log:
            self.log_box.setChecked(self.log)
        self.plot.setLogMode(x=False, y=self.log)
        self._dirty = True
        self.refresh()

    def _y(self, v: np.ndarray) -> np.ndarray:
        v = v.astype(np.float64)
        if self.log:
            v[v <= 0] = np.nan  # log of 0: a gap, not -inf
        return v

    def refresh(self) -> None:
        if not self._dirty:
            return
        self._dirty = False
        x = self.signals.astype(np.float64)
        for k, curve in self.curves.items():
            curve.setData(x, self._y(self.counts[:, k]) if len(x) else [])
        tot = self.counts.sum(axis=1).astype(np.float64) if len(x) else np.zeros(0)
        self.total.setData(x, self._y(tot) if len(x) else [])
        top = max(10.0, 1.05 * float(tot.max()) if len(tot) else 10.0)
        if self.log:
            self.plot.setYRange(0, np.log10(top), padding=0)
        else:
            self.plot.setYRange(0, top, padding=0)
        if len(x):
            self.plot.setXRange(0, max(1.0, float(x[-1])), padding=0.02)

    def set_cursor(self, signals: float | None) -> None:
        """Show the cursor at ``signals`` (None hides it)."""
        if signals is None:
            self.cursor.setVisible(False)
            return
        self.cursor.setValue(float(signals))
        self.cursor.setVisible(True)

    def _on_scene_clicked(self, ev) -> None:
        vb = self.plot.plotItem.vb
        pos = ev.scenePos()
        if ev.button() != QtCore.Qt.LeftButton or not vb.sceneBoundingRect().contains(pos):
            return
        self.clicked.emit(float(vb.mapSceneToView(pos).x()))

    def history(self):
        return list(zip(self.signals.tolist(), self.counts.tolist()))

    def export_png(self, path) -> None:
        self.refresh()
        write_qimage(path, self.plot.grab())

    def export_csv(self, path) -> None:
        from soam_core.export import atomic_write_text

        atomic_write_text(path, history_csv(self.history()))
