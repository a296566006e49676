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

__all__ = ["StatsPanel"]


class StatsPanel(QtWidgets.QWidget):
    def __init__(self, max_samples: int = 2000, parent=None):
        super().__init__(parent)
        self.max_samples = int(max_samples)
        self.signals = np.zeros(0, dtype=np.int64)
        self.counts = np.zeros((0, 8), dtype=np.int64)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        pg.setConfigOptions(antialias=False, background="w", foreground="k")
        self.plot = pg.PlotWidget()
        self.plot.setObjectName("state_chart")
        self.plot.setLabel("bottom", "signals")
        self.plot.setLabel("left", "units")
        self.plot.showGrid(x=True, y=True, alpha=0.25)
        self.plot.setMouseEnabled(x=False, y=False)
        self.plot.hideButtons()
        legend = self.plot.addLegend(offset=(-4, 4), labelTextSize="8pt", colCount=3)
        legend.setBrush(pg.mkBrush(255, 255, 255, 200))
        self.curves = {}
        for st in UnitState:
            pen = pg.mkPen(STATE_RGB[st], width=2)
            self.curves[int(st)] = self.plot.plot([], [], pen=pen, name=STATE_LABELS[st])
        self.total = self.plot.plot([], [], pen=pg.mkPen(TOTAL_COLOUR, width=2,
                                                          style=QtCore.Qt.DashLine),
                                    name="total")
        lay.addWidget(self.plot)
        self._dirty = False

    def clear(self) -> None:
        self.signals = np.zeros(0, dtype=np.int64)
        self.counts = np.zeros((0, 8), dtype=np.int64)
        self._dirty = True
        self.refresh()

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

    def refresh(self) -> None:
        if not self._dirty:
            return
        self._dirty = False
        x = self.signals.astype(np.float64)
        for k, curve in self.curves.items():
            curve.setData(x, self.counts[:, k].astype(np.float64) if len(x) else [])
        tot = self.counts.sum(axis=1).astype(np.float64) if len(x) else np.zeros(0)
        self.total.setData(x, tot if len(x) else [])
        # head room above the curves for the legend
        top = float(tot.max()) if len(tot) else 10.0
        self.plot.setYRange(0, max(10.0, 1.45 * top), padding=0)
        if len(x):
            self.plot.setXRange(0, max(1.0, float(x[-1])), padding=0.02)

    def history(self):
        return list(zip(self.signals.tolist(), self.counts.tolist()))

    def export_png(self, path) -> None:
        self.refresh()
        write_qimage(path, self.plot.grab())

    def export_csv(self, path) -> None:
        from soam_core.export import atomic_write_text

        atomic_write_text(path, history_csv(self.history()))
