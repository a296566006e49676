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
        # wide enough for its title (the window manager elided "Cannot …he input")
        fm = box.fontMetrics()
        need = max(420, fm.horizontalAdvance(title) * 2 + 160)
        grid = box.layout()
        if isinstance(grid, QtWidgets.QGridLayout):
            grid.addItem(QtWidgets.QSpacerItem(need, 0, QtWidgets.QSizePolicy.Minimum,
                                               QtWidgets.QSizePolicy.Expanding),
                         grid.rowCount(), 0, 1, grid.columnCount())
        box.open()
        self.error_box = box

    def show_help(self, checked=False):
        """The help page: the eight states, the parameters, the shortcuts in words."""
        dlg = QtWidgets.QDialog(self)
        dlg.setObjectName("help_dialog")
        dlg.setWindowTitle("SOAM Explorer help")
        lay = QtWidgets.QVBoxLayout(dlg)
        view = QtWidgets.QTextBrowser()
        view.setObjectName("help_text")
        view.setOpenExternalLinks(False)
        view.setHtml(help_html())
        lay.addWidget(view)
        bb = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.Close)
        bb.rejected.connect(dlg.close)
        lay.addWidget(bb)
        dlg.resize(720, 640)
        dlg.setAttribute(QtCore.Qt.WA_DeleteOnClose)
        dlg.show()
        self.help_dialog = dlg
        return dlg


#: what each shortcut does, in words
SHORTCUT_WORDS = {
    "play": "Play or pause the run", "step": "Run one batch of signals (the speed), then pause",
    "reset": "New network on the same input and seed", "open": "Open a mesh or point cloud",
    "save_network": "Save the network (PLY with states, OBJ or VTP)",
    "screenshot": "Screenshot of the 3D view", "screenshot_window": "Screenshot of the window",
    "record": "Start or stop recording a movie", "reset_camera": "Reset the camera",
    "view_x": "Look along +X", "view_y": "Look along +Y", "view_z": "Look along +Z",
    "view_iso": "Isometric view", "toggle_faces": "Show or hide the triangles",
    "toggle_input": "Show or hide the input points", "help": "This help", "quit": "Quit",
}

#: what each state means (spec §5; [P09] Fig. 7), in state order
STATE_MEANINGS = (
    "a new unit: it has not won often enough to be habituated (firing counter above T_f)",
    "it has won enough (firing counter below T_f), but a neighbour is still active",
    "habituated, with habituated neighbours: it grows edges, its link has no shape yet",
    "its link is a path: it sits on an open edge of the surface (a curve's end in 1-D)",
    "its link is a cycle: locally a disk, a piece of surface (a curve's inside in 1-D)",
    "a half-disk whose neighbours are all regular: a stable edge of the surface",
    "a disk whose neighbours are all regular (disk, half-disk, patch, boundary): stable; "
    "the run has converged when every unit is a patch",
    "its link is neither a path nor a cycle (or a triangle, a cusp): not a manifold there; "
    "its insertion threshold shrinks so that new units come in",
)


def help_html() -> str:
    from html import escape as esc

    from soam_core import UnitState

    from .style import STATE_LABELS, STATE_RGB

    states = "".join(
        f'<tr><td><span style="color:#%02x%02x%02x; font-size:16px">&#9632;</span> '
        f"<b>{STATE_LABELS[st]}</b></td><td>{esc(STATE_MEANINGS[int(st)])}</td></tr>"
        % STATE_RGB[st] for st in UnitState)
    info = sc.SOAMParams.field_info()
    from .panels.params_panel import MAIN_FIELDS

    params = "".join(f"<tr><td><b>{esc(info[n].get('symbol', n))}</b> ({n})</td>"
                     f"<td>{esc(info[n].get('description', ''))}</td></tr>"
                     for n in MAIN_FIELDS if n in info)
    keys = "".join(f"<tr><td><b>{QtGui.QKeySequence(v).toString()}</b></td>"
                   f"<td>{SHORTCUT_WORDS.get(k, k)}</td></tr>" for k, v in SHORTCUTS.items())
    return (
        "<h2>SOAM Explorer</h2><p>A Self-Organizing Adaptive Map (Piastra 2009) grows a "
        "network of units on the input's points. Each unit has one of eight states (the "
        "paper's Fig. 7); the run converges when every unit is stable.</p>"
        "<h3>The eight states</h3><p>A unit's <i>link</i> is the graph its neighbours form "
        "among themselves.</p><table cellspacing=4>" + states + "</table>"
        "<h3>Parameters</h3><p>Changes reach the running network at its next batch; a "
        "value out of range or inconsistent (r_min &ge; R) is refused where you typed it. "
        "The Advanced group holds the rest.</p><table cellspacing=4>" + params + "</table>"
        "<h3>Timeline</h3><p>While the run is paused, drag the slider under the 3D view (or "
        "click the chart) to see an earlier moment; Replay plays the keyframes back, and "
        "Movie&hellip; writes them as MP4 or GIF without running again.</p>"
        "<h3>Keys</h3><table cellspacing=4>" + keys + "</table><p>In the 3D view: drag "
        "with the left button to rotate, with the middle button (or Shift) to pan, turn the "
        "wheel to zoom; <b>r</b> resets the camera, <b>v</b> gives an isometric view, "
        "<b>w</b>/<b>s</b> wireframe/surface, <b>+</b>/<b>&minus;</b> point size. Click a "
        "unit to inspect it. The mouse wheel changes a slider or a box only once you have "
        "clicked it.</p>")
