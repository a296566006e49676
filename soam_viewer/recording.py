"""Exports of the main window: screenshots, movie recording, network, report,
parameters and chart (a mixin of MainWindow)."""

from __future__ import annotations

import json
from pathlib import Path

from qtpy import QtWidgets

import soam_core as sc
from soam_core.export import ExportError, atomic_write_text

from .dialogs import guarded as _guarded
from .export import MovieRecorder, save_network_file, write_png, write_qimage

__all__ = ["ExportsMixin"]


class ExportsMixin:
    """Files written from the window; each action's errors show a dialog."""

    def _set_record_label(self, recording: bool) -> None:
        a = self.actions_["record"]
        a.setText("Stop recording" if recording else "Record movie…")
        a.setIconText("■ Stop rec." if recording else "Record")  # the toolbar's short label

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
        self._set_record_label(True)
        self.status_fields["rec"].setText("● REC 0 frames")
        self.status_fields["rec"].setStyleSheet("color: #c00000; font-weight: bold;")
        return rec

    def stop_recording(self, background: bool = False):
        """Finish the movie and return its path.  With ``background`` a GIF is
        encoded in a thread (seconds for a long one) while the window stays live:
        the status bar shows its progress and None is returned."""
        rec, self.recorder = self.recorder, None
        self.scene.recorder = None
        self._set_record_label(False)
        self.status_fields["rec"].setText("")
        if rec is None:
            return None
        path = rec.close(background=background)
        if rec.pending:
            self._encoding.append(rec)
            self.encode_bar.setVisible(True)
            self._encode_timer.start()
            self._on_encode_tick()
            return None
        if path:
            self.statusBar().showMessage(f"Saved {path} ({rec.frames} frames)", 6000)
        return path

    def _on_encode_tick(self) -> None:
        """Background GIF encodings: progress, then "Saved" or the error."""
        for rec in list(self._encoding):
            if rec.pending:
                continue
            self._encoding.remove(rec)
            try:
                path = rec.poll()
            except ExportError as e:
                self.show_error("Movie recording failed", str(e))
            else:
                self.statusBar().showMessage(f"Saved {path} ({rec.frames} frames)", 6000)
        if not self._encoding:
            self._encode_timer.stop()
            self.encode_bar.setVisible(False)
            return
        rec = self._encoding[0]
        self.encode_bar.setValue(int(100 * rec.progress))
        self.statusBar().showMessage(f"Writing {rec.path.name}: {100 * rec.progress:.0f} %")

    def wait_encodings(self, timeout: float = 60.0) -> None:
        """Wait for background GIF encodings (closing, tests)."""
        for rec in list(self._encoding):
            rec.wait(timeout)
        self._on_encode_tick()

    def _on_recording_failed(self, msg: str) -> None:
        """A frame could not be written: the recorder is gone (the frames so far are
        saved if they could be), so the toolbar and status bar say so too."""
        rec, self.recorder = self.recorder, None
        self.scene.recorder = None
        self._set_record_label(False)
        self.status_fields["rec"].setText("")
        if rec is not None:
            rec.abort()  # closes nothing twice: the recorder finished itself
        self.show_error("Movie recording failed", msg)

    @_guarded("Movie recording failed")
    def _on_record_triggered(self, checked=False):
        if self.recorder is not None:
            self.stop_recording(background=True)  # a GIF is encoded in a thread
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
