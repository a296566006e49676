"""Error dialogs and help for the main window (a mixin of MainWindow)."""

from __future__ import annotations

import functools
import traceback

from qtpy import QtCore, QtGui, QtWidgets

import soam_core as sc
from soam_core.export import ExportError

from .actions import SHORTCUTS

__all__ = ["guarded", "DialogsMixin"]


def guarded(title: str):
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



class DialogsMixin:
    """show_error, show_help."""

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
