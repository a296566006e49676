"""Colours and view settings.  The core never knows about colours.

State colours keep the hues of the paper's Fig. 7 and Fig. 11 (spec §5.4; the
core's ``STATE_RGB`` is the lab GUI's exact palette) but spread their lightness
so that all eight stay apart, also for colour-blind viewers: Fig. 7's disk red
#ff0000 and patch dark red #bf0000 are 24 ΔE apart (CIE76) and collapse on
shaded spheres; under a deuteranopia simulation the closest pair of the original
palette is 9 ΔE apart.  This palette keeps every pair at least 20 ΔE apart in
normal vision and under the Machado et al. (2009) protanopia, deuteranopia and
tritanopia simulations (``tests/viewer/test_colours.py``), and every colour
away from the 3D view's dark background and the chart's white.
"""

from __future__ import annotations

from dataclasses import dataclass

from soam_core import UnitState
from soam_core.states import STATE_RGB as _CORE_STATE_RGB

#: The paper's palette (Fig. 7), as the core has it.
FIG7_RGB = _CORE_STATE_RGB

#: UnitState -> (r, g, b) in 0..255: Fig. 7's hues, told apart by lightness too.
STATE_RGB: dict[UnitState, tuple[int, int, int]] = {
    UnitState.ACTIVE: (0, 225, 191),       # cyan (light)
    UnitState.HABITUATED: (46, 165, 64),   # green (middle)
    UnitState.CONNECTED: (235, 239, 61),   # yellow (lightest)
    UnitState.HALF_DISK: (252, 19, 255),   # magenta (bright)
    UnitState.DISK: (236, 38, 23),         # red (bright)
    UnitState.BOUNDARY: (110, 35, 124),    # purple (dark)
    UnitState.PATCH: (115, 29, 14),        # dark red (dark)
    UnitState.SINGULAR: (32, 3, 200),      # blue
}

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
#: the 3D legend: white labels on a dark panel (0..1 floats)
LEGEND_BACKGROUND = (0.09, 0.09, 0.11)
LEGEND_TEXT = (1.0, 1.0, 1.0)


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
    #: the timeline keeps the last this many drawn frames ...
    timeline_recent: int = 300
    #: ... plus an even sample of the whole run of at most this many
    timeline_sparse: int = 200
    #: flat out (frames drawn ~once a second), a snapshot is taken for the timeline
    #: alone at most this often (seconds) ...
    timeline_flat_out_s: float = 0.25
    #: ... and less often for big networks, so that these snapshots (about 2 us a
    #: unit in the worker) take at most this share of its time
    timeline_flat_out_share: float = 0.03
