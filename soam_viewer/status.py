"""Status bar, banner and summary numbers of the main window (a mixin of MainWindow)."""

from __future__ import annotations

import re

from qtpy import QtCore, QtWidgets

import soam_core as sc
from soam_core.runner import topology_text

from .controller import Frame

__all__ = ["StatusMixin"]


def remedy_action(remedy: str | None):
    """The setting a diagnosis' remedy names, as (button text, kind, value):
    ``--set name=value`` -> ("Apply name = value", "set", (name, value)),
    ``--sampling surface`` -> ("Sample on the surface", "sampling", "surface");
    None when the remedy names no setting."""
    if not remedy:
        return None
    m = re.search(r"--set\s+(\w+)=([-+\w.]+)", remedy)
    if m:
        name, raw = m.group(1), m.group(2)
        try:
            value = int(raw)
        except ValueError:
            try:
                value = float(raw)
            except ValueError:
                value = raw
        return f"Apply {name} = {raw}", "set", (name, value)
    m = re.search(r"--sampling\s+(\w+)", remedy)
    if m:
        return ("Sample on the surface" if m.group(1) == "surface"
                else f"Sampling: {m.group(1)}"), "sampling", m.group(1)
    return None


class StatusMixin:
    """The status bar fields, the end-of-run banner and the Summary's numbers."""

    def _build_status(self):
        sb = self.statusBar()
        self.status_fields = {}
        self.loading_bar = QtWidgets.QProgressBar()
        self.loading_bar.setObjectName("loading_bar")
        self.loading_bar.setRange(0, 0)  # busy: a mesh's preparation has no steps to count
        self.loading_bar.setMaximumWidth(160)
        self.loading_bar.setMaximumHeight(14)
        self.loading_bar.setVisible(False)
        sb.addPermanentWidget(self.loading_bar)
        self.encode_bar = QtWidgets.QProgressBar()  # a GIF encoded in the background
        self.encode_bar.setObjectName("encode_bar")
        self.encode_bar.setRange(0, 100)
        self.encode_bar.setMaximumWidth(160)
        self.encode_bar.setMaximumHeight(14)
        self.encode_bar.setVisible(False)
        sb.addPermanentWidget(self.encode_bar)
        self._encoding = []
        self._encode_timer = QtCore.QTimer(self)
        self._encode_timer.setInterval(100)
        self._encode_timer.timeout.connect(self._on_encode_tick)
        for key, width in (("state", 150), ("signals", 130), ("units", 90), ("rate", 130),
                           ("stable", 100), ("topology", 230), ("rec", 110)):
            lab = QtWidgets.QLabel("")
            lab.setObjectName(f"status_{key}")
            lab.setMinimumWidth(width)
            # a gap and a rule before each field, so a long message never runs into it
            lab.setStyleSheet("QLabel { padding-left: 8px; border-left: 1px solid #b0b0b0; }")
            sb.addPermanentWidget(lab)
            self.status_fields[key] = lab

    def _on_playing_changed(self, playing: bool):
        if playing:
            self.go_live()
        self._sync_timeline()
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
        if getattr(self, "keyframe_index", None) is not None:
            txt = "timeline (" + txt + ")"  # an earlier keyframe is shown
        self.status_fields["state"].setText("● " + txt)


    def _on_run_finished(self, result):
        r = result.report()
        self._topology = (result.snapshot.signals, result.topology)
        # the Summary shows the result itself, whether or not its frame gets drawn
        run_id = getattr(self.controller.worker, "run_id", 0)
        self._update_numbers(Frame(result.snapshot, run_id, -1, 0.0, result.topology,
                                   result.link_types, result))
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
            d = r.get("diagnosis") or {}
            why = d.get("explanation", "")
            txt, bg = (f"Stopped after {r['signals']:,} signals without converging"
                       + (f": {why}." if why else ".")), "#7a2020"
            if d.get("remedy"):
                txt += f" What to try: {d['remedy']}."
        self._remedy = remedy_action((r.get("diagnosis") or {}).get("remedy"))
        if self._remedy is not None and not r["converged"]:
            self.remedy_button.setText(self._remedy[0])
            self.remedy_button.setToolTip("Apply this and start a new run")
            self.remedy_button.setVisible(True)
        else:
            self.remedy_button.setVisible(False)
        self.banner.setText(txt)
        self.banner.setStyleSheet(f"QLabel#banner {{ background: {bg}; color: white; "
                                  "font-weight: bold; padding: 6px; }")
        self.banner.setVisible(True)
        self.statusBar().showMessage(result.verdict(), 10000)
        self._update_state_label()

    def _on_remedy_clicked(self, checked=False):
        """Apply the failed run's remedy and start again."""
        act = getattr(self, "_remedy", None)
        if act is None:
            return
        _, kind, value = act
        self.remedy_button.setVisible(False)
        c = self.controller
        if kind == "sampling":
            self.open_input(c.spec, dim=c.params.dim, sampling=value)
            return
        name, v = value
        try:
            p = c.params.replace(**{name: v})
        except sc.ParameterError as e:
            self.show_error("Cannot apply the remedy", str(e))
            return
        self.params_panel.set_params(p, emit=False)
        c.set_params(p)
        c.reset(autoplay=True)
        self.statusBar().showMessage(f"Applied {name} = {v}; new run", 6000)

    def _on_run_failed(self, msg, tb):
        self.show_error("The run stopped", msg, tb)
        self._update_state_label()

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
        # a keyframe shows what was known then; the live network, the run's result
        res = f.result if self.scrubbing else self.controller.result
        F["converged"].setText(
            "yes" if (res is not None and res.converged) else
            ("no (budget spent)" if res is not None else
             ("all units stable" if s.converged else "not yet")))
        if res is not None and res.converged:
            h = res.homeomorphic
            F["homeomorphic"].setText({True: "yes", False: "NO", None: "n/a"}[h])
        else:
            F["homeomorphic"].setText("–")

    def _clear_numbers(self) -> None:
        """The Summary's and status bar's run numbers for a network with no signal yet."""
        F, S = self.summary_fields, self.status_fields
        for k in ("signals", "units"):
            F[k].setText("0")
        F["edges"].setText("0 / 0")
        for k in ("rate", "stable", "euler", "orientable", "genus", "homeomorphic"):
            F[k].setText("–")
        F["converged"].setText("not yet")
        S["signals"].setText("signals 0")
        S["units"].setText("units 0")
        for k in ("rate", "stable", "topology"):
            S[k].setText("")
