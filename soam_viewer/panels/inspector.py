"""Unit inspector: what the clicked unit is and why."""

from __future__ import annotations

from qtpy import QtWidgets

from soam_core import UnitState

from ..style import STATE_LABELS, STATE_RGB

__all__ = ["InspectorPanel", "LINK_NAMES"]

#: soam_core._kernels LINK_* codes -> text (for k = 2 / k = 1)
LINK_NAMES = {0: "none (no link yet)", 1: "half-sphere (a path: half-disk)",
              2: "sphere (a cycle: disk)", 3: "singular", 4: "cusp (3-cycle)"}


class InspectorPanel(QtWidgets.QWidget):
    def __init__(self, parent=None):
        super().__init__(parent)
        form = QtWidgets.QFormLayout(self)
        self.fields = {}
        for key, label in (("unit", "Unit"), ("state", "State"), ("firing", "Firing counter f"),
                           ("threshold", "Insertion threshold r"), ("degree", "Degree"),
                           ("link", "Link type"), ("last_win", "Last win (signal)"),
                           ("position", "Position")):
            w = QtWidgets.QLabel("–")
            w.setObjectName(f"inspect_{key}")
            w.setTextInteractionFlags(w.textInteractionFlags() | 1)  # selectable
            form.addRow(label, w)
            self.fields[key] = w
        self.hint = QtWidgets.QLabel("Click a unit in the 3D view.")
        self.hint.setWordWrap(True)
        form.addRow(self.hint)
        self.unit = -1

    def show_unit(self, frame, i: int) -> None:
        self.unit = i
        if frame is None or i < 0 or i >= frame.snapshot.n_units:
            for w in self.fields.values():
                w.setText("–")
            self.fields["state"].setStyleSheet("")
            self.hint.setText("Click a unit in the 3D view.")
            return
        s = frame.snapshot
        st = UnitState(int(s.states[i]))
        r, g, b = STATE_RGB[st]
        self.fields["unit"].setText(f"{i} of {s.n_units}  (signal {s.signals:,})")
        self.fields["state"].setText(f"{st.name}  ({STATE_LABELS[st]})")
        fg = "black" if (r * 0.3 + g * 0.59 + b * 0.11) > 120 else "white"
        self.fields["state"].setStyleSheet(f"background: rgb({r},{g},{b}); color: {fg};"
                                           " padding: 1px 4px;")
        self.fields["firing"].setText(f"{s.firing[i]:.4f}  (habituated below T_f = "
                                      f"{s.params.T_f:g})")
        self.fields["threshold"].setText(f"{s.thresholds[i]:.3f}  (R = {s.params.R:g})")
        self.fields["degree"].setText(str(len(s.neighbours(i))))
        if frame.link_types is not None and len(frame.link_types) == s.n_units:
            self.fields["link"].setText(LINK_NAMES.get(int(frame.link_types[i]),
                                                       str(int(frame.link_types[i]))))
        else:
            self.fields["link"].setText("(computing…)")
        self.fields["last_win"].setText(f"{int(s.last_win[i]):,}")
        p = s.original_positions()[i]
        self.fields["position"].setText("(" + ", ".join(f"{x:.4g}" for x in p) + ")")
        self.hint.setText("Its link (the edges among its neighbours) is highlighted in orange.")
