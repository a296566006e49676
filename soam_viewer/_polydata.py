"""Pure Snapshot -> pyvista.PolyData builders, and R^d -> R^3 projections.

Nothing here touches a render window, so it can be tested off-screen.
Positions are drawn in the network's working coordinates (the 256 box), the
same frame the input points are drawn in.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations

import numpy as np
import pyvista as pv


@dataclass(frozen=True)
class Projection:
    """A linear map R^d -> R^3: ``y = (x - centre) @ basis``.

    ``mode`` is ``"coords a,b,c"`` (three chosen coordinates) or ``"pca"``
    (the input's three principal axes).  Inputs with d <= 3 use the identity
    (padded with zeros for d = 2).
    """

    mode: str
    centre: np.ndarray
    basis: np.ndarray  # (d, 3)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.shape[0] == 0:
            return np.zeros((0, 3), dtype=np.float32)
        return ((X - self.centre) @ self.basis).astype(np.float32)


def projection_modes(d: int) -> list[str]:
    """The projections offered for an input in R^d."""
    if d <= 3:
        return ["xyz"]
    return ["pca"] + ["coords " + ",".join(str(i) for i in c) for c in combinations(range(d), 3)]


def make_projection(mode: str, d: int, points: np.ndarray | None = None) -> Projection:
    """Build the projection ``mode`` (see :func:`projection_modes`) for R^d."""
    if d <= 3:
        B = np.zeros((d, 3))
        B[np.arange(d), np.arange(d)] = 1.0
        return Projection("xyz", np.zeros(d), B)
    if mode == "pca":
        if points is None or len(points) < 4:
            raise ValueError("a PCA projection needs the input points")
        P = np.asarray(points, dtype=np.float64)
        c = P.mean(axis=0)
        _, _, vt = np.linalg.svd(P - c, full_matrices=False)
        B = vt[:3].T.copy()
        return Projection("pca", c, B)
    if mode.startswith("coords "):
        idx = [int(t) for t in mode[len("coords "):].split(",")]
        if len(idx) != 3 or len(set(idx)) != 3 or not all(0 <= i < d for i in idx):
            raise ValueError(f"bad projection {mode!r} for R^{d}")
        B = np.zeros((d, 3))
        B[idx, [0, 1, 2]] = 1.0
        return Projection(mode, np.zeros(d), B)
    raise ValueError(f"unknown projection {mode!r}; choose one of {projection_modes(d)}")


def points_polydata(P3: np.ndarray, scalars: np.ndarray | None = None,
                    name: str = "state") -> pv.PolyData:
    """A vertex cloud (one vertex cell per point), with an optional point array."""
    mesh = pv.PolyData(np.ascontiguousarray(P3, dtype=np.float32))
    if scalars is not None:
        mesh.point_data[name] = np.ascontiguousarray(scalars)
    return mesh


def _lines(edges: np.ndarray) -> np.ndarray:
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    cells = np.empty((len(e), 3), dtype=np.int64)
    cells[:, 0] = 2
    cells[:, 1:] = e
    return cells.ravel()


def edges_polydata(P3: np.ndarray, edges: np.ndarray) -> pv.PolyData:
    mesh = pv.PolyData()
    mesh.points = np.ascontiguousarray(P3, dtype=np.float32)
    if len(edges):
        mesh.lines = _lines(edges)
    return mesh


def faces_polydata(P3: np.ndarray, triangles: np.ndarray) -> pv.PolyData:
    if len(triangles) == 0:
        mesh = pv.PolyData()
        mesh.points = np.ascontiguousarray(P3, dtype=np.float32)
        return mesh
    return pv.PolyData.from_regular_faces(np.ascontiguousarray(P3, dtype=np.float32),
                                          np.asarray(triangles, dtype=np.int64))


def link_edges(edges: np.ndarray, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit ``i``'s neighbours and its link: the edges among its neighbours."""
    e = np.asarray(edges).reshape(-1, 2)
    nb = np.unique(np.concatenate([e[e[:, 0] == i, 1], e[e[:, 1] == i, 0]]))
    if len(nb) == 0:
        return nb, np.zeros((0, 2), dtype=e.dtype)
    inside = np.isin(e[:, 0], nb) & np.isin(e[:, 1], nb)
    return nb, e[inside]


def network_polydata(positions: np.ndarray, edges: np.ndarray, triangles: np.ndarray,
                     states: np.ndarray, *, firing=None, thresholds=None,
                     extra_coords: bool = True) -> pv.PolyData:
    """One PolyData holding the whole network (for VTP export): points (first
    three coordinates; all of them in the ``coords`` array when d > 3),
    ``state`` (uint8), optional ``firing``/``threshold`` arrays, triangles as
    polys and the edges as lines."""
    P = np.asarray(positions, dtype=np.float64)
    d = P.shape[1]
    P3 = P[:, :3] if d >= 3 else np.hstack([P, np.zeros((len(P), 3 - d))])
    mesh = pv.PolyData()
    mesh.points = P3
    if len(edges):
        mesh.lines = _lines(edges)
    if len(triangles):
        t = np.asarray(triangles, dtype=np.int64)
        mesh.faces = np.hstack([np.full((len(t), 1), 3, dtype=np.int64), t]).ravel()
    mesh.point_data["state"] = np.asarray(states, dtype=np.uint8)
    if firing is not None:
        mesh.point_data["firing"] = np.asarray(firing, dtype=np.float64)
    if thresholds is not None:
        mesh.point_data["threshold"] = np.asarray(thresholds, dtype=np.float64)
    if extra_coords and d > 3:
        mesh.point_data["coords"] = P
    return mesh
