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

    Frames are appended by the scene after each drawn frame (``write``), or
    given as images (``append``, e.g. a replay of the timeline).  Every frame
    has the size of the first one: a view that changes size while recording
    (the end-of-run banner, a resized window) is scaled to fit and padded with
    the background colour, so the encoder never sees two sizes.  The movie is
    written to a temporary file and renamed on :meth:`close`; if writing a
    frame fails, the frames written so far are still saved (see
    :attr:`saved_after_error`) and :class:`ExportError` is raised.
    Playback runs at ``fps``; each frame is one drawn snapshot, so with
    speed = N signals per frame the movie shows N signals per movie frame.
    """

    def __init__(self, path, fps: int = 30, quality: int = 7,
                 size: tuple[int, int] | None = None, pad_rgb=(38, 40, 46)):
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
        #: (width, height) of every frame: the first frame's (even) size unless given
        self.size = None if size is None else (_even(size[0]), _even(size[1]))
        self.pad_rgb = tuple(int(c) for c in pad_rgb)
        #: frames that had to be scaled to the movie's size
        self.fitted = 0
        #: the path of the movie saved after a write error (None: no error, or nothing saved)
        self.saved_after_error: Path | None = None
        self._tmp = _temp_sibling(self.path)
        self._writer = None
        self.active = False

    @property
    def is_gif(self) -> bool:
        return self.path.suffix.lower() == ".gif"

    def start(self, plotter=None) -> None:
        """Open the encoder (``plotter`` is accepted for compatibility, not needed)."""
        from imageio import get_writer

        try:
            if self.is_gif:
                self._writer = _GifFrames()  # encoded at close, possibly in a thread
            else:
                # macro_block_size=2: any even frame size is encoded as is
                self._writer = get_writer(str(self._tmp), format="FFMPEG", fps=self.fps,
                                          quality=self.quality, macro_block_size=2)
        except Exception as e:
            self._discard()
            raise ExportError(f"{self.path}: cannot start the movie ({e})") from None
        self.active = True

    def write(self, plotter) -> None:
        """Render the view and append it as one frame."""
        plotter.render()
        if not self.active:
            return
        self.append(np.asarray(plotter.image))

    def fit(self, image: np.ndarray) -> np.ndarray:
        """``image`` (h, w, 3|4) as an RGB frame of the movie's size: scaled to fit,
        keeping its aspect ratio, and centred on the background colour."""
        img = np.ascontiguousarray(np.asarray(image)[..., :3], dtype=np.uint8)
        h, w = img.shape[:2]
        if self.size is None:
            self.size = (_even(w), _even(h))
        W, H = self.size
        if (w, h) == (W, H):
            return img
        self.fitted += 1
        if (w - W) in (0, 1) and (h - H) in (0, 1):  # an odd size cut to even
            return np.ascontiguousarray(img[:H, :W])
        from PIL import Image

        s = min(W / w, H / h)
        nw, nh = max(1, min(W, round(w * s))), max(1, min(H, round(h * s)))
        small = np.asarray(Image.fromarray(img).resize((nw, nh), Image.BILINEAR))
        out = np.empty((H, W, 3), np.uint8)
        out[:] = self.pad_rgb
        y0, x0 = (H - nh) // 2, (W - nw) // 2
        out[y0:y0 + nh, x0:x0 + nw] = small
        return out

    def append(self, image: np.ndarray) -> None:
        """Append one image as a frame (fitted to the movie's size)."""
        if not self.active:
            return
        try:
            self._writer.append_data(self.fit(image))
        except Exception as e:
            n = self.frames
            self.saved_after_error = self._finish_after_error()
            kept = (f"; the first {n} frames were saved to {self.saved_after_error}"
                    if self.saved_after_error else "")
            raise ExportError(f"{self.path}: writing frame {n + 1} failed ({e}){kept}") \
                from None
        self.frames += 1

    def close(self, background: bool = False) -> Path | None:
        """Finish the file; returns its path (None if no frame was written).

        With ``background`` a GIF is encoded in a thread (it takes seconds): close
        returns None at once, :attr:`progress` goes from 0 to 1, and :meth:`poll`
        tells when it is done (and raises its error, if any)."""
        if self._writer is None:
            return None
        self.active = False
        w, self._writer = self._writer, None
        if self.frames == 0:
            try:
                w.close()
            except Exception:
                pass
            self._discard()
            return None
        if background and isinstance(w, _GifFrames):
            import threading

            self.pending = True
            self._thread = threading.Thread(target=self._finish_gif, args=(w,),
                                            name="gif-encoder", daemon=True)
            self._thread.start()
            return None
        if isinstance(w, _GifFrames):
            self._finish_gif(w)
            return self.poll()
        try:
            w.close()
        except Exception as e:
            self._discard()
            raise ExportError(f"{self.path}: finishing the movie failed ({e})") from None
        os.replace(self._tmp, self.path)
        os.chmod(self.path, 0o644)
        return self.path

    #: a GIF is being encoded in the background
    pending = False
    #: 0..1 of the GIF encoding
    progress = 0.0
    _error = None
    _thread = None

    def _finish_gif(self, frames: "_GifFrames") -> None:
        try:
            frames.encode(self._tmp, self.fps, self._set_progress)
            os.replace(self._tmp, self.path)
            os.chmod(self.path, 0o644)
        except Exception as e:
            self._discard()
            self._error = f"{self.path}: finishing the movie failed ({e})"
        self.progress = 1.0
        self.pending = False

    def _set_progress(self, x: float) -> None:
        self.progress = float(x)

    def poll(self) -> Path | None:
        """After a background close: the path once written (None while encoding);
        raises ExportError if the encoding failed."""
        if self.pending:
            return None
        if self._error:
            raise ExportError(self._error)
        return self.path

    def wait(self, timeout: float | None = None) -> Path | None:
        if self._thread is not None:
            self._thread.join(timeout)
        return self.poll()

    def _finish_after_error(self) -> Path | None:
        try:
            return self.close()
        except Exception:
            self._discard()
            return None

    def abort(self) -> None:
        self.active = False
        w, self._writer = self._writer, None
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


class _GifFrames:
    """A GIF's frames, kept until :meth:`encode` (as imageio's GIF writer does too)."""

    def __init__(self):
        self.frames: list[np.ndarray] = []

    def append_data(self, img: np.ndarray) -> None:
        self.frames.append(np.ascontiguousarray(img))

    def close(self) -> None:
        self.frames = []

    def encode(self, path, fps: int, progress=None) -> None:
        """Palettize each frame (reporting progress), then write the animation."""
        from PIL import Image

        n = len(self.frames)
        pal = []
        for k, f in enumerate(self.frames):
            pal.append(Image.fromarray(f).quantize(256, method=Image.Quantize.MEDIANCUT,
                                                   dither=Image.Dither.NONE))
            if progress is not None:
                progress(0.9 * (k + 1) / n)
        self.frames = []
        with open(path, "wb") as fh:
            pal[0].save(fh, format="GIF", save_all=True, append_images=pal[1:], loop=0,
                        duration=max(20, round(1000 / fps)), disposal=1)
        if progress is not None:
            progress(1.0)


def _even(n) -> int:
    n = int(n)
    return max(2, n - (n % 2))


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
