"""The 3D view: one ``QtInteractor`` whose meshes are updated in place.

Only the GUI thread calls into this module.  Each frame swaps the points,
cells and state scalars of persistent PolyData objects and renders once;
actors are created once per input.  The units, edges and triangles share one
``vtkPoints`` whose data is the frame's float32 array itself (no copy); the
vertex, line and triangle cell arrays are built with numpy in one go, and only
when the snapshot's unit count, edges or triangles changed.  Unit colours are
categorical (fixed lookup table over the 8 states), so the colour of a state
never shifts as states appear and disappear.
"""

from __future__ import annotations

import numpy as np
import pyvista as pv
from pyvistaqt import QtInteractor
from qtpy import QtCore, QtWidgets
from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkCellArray
from vtkmodules.vtkRenderingCore import vtkMapper, vtkPointPicker

from soam_core.export import ExportError

from . import _polydata as P
from .legend import StateLegend
from .style import (BACKGROUND, BACKGROUND_TOP, EDGE_COLOUR, FACE_COLOUR, HIGHLIGHT_COLOUR,
                    INPUT_COLOUR, ViewSettings, state_colours_hex)

__all__ = ["SceneView"]

# lines and points drawn over coincident faces
vtkMapper.SetResolveCoincidentTopologyToPolygonOffset()


def accept_local_file_drag(event) -> None:
    """Accept a drag that carries at least one local file."""
    if any(u.isLocalFile() for u in event.mimeData().urls()):
        event.acceptProposedAction()


def take_dropped_file(event) -> str | None:
    """The first local file of a drop (accepting the drop), or None."""
    for u in event.mimeData().urls():
        if u.isLocalFile():
            event.acceptProposedAction()
            return u.toLocalFile()
    return None


def _cells(conn: np.ndarray, k: int) -> tuple[vtkCellArray, tuple]:
    """A vtkCellArray of cells of ``k`` points each, on numpy buffers (no copy).
    Returns the cell array and the numpy arrays VTK reads (keep them alive)."""
    conn = np.ascontiguousarray(conn, dtype=np.int64).ravel()
    offsets = np.arange(0, conn.size + 1, k, dtype=np.int64)
    ca = vtkCellArray()
    ca.SetData(numpy_to_vtkIdTypeArray(offsets, deep=False),
               numpy_to_vtkIdTypeArray(conn, deep=False))
    return ca, (offsets, conn)


def _same(a, b) -> bool:
    return a is b or (b is not None and a.shape == b.shape and np.array_equal(a, b))


class _Interactor(QtInteractor):
    """QtInteractor whose drag-and-drop loads the file as the SOAM's input
    (pyvista's own drop handler would add it as a raw extra mesh)."""

    file_dropped = QtCore.Signal(str)

    def dragEnterEvent(self, event):  # noqa: N802
        accept_local_file_drag(event)

    def dropEvent(self, event):  # noqa: N802
        path = take_dropped_file(event)
        if path:
            self.file_dropped.emit(path)


