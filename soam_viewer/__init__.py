"""soam_viewer: the interactive 3D explorer for soam_core (PyQt5 + pyvista).

Start it with ``soam-viewer [INPUT]`` or ``python -m soam_viewer``.  Only this
package imports Qt and pyvista; the core stays free of them.
"""

from __future__ import annotations

import os

os.environ.setdefault("QT_API", "pyqt5")
# Mesa's software rasterizer (llvmpipe) starts one thread per core by default, so on
# a small machine every frame takes CPU from the core's worker thread.  0 = rasterize
# in the GUI thread itself: drawing never uses more than the GUI's one core, and the
# GUI's CPU time (time.thread_time) includes it, which the flat-out frame pacing uses.
# llvmpipe reads it once, when the first GL context is made (QApplication / VTK), so
# it is set on import; an explicit LP_NUM_THREADS in the environment wins.  Hardware
# OpenGL ignores it.
os.environ.setdefault("LP_NUM_THREADS", "0")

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
