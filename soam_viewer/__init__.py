"""soam_viewer: the interactive 3D explorer for soam_core (PyQt5 + pyvista).

Start it with ``soam-viewer [INPUT]`` or ``python -m soam_viewer``.  Only this
package imports Qt and pyvista; the core stays free of them.
"""

from __future__ import annotations

import os

os.environ.setdefault("QT_API", "pyqt5")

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
