"""File › Save session / Open session: a run saved whole and continued later.

A session is a :mod:`soam_core.checkpoint` file, the same format as
``soam run --checkpoint``: either side opens the other's.  Saving takes the
network, the signal generator's state and the chart's history from the
worker thread between two batches (:meth:`RunWorker.call`); opening rebuilds
the input from the file named in the session (it must be unchanged: its
SHA-256 is checked) and starts a worker that continues that network, paused,
with its chart history.
"""

from __future__ import annotations

from pathlib import Path

from qtpy import QtCore, QtWidgets

import soam_core as sc
from soam_core.checkpoint import input_identity, load_checkpoint, save_checkpoint
from soam_core.export import ExportError
from soam_core.runner import RunState
from soam_core.tracking import TrackSource

from .controller import FLAT_OUT_BATCH, _fitted

__all__ = ["save_session", "open_session", "save_session_dialog", "open_session_dialog"]

_FILTER = "SOAM session (*.npz);;All files (*)"
#: budget recorded for a session of a viewer run without one (soam run --resume uses it)
_DEFAULT_BUDGET = 5_000_000


def save_session(controller, path) -> Path:
    """Save the controller's current run to ``path`` (atomically); it goes on as it was."""
    w = controller.worker
    if w is None or controller.source is None:
        raise ExportError(f"{path}: there is no run to save")
    if isinstance(controller.source, TrackSource):
        raise ExportError(f"{path}: a tracking run cannot be saved as a session (soam track "
                          "--checkpoint saves one after every frame)")
    try:
        ident = input_identity(controller.spec, sampling=controller.sampling,
                               dim=controller.params.dim, lfs=True)
    except OSError:
        raise ExportError(f"{path}: the input {controller.spec!r} is neither a file nor a "
                          "built-in shape, so a session cannot name it") from None
    budget = controller.budget

    def save(worker):  # in the worker thread, between batches
        m = worker.model
        if not _fitted(m):
            raise ExportError(f"{path}: the run has not fed any signal yet")
        st = RunState(source=worker.source, params=m.params_, seed=worker.seed, model=m,
                      rng=worker.rng, batch=FLAT_OUT_BATCH, history=list(worker.history),
                      max_signals=budget or max(_DEFAULT_BUDGET, m.n_signals_))
        save_checkpoint(path, st, ident, {"viewer": {"speed": controller.speed}})

    was_playing = w.playing
    w.pause()  # so the worker comes back to its command loop without waiting for the GUI
    try:
        w.call(save)
    finally:
        if was_playing:
            w.play()
    return Path(path)


def open_session(controller, path) -> RunState:
    """Continue the run saved in ``path`` (paused): its input, parameters, seed,
    network, signal generator and chart history."""
    state, header = load_checkpoint(path)
    ident = header["input"]
    spec = ident["spec"] if ident.get("kind") == "shape" else ident["path"]
    controller.params = state.params
    controller.seed = state.seed
    controller.set_source(state.source, spec=spec, sampling=ident.get("sampling", "vertices"),
                          dim=state.params.dim, autoplay=False, initial=state)
    return state


def save_session_dialog(window, checked=False) -> None:
    path, _ = QtWidgets.QFileDialog.getSaveFileName(window, "Save session", "soam_session.npz",
                                                    _FILTER)
    if not path:
        return
    if Path(path).suffix.lower() != ".npz":
        path += ".npz"
    try:
        save_session(window.controller, path)
    except (ExportError, OSError, TimeoutError) as e:
        window.show_error("Saving the session failed", str(e))
        return
    window.statusBar().showMessage(f"Saved session {path}", 5000)


def open_session_dialog(window, checked=False) -> None:
    path, _ = QtWidgets.QFileDialog.getOpenFileName(window, "Open session", "", _FILTER)
    if not path:
        return
    QtWidgets.QApplication.setOverrideCursor(QtCore.Qt.BusyCursor)  # the input is reloaded
    try:
        state = open_session(window.controller, path)
    except (sc.InputError, sc.ParameterError, OSError) as e:
        window.show_error("Opening the session failed", str(e))
        return
    finally:
        QtWidgets.QApplication.restoreOverrideCursor()
    seed_box = getattr(window, "seed_box", None)
    if seed_box is not None:
        seed_box.setValue(state.seed)
    window.statusBar().showMessage(f"Opened session {path}: {state.signals:,} signals; "
                                   "press Play to continue", 8000)
