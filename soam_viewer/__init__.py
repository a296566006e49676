"""soam_viewer: the interactive 3D explorer for soam_core (PyQt5 + pyvista).

Start it with ``soam-viewer [INPUT]`` or ``python -m soam_viewer``.  Only this
package imports Qt and pyvista; the core stays free of them.
"""

from __future__ import annotations

import os

os.environ.setdefault("QT_API", "pyqt5")
# LP_NUM_THREADS (Mesa's software rasterizer, llvmpipe) is left to Mesa: one
# rasterizer thread per core.  On software GL that roughly halves a frame's wall time
# on 2 cores (the 20 fps at 5,000 units needs it).  The core's share is kept
# by the flat-out frame pacing, which counts the rasterizer threads' CPU time with
# the GUI thread's (_cputime.DrawClock).  LP_NUM_THREADS=0 (rasterize in the GUI
# thread) still works when set in the environment; hardware OpenGL ignores it.

_MISSING = []
for _mod in ("PyQt5", "pyvista", "pyvistaqt", "pyqtgraph"):
    try:
        __import__(_mod)
    except ImportError:  # pragma: no cover - depends on the environment
        _MISSING.append(_mod)
if _MISSING:  # pragma: no cover
    raise ImportError(
        f"soam_viewer needs {', '.join(_MISSING)}; install the viewer extra: "
        "pip install 'soam[viewer]'")

__all__ = ["main"]


def main(argv=None) -> int:
    from .app import main as _main

    return _main(argv)
