"""Reading inputs: mesh files, point-cloud files and built-in shape names.

Every failure raises :class:`InputError` whose message names the file and
the problem (and the line, for text files); the command line prints it as
one line and exits with status 2.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from .sources import SHAPES, MeshSource, PointSetSource, Source, make_shape
from .topology import analyse

__all__ = ["InputError", "load_input", "MESH_EXTENSIONS", "CLOUD_EXTENSIONS",
           "INPUT_EXTENSIONS", "read_points_text", "check_dim"]

MESH_EXTENSIONS = (".ply", ".obj", ".off", ".stl")
CLOUD_EXTENSIONS = (".xyz", ".txt", ".csv", ".npy")
INPUT_EXTENSIONS = MESH_EXTENSIONS + CLOUD_EXTENSIONS
#: How a mesh's signals are drawn (``--sampling``).
SAMPLINGS = ("vertices", "surface", "cloud")
MIN_POINTS = 4


class InputError(ValueError):
    """An input that cannot be used, with a message naming the file and the problem."""


def _check_points(P: np.ndarray, where: str) -> np.ndarray:
    if P.ndim != 2:
        raise InputError(f"{where}: expected an (n, d) array of points, got shape {P.shape}")
    if P.shape[1] < 2:
        raise InputError(f"{where}: points need at least 2 coordinates, got {P.shape[1]}")
    if len(P) < MIN_POINTS:
        raise InputError(f"{where}: too few points ({len(P)}; at least {MIN_POINTS} needed)")
    bad = ~np.isfinite(P).all(axis=1)
    if bad.any():
        i = int(np.nonzero(bad)[0][0])
        raise InputError(f"{where}: point {i} has a NaN or infinite coordinate ({P[i].tolist()})")
    if float(np.max(P.max(axis=0) - P.min(axis=0))) <= 0:
        raise InputError(f"{where}: all {len(P)} points are identical")
    if len(np.unique(P, axis=0)) < MIN_POINTS:
        raise InputError(f"{where}: fewer than {MIN_POINTS} distinct points")
    return P


_SPLIT = re.compile(r"[,;\s]+")


def read_points_text(path: str) -> np.ndarray:
    """One point a line, coordinates separated by spaces, tabs, commas or semicolons.

    Blank lines and lines starting with ``#`` are skipped; so is a first line
    that is a header of names (e.g. ``x,y,z``).
    """
    rows = []
    ncol = None
    with open(path, "r", encoding="utf-8", errors="strict") as fh:
        for lineno, line in enumerate(fh, 1):
            s = line.strip()
            if not s or s.startswith("#") or s.startswith("//"):
                continue
            parts = [p for p in _SPLIT.split(s) if p]
            try:
                vals = [float(p) for p in parts]
            except ValueError:
                if not rows and all(re.fullmatch(r"[A-Za-z_][\w.]*", p) for p in parts):
                    continue  # a header
                bad = next(p for p in parts if not _is_float(p))
                raise InputError(f"{path}: line {lineno}: {bad!r} is not a number") from None
            if ncol is None:
                ncol = len(vals)
            elif len(vals) != ncol:
                raise InputError(f"{path}: line {lineno}: {len(vals)} coordinates, but earlier "
                                 f"lines have {ncol}")
            if not all(np.isfinite(vals)):
                raise InputError(f"{path}: line {lineno}: NaN or infinite coordinate")
            rows.append(vals)
    if not rows:
        raise InputError(f"{path}: no points in the file")
    return np.asarray(rows, dtype=np.float64)


def _is_float(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def _load_mesh(path: str, ext: str):
    import trimesh

    try:
        obj = trimesh.load(path, file_type=ext[1:], process=True)
    except Exception as e:  # trimesh raises many kinds on malformed files
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InputError(f"{path}: cannot read as a {ext[1:].upper()} file ({msg})") from None
    if isinstance(obj, trimesh.Scene):
        geoms = [g for g in obj.geometry.values()]
        meshes = [g for g in geoms if isinstance(g, trimesh.Trimesh)]
        if meshes:
            obj = trimesh.util.concatenate(meshes)
        elif geoms and isinstance(geoms[0], trimesh.PointCloud):
            obj = geoms[0]
        else:
            raise InputError(f"{path}: the file holds no mesh and no points")
    if isinstance(obj, trimesh.PointCloud):
        return _ply_cloud_with_normals(obj, path) or (
            np.asarray(obj.vertices, dtype=np.float64), None, None)
    if not isinstance(obj, trimesh.Trimesh):
        raise InputError(f"{path}: unsupported content ({type(obj).__name__})")
    V = np.asarray(obj.vertices, dtype=np.float64)
    F = np.asarray(obj.faces, dtype=np.int64)
    return V, (F if len(F) else None), None


def _ply_cloud_with_normals(obj, path: str):
    """``(points, None, normals)`` of a PLY point cloud whose vertices have ``nx, ny,
    nz`` properties (as scanners and photogrammetry tools write them), read from the
    file's own vertex rows so that each normal stays with its point; None for any other
    cloud.  A normal that is not finite or has zero length is an :class:`InputError`
    naming the vertex."""
    raw = (getattr(obj, "metadata", None) or {}).get("_ply_raw") or {}
    data = (raw.get("vertex") or {}).get("data")
    if not isinstance(data, dict) or not all(k in data for k in ("x", "y", "z", "nx", "ny",
                                                                   "nz")):
        return None
    col = lambda k: np.asarray(data[k], dtype=np.float64).reshape(-1)  # noqa: E731
    P = np.column_stack([col("x"), col("y"), col("z")])
    N = np.column_stack([col("nx"), col("ny"), col("nz")])
    ln = np.linalg.norm(N, axis=1)
    bad = ~(np.isfinite(ln) & (ln > 0))
    if bad.any():
        i = int(np.nonzero(bad)[0][0])
        raise InputError(f"{path}: vertex {i} has a normal of zero length or a NaN "
                         f"({N[i].tolist()}); give every point a normal, or none")
    return P, None, N


def load_input(spec: str, *, sampling: str = "vertices", dim: int | None = None,
               lfs: bool = True) -> Source:
    """A :class:`~soam_core.sources.Source` for a file path or a built-in shape name.

    Parameters
    ----------
    spec : str
        Path to a mesh (.ply .obj .off .stl) or point cloud (.xyz .txt .csv
        .npy), or a name from :data:`soam_core.sources.SHAPES`.
    sampling : {"vertices", "surface", "cloud"}
        For meshes: draw the vertices (default, the paper's protocol), fresh
        area-uniform points on the triangles, or the vertices as a bare point
        cloud (no faces, no normals: how a scan arrives; the mesh's own
        topology is still the reference the result is compared with).  The
        points of a cloud of a surface in R^3 get normals estimated from the
        points themselves (used unless ``cloud_normals = "none"``), or, from a PLY
        cloud whose vertices have ``nx, ny, nz``, the file's own normals.
    dim : 1, 2 or None
        The manifold dimension the run will assume; checked against the
        space's dimension.
    lfs : bool
        Estimate the local feature size of finite samples (used when the
        parameters' ``lfs_factor`` is positive).
    """
    if sampling not in SAMPLINGS:
        raise InputError(f"unknown sampling {sampling!r}: use one of "
                         f"{', '.join(map(repr, SAMPLINGS))}")
    if dim is not None and dim not in (1, 2):
        raise InputError(f"dimension {dim} is not supported: use 1 (curve) or 2 (surface)")
    name = str(spec)
    if name in SHAPES and not os.path.exists(name):
        src = make_shape(name)
        check_dim(src, dim, name)
        return src
    path = Path(name)
    if not path.exists():
        hint = "" if path.suffix else f" (built-in shapes: {', '.join(SHAPES)})"
        raise InputError(f"{name}: no such file{hint}")
    if path.is_dir():
        raise InputError(f"{name}: is a folder, not an input file")
    if not os.access(path, os.R_OK):
        raise InputError(f"{name}: permission denied")
    ext = path.suffix.lower()
    if ext not in INPUT_EXTENSIONS:
        raise InputError(f"{name}: unknown format {ext or '(no extension)'!r}; "
                         f"use one of {' '.join(INPUT_EXTENSIONS)}")
    if path.stat().st_size == 0:
        raise InputError(f"{name}: the file is empty")
    faces = normals = None
    try:
        if ext == ".npy":
            try:
                P = np.load(path, allow_pickle=False)
            except Exception as e:
                raise InputError(f"{name}: cannot read as a NumPy .npy array ({e})") from None
            if not np.issubdtype(P.dtype, np.number):
                raise InputError(f"{name}: array of {P.dtype} is not numeric")
            P = P.astype(np.float64)
        elif ext in CLOUD_EXTENSIONS:
            P = read_points_text(str(path))
        else:
            P, faces, normals = _load_mesh(str(path), ext)
    except UnicodeDecodeError:
        raise InputError(f"{name}: not a text file of coordinates") from None
    except OSError as e:
        raise InputError(f"{name}: cannot read ({e.strerror or e})") from None
    P = _check_points(P, name)
    if faces is not None and sampling == "surface" and P.shape[1] != 3:
        raise InputError(f"{name}: surface sampling needs a mesh in R^3")
    lfs_values = None
    if lfs and faces is not None and P.shape[1] == 3 and sampling != "cloud":
        from .lfs import mesh_local_feature_size

        lfs_values = mesh_local_feature_size(P, faces)
    stem = path.name
    if faces is not None:
        if faces.max() >= len(P) or faces.min() < 0:
            raise InputError(f"{name}: a face refers to a vertex that does not exist")
        if sampling == "cloud":
            ref = analyse(len(P), np.zeros((0, 2), np.int64), faces, 2)
            src = PointSetSource(P, name=stem, dim_hint=2, reference=ref, estimate_normals=True)
        else:
            src = MeshSource(P, faces, name=stem, sampling=sampling, lfs=lfs_values)
    else:
        if sampling == "surface":
            raise InputError(f"{name}: surface sampling needs a mesh with faces")
        src = PointSetSource(P, name=stem, dim_hint=dim or 2, estimate_normals=True,
                             normals=normals)
    check_dim(src, dim, name)
    return src


def check_dim(src: Source, dim: int | None, name: str) -> None:
    """InputError unless a ``dim``-manifold fits in the source's space."""
    if dim is not None and dim >= src.ambient_dim:
        raise InputError(f"{name}: a {dim}-dimensional manifold does not fit in "
                         f"R^{src.ambient_dim}; the dimension must be below the space's")
