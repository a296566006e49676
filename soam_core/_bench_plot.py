"""The per-job chart of ``soam bench``: units per state against signals ([P09] Fig. 11).

Drawn with matplotlib's Agg canvas directly (no pyplot, no GUI backend, no
global state), so it is safe in any process and never touches Qt.
"""

from __future__ import annotations

import numpy as np

from .export import atomic_open
from .states import STATE_NAMES, STATE_RGB, UnitState

__all__ = ["STATE_COLOURS", "write_units_chart"]

#: The lab GUI's state colours (spec §5.4), shared with the viewer.
STATE_COLOURS = STATE_RGB


def write_units_chart(path, history, *, title: str = "", first_convergence=None) -> None:
    """Write a PNG of the number of units in each state after each batch of signals.

    ``history`` is the runner's list of ``(signals, counts)`` with ``counts``
    an (8,) array indexed by :class:`UnitState`.  The file is written atomically.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.2), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    if history:
        x = np.array([h[0] for h in history], dtype=np.float64)
        C = np.array([np.asarray(h[1]) for h in history], dtype=np.int64).reshape(len(x), -1)
        marker = "o" if len(x) <= 40 else None
        for s in UnitState:
            if not C[:, s].any():
                continue
            rgb = tuple(c / 255 for c in STATE_COLOURS[s])
            ax.plot(x, C[:, s], color=rgb, lw=1.8, marker=marker, ms=3,
                    label=STATE_NAMES[s].replace("_", "-"))
        ax.plot(x, C.sum(axis=1), color="0.2", lw=1.0, ls="--", label="all units")
        if first_convergence:
            ax.axvline(first_convergence, color="0.5", lw=0.8, ls=":")
        ax.legend(loc="upper left", fontsize=8, frameon=False, ncol=2)
    else:
        ax.text(0.5, 0.5, "no signals were fed", ha="center", va="center",
                transform=ax.transAxes)
    ax.set_xlabel("signals")
    ax.set_ylabel("units")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4))
    ax.grid(True, color="0.9", lw=0.6)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png")