class SceneView(QtWidgets.QWidget):
    """Owns the render widget; ``show_frame(frame)`` draws the newest snapshot."""

    #: a unit was clicked: its index in the drawn snapshot (-1: nothing)
    unit_picked = QtCore.Signal(int)
    file_dropped = QtCore.Signal(str)
    #: emitted after each drawn frame: (serial, seconds the draw took)
    frame_drawn = QtCore.Signal(int, float)
    #: writing a movie frame failed: the message (the recorder is detached first)
    recording_failed = QtCore.Signal(str)

    def __init__(self, settings: ViewSettings | None = None, parent=None):
        super().__init__(parent)
        self.settings = settings or ViewSettings()
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        self.plotter = _Interactor(self, auto_update=False,
                                   multi_samples=self.settings.multi_samples)
        # A native window for the 3D view: Qt then composites (clears, textures, swaps)
        # only this widget's window per frame instead of the whole top-level window,
        # which on software GL saved ~10-15 ms a frame; the other widgets repaint
        # through the ordinary raster path when they change.
        self.plotter.setAttribute(QtCore.Qt.WA_NativeWindow)
        self.plotter.setAcceptDrops(True)
        self.plotter.file_dropped.connect(self.file_dropped)
        lay.addWidget(self.plotter)
        self.plotter.theme.allow_empty_mesh = True
        self.plotter.set_background(BACKGROUND, top=BACKGROUND_TOP)
        # one headlight instead of pyvista's 5-light kit: ~1/3 less per frame on software GL
        self.plotter.remove_all_lights()
        self.plotter.add_light(pv.Light(light_type="headlight"))
        self.recorder = None  # export.MovieRecorder while recording
        self.caption_note = ""  # a second caption line (tracking: the frame and its χ)
        self.up_axis = "z"
        self.projection: P.Projection | None = None
        self.source = None
        self.frame = None  # the drawn Frame
        self.frames_drawn = 0
        self.selected: int = -1
        self._selected_pos: np.ndarray | None = None
        self._meshes: dict[str, pv.PolyData] = {}
        self._actors: dict[str, object] = {}
        # units/edges/faces share these points; the numpy arrays VTK reads are kept
        # in _keep, and the topology last set per layer in _topo
        self._points = vtkPoints()
        self._keep: dict[str, object] = {}
        self._topo: dict[str, object] = {}
        self._fast: bool | None = None  # level of detail in force (None: not applied yet)
        self._legend = None
        self._press_pos = None
        self._picker = vtkPointPicker()
        self._picker.SetTolerance(0.01)
        self._picker.PickFromListOn()
        self.plotter.installEventFilter(self)
        self._closed = False
        self._build_actors()
        self.set_legend_visible(self.settings.show_legend)

    # ------------------------------------------------------------------ actors
    def _build_actors(self) -> None:
        s = self.settings
        pl = self.plotter
        empty = np.zeros((0, 3), dtype=np.float32)
        m = P.points_polydata(empty)
        self._meshes["input"] = m
        self._actors["input"] = pl.add_mesh(m, color=INPUT_COLOUR, point_size=s.input_point_size,
                                            render_points_as_spheres=False, name="input",
                                            pickable=False, lighting=False, opacity=0.6)
        m = P.faces_polydata(empty, np.zeros((0, 3), int))
        self._meshes["faces"] = m
        self._actors["faces"] = pl.add_mesh(m, color=FACE_COLOUR, opacity=s.face_opacity,
                                            name="faces", pickable=False, smooth_shading=False,
                                            specular=0.2)
        m = P.edges_polydata(empty, np.zeros((0, 2), int))
        self._meshes["edges"] = m
        self._actors["edges"] = pl.add_mesh(m, color=EDGE_COLOUR, line_width=s.line_width,
                                            name="edges", pickable=False, lighting=False)
        m = P.points_polydata(empty, np.zeros(0, np.uint8))
        self._meshes["units"] = m
        self._actors["units"] = pl.add_mesh(
            m, scalars="state", cmap=state_colours_hex(), clim=(-0.5, 7.5), n_colors=8,
            show_scalar_bar=False, point_size=s.point_size,
            render_points_as_spheres=s.points_as_spheres, name="units", pickable=True)
        m = P.edges_polydata(empty, np.zeros((0, 2), int))
        self._meshes["link"] = m
        self._actors["link"] = pl.add_mesh(m, color=HIGHLIGHT_COLOUR, line_width=5,
                                           name="link", pickable=False, lighting=False)
        m = P.points_polydata(empty)
        self._meshes["sel"] = m
        # the clicked unit: a big ball in the link's orange (white vanished on the light
        # triangles), drawn over the surface it sits in
        self._actors["sel"] = pl.add_mesh(m, color=HIGHLIGHT_COLOUR,
                                          point_size=2.2 * s.point_size,
                                          render_points_as_spheres=True, name="sel",
                                          pickable=False, lighting=False)
        for k in ("units", "edges", "faces"):
            self._meshes[k].SetPoints(self._points)
        self._set_points(empty)
        self._picker.AddPickList(self._actors["units"])
        self._caption = pl.add_text("", position="lower_left", font_size=9, color="white",
                                    name="caption")
        for k in ("input", "faces", "edges", "units"):
            self._actors[k].SetVisibility(getattr(s, "show_" + k))

    def set_legend_visible(self, on: bool) -> None:
        self.settings.show_legend = on
        if self._legend is None:
            self._legend = StateLegend(self.plotter.renderer)
            self._place_legend(force=True)
            # every render (ours, a resize's, the interactor's) first checks the size
            self.plotter.renderer.AddObserver("StartEvent", lambda *a: self._place_legend())
        self._legend.set_visible(on)
        self.render()

    def _place_legend(self, force: bool = False) -> None:
        """Keep the legend in the top right corner at its pixel size (on resize)."""
        if self._legend is None:
            return
        size = tuple(self.plotter.render_window.GetSize())
        if force or size != self._legend.size:
            self._legend.place(*size)

    # ------------------------------------------------------------------ input
    def set_source(self, source, projection: str | None = None) -> None:
        """Show a new input: its points, a fresh camera, and no network yet."""
        self.source = source
        self.frame = None
        self.clear_selection()
        pts = source.display_points(self.settings.max_input_points, seed=0)
        modes = P.projection_modes(source.ambient_dim)
        mode = projection if projection in modes else modes[0]
        self._input_points = pts
        self.projection = P.make_projection(mode, source.ambient_dim, pts)
        self._update_input()
        self._clear_network()
        self._update_caption()
        self.reset_camera()

    def set_projection(self, mode: str) -> None:
        if self.source is None:
            return
        self.projection = P.make_projection(mode, self.source.ambient_dim, self._input_points)
        self._update_input()
        self._update_caption()
        if self.frame is not None:
            self._update_network(self.frame.snapshot)
        self.reset_camera()

    def _update_input(self) -> None:
        self._meshes["input"].copy_from(P.points_polydata(self.projection(self._input_points)))

    def _update_caption(self) -> None:
        if self.source is None:
            return
        d = self.source.ambient_dim
        txt = f"{self.source.name}  (R^{d})"
        if d > 3:
            txt += f"  shown through {self.projection.mode}"
        if self.caption_note:
            txt += "\n" + self.caption_note
        self._caption.SetText(0, txt)

    def set_caption_note(self, text: str) -> None:
        """A second line under the input's name (drawn, and recorded, with the view)."""
        if text != self.caption_note:
            self.caption_note = text
            self._update_caption()

    def set_input_points(self, source) -> None:
        """Show ``source``'s points in the current projection, camera kept (tracking:
        the frame the signals now come from)."""
        if self.projection is None:
            return
        self._input_points = source.display_points(self.settings.max_input_points, seed=0)
        self._update_input()

    # ------------------------------------------------------------------ frames
    def show_frame(self, frame) -> None:
        """Draw ``frame`` (a controller.Frame): swap the data and render once."""
        if self._closed:
            return
        t0 = QtCore.QElapsedTimer()
        t0.start()
        self.frame = frame
        self._update_network(frame.snapshot)
        self.render()
        self.frames_drawn += 1
        self.frame_drawn.emit(frame.serial, t0.nsecsElapsed() * 1e-9)

    def _update_network(self, snap) -> None:
        X = self.projection(snap.positions) if self.projection else snap.positions[:, :3]
        X = self._set_points(X)
        n = len(X)
        self._set_detail(n)
        st = np.ascontiguousarray(snap.states, dtype=np.uint8)
        if self._topo.get("units") != n:
            self._set_cells("units", np.arange(n, dtype=np.int64), 1)
            self._topo["units"] = n
        self._set_states(st)
        if self._actors["edges"].GetVisibility():
            self._set_topology("edges", snap.edges, 2)
        if self._actors["faces"].GetVisibility():
            self._set_topology("faces", snap.triangles, 3)
        if self.selected >= 0:
            self._track_selection(snap, X)

    def _set_points(self, X) -> np.ndarray:
        """Make ``X`` (float32, (n, 3)) the shared points of units, edges and faces."""
        X = np.ascontiguousarray(X, dtype=np.float32).reshape(-1, 3)
        self._points.SetData(numpy_to_vtk(X, deep=False))
        self._keep["points"] = X
        self._points.Modified()
        return X

    def _set_states(self, st: np.ndarray) -> None:
        """The units' ``state`` scalars (uint8, mapped through the 8-colour table)."""
        arr = numpy_to_vtk(st, deep=False)
        arr.SetName("state")
        self._keep["state"] = st
        pd = self._meshes["units"].GetPointData()
        pd.AddArray(arr)
        pd.SetActiveScalars("state")
        self._meshes["units"].Modified()

    def _set_cells(self, layer: str, conn: np.ndarray, k: int) -> None:
        ca, self._keep[layer] = _cells(conn, k)
        m = self._meshes[layer]
        if k == 1:
            m.SetVerts(ca)
        elif k == 2:
            m.SetLines(ca)
        else:
            m.SetPolys(ca)

    def _set_topology(self, layer: str, cells: np.ndarray, k: int) -> None:
        """Rebuild a layer's cells only when they differ from the drawn ones; the
        mesh is marked modified either way, since its (shared) points moved."""
        cells = np.asarray(cells).reshape(-1, k)
        if not _same(cells, self._topo.get(layer)):
            self._set_cells(layer, cells, k)
            self._topo[layer] = cells
        self._meshes[layer].Modified()

    def clear_network(self) -> None:
        """Show no network (a new run before its first frame); the input stays."""
        self.frame = None
        self.clear_selection()
        self._clear_network()
        self.render()

    def _clear_network(self) -> None:
        self._set_points(np.zeros((0, 3), np.float32))
        for layer, k in (("units", 1), ("edges", 2), ("faces", 3)):
            self._set_cells(layer, np.zeros(0, np.int64), k)
            self._topo.pop(layer, None)
        self._set_states(np.zeros(0, np.uint8))
        for k in ("edges", "faces"):
            self._meshes[k].Modified()

    def render(self) -> None:
        if self._closed:
            return
        if self.recorder is not None and self.recorder.active:
            try:
                self.recorder.write(self.plotter)  # renders, then appends the frame
            except ExportError as e:
                self.recorder = None
                self.recording_failed.emit(str(e))
        else:
            self.plotter.render()

    # ------------------------------------------------------------------ layers
    def set_visible(self, layer: str, on: bool) -> None:
        setattr(self.settings, "show_" + layer, on)
        self._actors[layer].SetVisibility(bool(on))
        if on and self.frame is not None and layer in ("edges", "faces"):
            self._update_network(self.frame.snapshot)
        self.render()

    def is_visible(self, layer: str) -> bool:
        return bool(self._actors[layer].GetVisibility())

    def set_face_opacity(self, opacity: float) -> None:
        self.settings.face_opacity = float(opacity)
        self._actors["faces"].GetProperty().SetOpacity(float(opacity))
        self.render()

    def set_point_size(self, size: float) -> None:
        self.settings.point_size = float(size)
        self._actors["units"].GetProperty().SetPointSize(float(size))
        self._actors["sel"].GetProperty().SetPointSize(2.2 * float(size))
        self.render()

    def set_points_as_spheres(self, on: bool) -> None:
        self.settings.points_as_spheres = bool(on)
        self._apply_detail()
        self.render()

    def set_fast_draw_units(self, n: int) -> None:
        """Level of detail: draw flat points and 1 px edges above ``n`` units (0: never)."""
        self.settings.fast_draw_units = max(0, int(n))
        if self.frame is not None:
            self._set_detail(self.frame.snapshot.n_units)
        self.render()

    @property
    def fast_drawing(self) -> bool:
        return bool(self._fast)

    def _set_detail(self, n_units: int) -> None:
        lim = self.settings.fast_draw_units
        fast = lim > 0 and n_units > lim
        if fast != self._fast:
            self._fast = fast
            self._apply_detail()

    def _apply_detail(self) -> None:
        s = self.settings
        fast = self.fast_drawing
        self._actors["units"].GetProperty().SetRenderPointsAsSpheres(
            bool(s.points_as_spheres and not fast))
        self._actors["edges"].GetProperty().SetLineWidth(1.0 if fast else float(s.line_width))
        # the gradient background costs llvmpipe a full-window pass each frame
        self.plotter.renderer.SetGradientBackground(not fast)

    # ------------------------------------------------------------------ camera
    def reset_camera(self) -> None:
        b = self._meshes["input"].bounds
        if self._meshes["input"].n_points:
            self.plotter.reset_camera(render=False, bounds=b)
        else:
            self.plotter.reset_camera(render=False)
        self.render()

    def set_up_axis(self, axis: str) -> None:
        """"z" or "y": which axis points up on screen; shows the isometric view."""
        if axis not in ("y", "z"):
            raise ValueError(f"unknown up axis {axis!r}")
        self.up_axis = axis
        self.view("iso")

    def view(self, name: str) -> None:
        """Standard views: +x -x +y -y +z -z iso, with ``up_axis`` up where it can be."""
        pl = self.plotter
        neg = name.startswith("-")
        axis = name.lstrip("+-")
        if axis not in ("iso", "x", "y", "z"):
            raise ValueError(f"unknown view {name!r}")
        if self.up_axis == "z":
            if axis == "iso":
                pl.view_isometric(render=False)
            elif axis == "x":
                pl.view_yz(negative=neg, render=False)
            elif axis == "y":
                pl.view_xz(negative=neg, render=False)
            else:
                pl.view_xy(negative=neg, render=False)
        else:  # Y up (most mesh files): looking along Y, Z points up instead
            vec = {"iso": (1, 1, 1), "x": (1, 0, 0), "y": (0, 1, 0), "z": (0, 0, 1)}[axis]
            if neg:
                vec = tuple(-c for c in vec)
            up = (0, 0, -1) if axis == "y" else (0, 1, 0)
            pl.view_vector(vec, viewup=up, render=False)
        self.reset_camera()

    # ------------------------------------------------------------------ picking
    def eventFilter(self, obj, ev):  # noqa: N802 - Qt API
        t = ev.type()
        if t == QtCore.QEvent.MouseButtonPress and ev.button() == QtCore.Qt.LeftButton:
            self._press_pos = ev.pos()
        elif t == QtCore.QEvent.MouseButtonRelease and ev.button() == QtCore.Qt.LeftButton:
            p0, self._press_pos = self._press_pos, None
            if p0 is not None and (ev.pos() - p0).manhattanLength() <= 3:
                self.pick_at(ev.pos().x(), ev.pos().y())
        return False

    def pick_at(self, x: int, y: int) -> int:
        """Select the unit under widget pixel (x, y) (Qt coordinates, y down)."""
        if self.frame is None or self._closed:
            return -1
        ratio = self.plotter.devicePixelRatioF()
        h = self.plotter.render_window.GetSize()[1]
        ok = self._picker.Pick(x * ratio, h - 1 - y * ratio, 0, self.plotter.renderer)
        i = int(self._picker.GetPointId()) if ok else -1
        if i >= self.frame.snapshot.n_units:
            i = -1
        self.select(i)
        self.unit_picked.emit(i)
        return i

    def unit_display_xy(self, i: int) -> tuple[int, int]:
        """Widget pixel (Qt coordinates) where unit ``i`` is drawn (for tests)."""
        ren = self.plotter.renderer
        x, y, z = self._meshes["units"].points[i]
        ren.SetWorldPoint(float(x), float(y), float(z), 1.0)
        ren.WorldToDisplay()
        dx, dy, _ = ren.GetDisplayPoint()
        ratio = self.plotter.devicePixelRatioF()
        h = self.plotter.render_window.GetSize()[1]
        return int(round(dx / ratio)), int(round((h - 1 - dy) / ratio))

    def select(self, i: int) -> None:
        if self.frame is None or i < 0:
            self.clear_selection()
            return
        self.selected = int(i)
        self._selected_pos = np.array(self.frame.snapshot.positions[i])
        X = self._meshes["units"].points
        self._set_highlight(self.frame.snapshot, X)
        self.render()

    def clear_selection(self) -> None:
        self.selected = -1
        self._selected_pos = None
        for k in ("link", "sel"):
            self._meshes[k].copy_from(P.points_polydata(np.zeros((0, 3), np.float32)))

    def _track_selection(self, snap, X) -> None:
        """Follow the selected unit into a new snapshot (units renumber): nearest unit."""
        if snap.n_units == 0:
            self.clear_selection()
            return
        d = np.linalg.norm(snap.positions - self._selected_pos, axis=1)
        self.selected = int(np.argmin(d))
        self._selected_pos = np.array(snap.positions[self.selected])
        self._set_highlight(snap, X)

    def _set_highlight(self, snap, X) -> None:
        i = self.selected
        nb, link = P.link_edges(snap.edges, i)
        spokes = np.stack([np.full(len(nb), i), nb], axis=1) if len(nb) else np.zeros((0, 2))
        self._link_spokes = spokes
        self._meshes["link"].copy_from(P.edges_polydata(X, link))
        self._meshes["sel"].copy_from(P.points_polydata(X[[i]]))

    # ------------------------------------------------------------------ images
    def screenshot(self) -> np.ndarray:
        """(h, w, 3) uint8 image of the 3D view, freshly rendered."""
        self.plotter.render()
        return np.asarray(self.plotter.screenshot(None, return_img=True))

    def close_scene(self) -> None:
        """Close the render window (after the worker has stopped)."""
        if self._closed:
            return
        if self.recorder is not None:
            self.recorder.close()
            self.recorder = None
        self._closed = True
        self.plotter.close()

