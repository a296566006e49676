"""Writing results: PLY with per-vertex state, OBJ, JSON; every write is atomic.

A file is written to a temporary sibling and renamed over the target only
when complete, so a failed export never leaves a partial file behind.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

__all__ = ["ExportError", "atomic_open", "atomic_write_text", "json_default", "write_ply",
           "write_obj", "save_network", "NETWORK_FORMATS"]

NETWORK_FORMATS = (".ply", ".obj")


class ExportError(OSError):
    """A result could not be written; the message names the file and the cause."""


@contextmanager
def atomic_open(path, mode: str = "wb"):
    """Open a temporary file beside ``path``; rename it to ``path`` on success."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ExportError(f"{path}: folder {parent} does not exist")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=parent)
    except OSError as e:
        raise ExportError(f"{path}: cannot write in {parent} ({e.strerror})") from None
    try:
        with os.fdopen(fd, mode) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        os.chmod(path, 0o644)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError) and not isinstance(e, ExportError):
            raise ExportError(f"{path}: write failed ({e.strerror or e})") from None
        raise


def atomic_write_text(path, text: str) -> None:
    with atomic_open(path, "w") as fh:
        fh.write(text)


def json_default(o):
    """``json.dumps(..., default=json_default)``: NumPy scalars and arrays as plain
    numbers and lists, paths as strings; anything else is a TypeError."""
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


def _coords3(P: np.ndarray) -> np.ndarray:
    if P.shape[1] >= 3:
        return P[:, :3]
    return np.hstack([P, np.zeros((len(P), 3 - P.shape[1]))])


def write_ply(path, positions, *, triangles=None, edges=None, states=None, extra=None) -> None:
    """Binary little-endian PLY: vertices (x, y, z, then any further coordinates
    as ``c3``, ``c4``, … and the per-vertex properties), faces, and edges
    (as an ``edge`` element, for curves)."""
    P = np.asarray(positions, dtype=np.float64)
    n, d = P.shape
    fields = [("x", "f8"), ("y", "f8"), ("z", "f8")] + [(f"c{i}", "f8") for i in range(3, d)]
    cols = [_coords3(P)[:, i] for i in range(3)] + [P[:, i] for i in range(3, d)]
    props = ["double x", "double y", "double z"] + [f"double c{i}" for i in range(3, d)]
    if states is not None:
        fields.append(("state", "u1"))
        cols.append(np.asarray(states, dtype=np.uint8))
        props.append("uchar state")
    for name, arr in (extra or {}).items():
        fields.append((name, "f8"))
        cols.append(np.asarray(arr, dtype=np.float64))
        props.append(f"double {name}")
    vert = np.zeros(n, dtype=[(k, "<" + t) for k, t in fields])
    for (k, _), c in zip(fields, cols):
        vert[k] = c
    header = ["ply", "format binary_little_endian 1.0", "comment written by soam",
              f"element vertex {n}"] + [f"property {p}" for p in props]
    T = None if triangles is None else np.asarray(triangles, dtype=np.int32).reshape(-1, 3)
    E = None if edges is None else np.asarray(edges, dtype=np.int32).reshape(-1, 2)
    if T is not None:
        header += [f"element face {len(T)}", "property list uchar int vertex_indices"]
    if E is not None:
        header += [f"element edge {len(E)}", "property int vertex1", "property int vertex2"]
    header.append("end_header")
    with atomic_open(path, "wb") as fh:
        fh.write(("\n".join(header) + "\n").encode("ascii"))
        fh.write(vert.tobytes())
        if T is not None:
            face = np.zeros(len(T), dtype=[("n", "u1"), ("v", "<i4", (3,))])
            face["n"] = 3
            face["v"] = T
            fh.write(face.tobytes())
        if E is not None:
            fh.write(E.astype("<i4").tobytes())


def write_obj(path, positions, *, triangles=None, edges=None) -> None:
    """Wavefront OBJ: ``v`` lines, then ``f`` (surfaces) or ``l`` (curves) lines."""
    P = _coords3(np.asarray(positions, dtype=np.float64))
    lines = ["# written by soam"]
    lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in P]
    if triangles is not None:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in np.asarray(triangles)]
    if edges is not None:
        lines += [f"l {a + 1} {b + 1}" for a, b in np.asarray(edges)]
    atomic_write_text(path, "\n".join(lines) + "\n")


def save_network(path, positions, edges, triangles, states, dim: int, *, firing=None,
                 thresholds=None) -> None:
    """Save a network as PLY (with a ``state`` property) or OBJ, by extension.

    Surfaces are written as triangles (plus, in PLY, the edges that lie on
    no triangle); curves as edges/polylines.
    """
    ext = Path(path).suffix.lower()
    if ext not in NETWORK_FORMATS:
        raise ExportError(f"{path}: unknown format {ext!r}; use one of "
                          f"{' '.join(NETWORK_FORMATS)}")
    tri = triangles if dim == 2 else None
    e = np.asarray(edges).reshape(-1, 2)
    if dim == 2 and tri is not None and len(tri):
        t = np.asarray(tri)
        on_tri = {tuple(x) for x in np.sort(np.concatenate(
            [t[:, [0, 1]], t[:, [1, 2]], t[:, [0, 2]]]), axis=1).tolist()}
        loose = np.array([x for x in np.sort(e, axis=1).tolist() if tuple(x) not in on_tri],
                         dtype=np.int32).reshape(-1, 2)
    else:
        loose = e
    if ext == ".ply":
        extra = {}
        if firing is not None:
            extra["firing"] = firing
        if thresholds is not None:
            extra["threshold"] = thresholds
        write_ply(path, positions, triangles=tri, edges=loose if len(loose) or dim == 1 else None,
                  states=states, extra=extra)
    else:
        write_obj(path, positions, triangles=tri, edges=loose if len(loose) else None)
