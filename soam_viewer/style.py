"""Colours and view settings.  The core never knows about colours.

State colours are the lab GUI's ([JS] ``SOAMStateColorCodes``), which match the
paper's Fig. 7 and Fig. 11 (spec §5.4).
"""

from __future__ import annotations

from dataclasses import dataclass

from soam_core import UnitState
from soam_core.states import STATE_RGB as _CORE_STATE_RGB

#: UnitState -> (r, g, b) in 0..255 (the core's palette, spec §5.4).
STATE_RGB = _CORE_STATE_RGB

#: Human labels, in state order.
STATE_LABELS: dict[UnitState, str] = {
    UnitState.ACTIVE: "active",
    UnitState.HABITUATED: "habituated",
    UnitState.CONNECTED: "connected",
    UnitState.HALF_DISK: "half-disk",
    UnitState.DISK: "disk",
    UnitState.BOUNDARY: "boundary",
    UnitState.PATCH: "patch (stable)",
    UnitState.SINGULAR: "singular",
}


def state_colours_float() -> list[tuple[float, float, float]]:
    """The 8 colours in state order, as floats 0..1 (for VTK lookup tables)."""
    return [tuple(c / 255.0 for c in STATE_RGB[s]) for s in UnitState]


def state_colours_hex() -> list[str]:
    return ["#%02x%02x%02x" % STATE_RGB[s] for s in UnitState]


BACKGROUND = "#26282e"
BACKGROUND_TOP = "#44485a"
FACE_COLOUR = "#c9c3b6"
EDGE_COLOUR = "#101010"
INPUT_COLOUR = "#9aa4b8"
HIGHLIGHT_COLOUR = "#ffa500"
TOTAL_COLOUR = "#202020"


@dataclass
class ViewSettings:
    """Viewer-only settings (never part of SOAMParams)."""

    point_size: float = 9.0
    points_as_spheres: bool = True
    line_width: float = 1.5
    #: level of detail: above this many units, units are drawn as flat points and
    #: edges 1 px wide (on software GL sphere points and wide lines cost about a
    #: third of a frame at 5,000 units); 0 draws full detail at any size
    fast_draw_units: int = 3000
    face_opacity: float = 1.0
    input_point_size: float = 2.0
    max_input_points: int = 20000
    show_units: bool = True
    show_edges: bool = True
    show_faces: bool = True
    show_input: bool = False
    show_legend: bool = True
    max_fps: float = 30.0
    #: while the core runs flat out (speed "max"), drawing uses at most this fraction
    #: of one core (the GUI thread's drawing, compositing and chart, plus the software
    #: rasterizer's threads on Mesa llvmpipe), leaving the CPU to the core on small
    #: machines and software GL ...
    flat_out_cpu_share: float = 0.12
    #: ... and draws at most this many frames a second
    flat_out_fps: float = 20.0
    multi_samples: int = 0  # MSAA; 0 for software GL / CI, 4-8 on a real GPU
    chart_max_samples: int = 2000
