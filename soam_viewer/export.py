"""Writing files from the viewer: PNG, movies (MP4/GIF), networks (PLY/OBJ/VTP).

Every write is atomic: the data goes to a temporary sibling that is renamed
over the target only when complete (``soam_core.export.atomic_open``), so a
failed export never leaves a truncated file.  Failures raise
:class:`soam_core.export.ExportError` with a message naming the file.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from soam_core.export import ExportError, atomic_open, save_network
from soam_core.topology import orient_triangles

__all__ = ["write_png", "write_qimage", "MovieRecorder", "save_network_file",
           "NETWORK_FILTERS", "MOVIE_FORMATS", "ExportError"]

NETWORK_FILTERS = "PLY with state (*.ply);;Wavefront OBJ (*.obj);;VTK PolyData (*.vtp)"
MOVIE_FORMATS = (".mp4", ".gif")


def write_png(path, image: np.ndarray) -> None:
    """Write an (h, w, 3|4) uint8 array as PNG, atomically."""
    import imageio.v3 as iio

    data = iio.imwrite("<bytes>", np.ascontiguousarray(image), extension=".png")
    with atomic_open(path, "wb") as fh:
        fh.write(data)


def write_qimage(path, image) -> None:
    """Write a QImage/QPixmap as PNG, atomically."""
    from qtpy import QtCore

    buf = QtCore.QBuffer()
    buf.open(QtCore.QIODevice.WriteOnly)
    if not image.save(buf, "PNG"):
        raise ExportError(f"{path}: could not encode the image as PNG")
    with atomic_open(path, "wb") as fh:
        fh.write(bytes(buf.data()))


def _temp_sibling(path: Path) -> Path:
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ExportError(f"{path}: folder {parent} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".part" + path.suffix,
                                   dir=parent)
    except OSError as e:
        raise ExportError(f"{path}: cannot write in {parent} ({e.strerror})") from None
    os.close(fd)
    return Path(tmp)


class MovieRecorder:
    """Record the 3D view as MP4 (H.264 through imageio-ffmpeg) or GIF.

    Frames are appended by the scene after each drawn frame (``write``).  The
    movie is written to a temporary file and renamed on :meth:`close`.
    Playback runs at ``fps``; each frame is one drawn snapshot, so with
    speed = N signals per frame the movie shows N signals per movie frame.
    """

    def __init__(self, path, fps: int = 30, quality: int = 7):
        self.path = Path(path)
        ext = self.path.suffix.lower()
        if ext not in MOVIE_FORMATS:
            raise ExportError(f"{path}: unknown movie format {ext!r}; use .mp4 or .gif")
        try:
            import imageio  # noqa: F401
            if ext == ".mp4":
                import imageio_ffmpeg  # noqa: F401
        except ImportError as e:
            raise ExportError(f"{path}: movie export needs {e.name}: "
                              "pip install imageio imageio-ffmpeg") from None
        self.fps = int(fps)
        self.quality = int(quality)
        self.frames = 0
        self._tmp = _temp_sibling(self.path)
        self._plotter = None
        self.active = False

    def start(self, plotter) -> None:
        try:
            if self.path.suffix.lower() == ".mp4":
                # macro_block_size=2: any even frame size is encoded as is
                plotter.open_movie(str(self._tmp), framerate=self.fps, quality=self.quality,
                                   macro_block_size=2)
            else:
                plotter.open_gif(str(self._tmp), fps=self.fps, subrectangles=True)
        except Exception as e:
            self._discard()
            raise ExportError(f"{self.path}: cannot start the movie ({e})") from None
        self._plotter = plotter
        self.active = True

    def write(self, plotter) -> None:
        """Render the view and append it as one frame."""
        if not self.active:
            plotter.render()
            return
        try:
            plotter.write_frame()
        except Exception as e:
            self.abort()
            raise ExportError(f"{self.path}: writing frame {self.frames + 1} failed ({e})") \
                from None
        self.frames += 1

    def close(self) -> Path | None:
        """Finish the file; returns its path (None if no frame was written)."""
        if self._plotter is None:
            return None
        self.active = False
        w = getattr(self._plotter, "mwriter", None)
        self._plotter.mwriter = None
        self._plotter = None
        try:
            if w is not None:
                w.close()
        except Exception as e:
            self._discard()
            raise ExportError(f"{self.path}: finishing the movie failed ({e})") from None
        if self.frames == 0:
            self._discard()
            return None
        os.replace(self._tmp, self.path)
        os.chmod(self.path, 0o644)
        return self.path

    def abort(self) -> None:
        self.active = False
        w = getattr(self._plotter, "mwriter", None) if self._plotter is not None else None
        if self._plotter is not None:
            self._plotter.mwriter = None
            self._plotter = None
        if w is not None:
            try:
                w.close()
            except Exception:
                pass
        self._discard()

    def _discard(self) -> None:
        try:
            self._tmp.unlink()
        except OSError:
            pass


def save_network_file(path, snapshot) -> None:
    """Save a snapshot's network by extension: .ply (with per-unit state,
    firing and threshold), .obj, or .vtp (points, lines, triangles and arrays)."""
    path = Path(path)
    ext = path.suffix.lower()
    s = snapshot
    P = s.original_positions()
    tris = s.triangles
    if s.params.dim == 2 and len(tris):
        tris, _ = orient_triangles(tris)
    if ext in (".ply", ".obj"):
        save_network(path, P, s.edges, tris, s.states, s.params.dim, firing=s.firing,
                     thresholds=s.thresholds)
        return
    if ext != ".vtp":
        raise ExportError(f"{path}: unknown format {ext!r}; use .ply, .obj or .vtp")
    from ._polydata import network_polydata

    mesh = network_polydata(P, s.edges, tris if s.params.dim == 2 else np.zeros((0, 3), int),
                            s.states, firing=s.firing, thresholds=s.thresholds)
    tmp = _temp_sibling(path)
    try:
        mesh.save(str(tmp), binary=True)
        os.replace(tmp, path)
        os.chmod(path, 0o644)
    except Exception as e:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise ExportError(f"{path}: write failed ({e})") from None


def history_csv(history) -> str:
    """CSV text of (signals, counts(8)) rows: signals, one column per state, total."""
    from soam_core import STATE_NAMES

    out = io.StringIO()
    out.write("signals," + ",".join(STATE_NAMES) + ",total\n")
    for sig, counts in history:
        c = [int(x) for x in counts]
        out.write(f"{int(sig)}," + ",".join(map(str, c)) + f",{sum(c)}\n")
    return out.getvalue()
