"""The 3D view's state legend: eight coloured bullets with white labels on a dark
panel, at a fixed font size in pixels (VTK's legend box scales its text with the
view, and its labels took the state colours, unreadable on light grey).

Made of VTK 2D actors in display coordinates; :meth:`StateLegend.place` puts it
in the top right corner and is called whenever the view's size changed.
"""

from __future__ import annotations

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
from vtkmodules.vtkRenderingCore import vtkActor2D, vtkPolyDataMapper2D, vtkTextActor

from soam_core import UnitState

from .style import LEGEND_BACKGROUND, LEGEND_TEXT, STATE_LABELS, state_colours_float

__all__ = ["StateLegend"]


class StateLegend:
    def __init__(self, renderer, font_size: int = 12, margin: int = 10):
        self.renderer = renderer
        self.font_size = int(font_size)
        self.margin = int(margin)
        self.size = (0, 0)
        self._bg_pts = vtkPoints()
        self._bg_pts.SetNumberOfPoints(4)
        poly = vtkPolyData()
        poly.SetPoints(self._bg_pts)
        cells = vtkCellArray()
        cells.InsertNextCell(4, [0, 1, 2, 3])
        poly.SetPolys(cells)
        mapper = vtkPolyDataMapper2D()
        mapper.SetInputData(poly)
        self.background = vtkActor2D()
        self.background.SetMapper(mapper)
        self.background.GetProperty().SetColor(*LEGEND_BACKGROUND)
        self.background.GetProperty().SetOpacity(0.82)
        # the bullets: one square per state, coloured by cell (VTK's fonts have no "●")
        self._sq_pts = vtkPoints()
        self._sq_pts.SetNumberOfPoints(4 * 8)
        sq = vtkPolyData()
        sq.SetPoints(self._sq_pts)
        cells = vtkCellArray()
        for k in range(8):
            cells.InsertNextCell(4, [4 * k, 4 * k + 1, 4 * k + 2, 4 * k + 3])
        sq.SetPolys(cells)
        rgb = np.array([[round(255 * c) for c in col] for col in state_colours_float()],
                       dtype=np.uint8)
        arr = numpy_to_vtk(rgb, deep=True)
        arr.SetName("rgb")
        sq.GetCellData().SetScalars(arr)
        m2 = vtkPolyDataMapper2D()
        m2.SetInputData(sq)
        m2.SetScalarModeToUseCellData()
        m2.SetColorModeToDirectScalars()
        self.bullets = vtkActor2D()
        self.bullets.SetMapper(m2)
        self._squares = sq
        self.labels = [self._text(STATE_LABELS[st], LEGEND_TEXT, self.font_size)
                       for st in UnitState]
        self.actors = [self.background, self.bullets, *self.labels]
        for a in self.actors:
            renderer.AddViewProp(a)

    @staticmethod
    def _text(s, rgb, size):
        a = vtkTextActor()
        a.SetInput(s)
        a.SetTextScaleModeToNone()  # a fixed size in pixels, whatever the view's size
        p = a.GetTextProperty()
        p.SetFontSize(int(size))
        p.SetColor(*rgb)
        p.SetFontFamilyToArial()
        p.SetVerticalJustificationToCentered()
        p.ShadowOff()
        return a

    @property
    def row_height(self) -> int:
        return int(round(self.font_size * 1.55))

    @property
    def box(self) -> tuple[int, int]:
        """(width, height) of the panel in pixels."""
        return 9 * self.font_size + 24, 8 * self.row_height + 10

    def place(self, width: int, height: int) -> None:
        """Put the panel in the top right corner of a view of ``width`` x ``height``."""
        self.size = (int(width), int(height))
        bw, bh = self.box
        x0 = width - self.margin - bw
        y1 = height - self.margin
        y0 = y1 - bh
        for i, (x, y) in enumerate(((x0, y0), (x0 + bw, y0), (x0 + bw, y1), (x0, y1))):
            self._bg_pts.SetPoint(i, x, y, 0)
        self._bg_pts.Modified()
        rh = self.row_height
        a = self.font_size * 0.8  # the square's side
        for k, t in enumerate(self.labels):
            yc = y1 - 5 - rh * k - rh / 2
            xs, ys = x0 + 8, yc - a / 2
            for i, (x, y) in enumerate(((xs, ys), (xs + a, ys), (xs + a, ys + a), (xs, ys + a))):
                self._sq_pts.SetPoint(4 * k + i, x, y, 0)
            t.SetPosition(x0 + 8 + a + 8, yc)
        self._sq_pts.Modified()
        self._squares.Modified()

    def set_visible(self, on: bool) -> None:
        for a in self.actors:
            a.SetVisibility(bool(on))

    def remove(self) -> None:
        for a in self.actors:
            self.renderer.RemoveViewProp(a)
