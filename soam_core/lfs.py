"""Local feature size of a sampled surface, by the shrinking-ball method.

For each sample p with unit normal n, the largest ball that touches p and
contains no sample is found on both sides of the surface (Ma, Bae & Kim,
"3D medial axis point approximation using nearest neighbors and the normal
field", The Visual Computer 28, 2012): start from a huge ball tangent at p
and repeatedly shrink it to pass through the nearest sample inside it.  The
smaller of the two radii approximates p's distance to the medial axis, the
local feature size (LFS): small at thin parts, small holes and tight bends.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["vertex_normals", "shrinking_ball_radii", "mesh_local_feature_size"]


def vertex_normals(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals ((n, 3) float, unit length; zero where undefined)."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N = np.zeros_like(V)
    for c in range(3):
        np.add.at(N, F[:, c], fn)
    ln = np.linalg.norm(N, axis=1, keepdims=True)
    return np.divide(N, ln, out=np.zeros_like(N), where=ln > 0)


def smooth_normals(P: np.ndarray, N: np.ndarray, w: np.ndarray, scale: float, *,
                   chunk: int = 20000, max_neighbours: int = 128) -> np.ndarray:
    """The unit normals ``N`` of the points ``P`` averaged at ``scale``.

    Each normal becomes the mean of the normals within ``2 * scale``, weighted
    by ``w`` (the area each point stands for) and a Gaussian ``exp(-(d /
    scale)^2)`` of the distance, over the neighbours on the same side only
    (``n_i . n_j > 0``, so the two sides of a thin part are not averaged into
    nothing), and normalised again.  A point with nothing to average (no weight,
    no neighbour) keeps its normal, and ``scale`` = 0 gives them all back as they
    are.  The pairs are gathered ``chunk`` points at a time, so memory stays
    linear in the points.  Where the sample is so dense that a ball of radius
    ``2 * scale`` holds more than about ``max_neighbours`` points (the median
    over up to 1,000 of them), the average is taken over every k-th point only
    (weights times k), so that the cost stays near ``max_neighbours`` pairs per
    point however dense the sample: a mean of that many normals is already
    steady.  The choice of k is deterministic.
    """
    N = np.asarray(N, dtype=np.float64)
    if not scale > 0 or len(N) < 2:
        return N.copy()
    P = np.asarray(P, dtype=np.float64)
    w = np.asarray(w, dtype=np.float64)
    out = N * w[:, None]
    tree = cKDTree(P)
    probe = P[:: max(1, len(P) // 1000)]
    crowd = float(np.median(tree.query_ball_point(probe, 2.0 * scale, return_length=True)))
    k = max(1, int(crowd // max_neighbours))
    if k > 1:  # every k-th point stands for k
        sub = np.arange(0, len(P), k)
        tree = cKDTree(P[sub])
        wk, Nk = w[sub] * k, N[sub]
    else:
        wk, Nk = w, N
    for a in range(0, len(P), chunk):
        b = min(a + chunk, len(P))
        D = cKDTree(P[a:b]).sparse_distance_matrix(tree, 2.0 * scale,
                                                   output_type="coo_matrix")
        i, j, d = D.row + a, D.col, D.data  # d = 0 (the point itself) is not stored
        keep = (N[i] * Nk[j]).sum(1) > 0
        i, j, d = i[keep], j[keep], d[keep]
        g = np.exp(-(d / scale) ** 2) * wk[j]
        for c in range(N.shape[1]):
            out[a:b, c] += np.bincount(i - a, weights=g * Nk[j, c], minlength=b - a)
    ln = np.linalg.norm(out, axis=1, keepdims=True)
    return np.where(ln > 0, out / np.where(ln > 0, ln, 1.0), N)  # nothing to average: as given


def shrinking_ball_radii(P: np.ndarray, N: np.ndarray, *, r_init: float | None = None,
                         iterations: int = 30, tree: cKDTree | None = None) -> np.ndarray:
    """Radius of the empty ball tangent at each point on the side of ``+N``.

    Radii are capped at ``r_init`` (default: a quarter of the bounding box's
    major side, far above any insertion threshold); points whose normal is
    zero get ``r_init``.
    """
    P = np.asarray(P, dtype=np.float64)
    if tree is None:
        tree = cKDTree(P)
    if r_init is None:
        r_init = 0.25 * float(np.max(P.max(axis=0) - P.min(axis=0)))
    r = np.full(len(P), r_init)
    active = np.linalg.norm(N, axis=1) > 0
    idx = np.nonzero(active)[0]
    tol = 1e-9 * r_init
    for _ in range(iterations):
        if len(idx) == 0:
            break
        c = P[idx] + N[idx] * r[idx, None]
        dist, nn = tree.query(c, k=2, workers=-1)
        # nearest sample that is not p itself
        q = np.where(nn[:, 0] == idx, nn[:, 1], nn[:, 0])
        dq = np.where(nn[:, 0] == idx, dist[:, 1], dist[:, 0])
        inside = dq < r[idx] - tol
        d = P[idx] - P[q]
        dn = -(d * N[idx]).sum(axis=1)  # component of (q - p) along +N
        ok = inside & (dn > 0)
        new_r = np.where(ok, (d * d).sum(axis=1) / (2 * np.where(dn > 0, dn, 1)), r[idx])
        new_r = np.minimum(new_r, r[idx])
        changed = ok & (new_r < r[idx] - tol)
        r[idx] = new_r
        idx = idx[changed]
    return r


def local_feature_size(P: np.ndarray, N: np.ndarray, *,
                       tree: cKDTree | None = None) -> np.ndarray:
    """LFS estimate at each point of a surface sample with normals ``N`` (sign aside):
    the smaller of the two empty balls tangent at the point, one on each side."""
    P = np.asarray(P, dtype=np.float64)
    if tree is None:
        tree = cKDTree(P)
    return np.minimum(shrinking_ball_radii(P, -N, tree=tree),
                      shrinking_ball_radii(P, N, tree=tree))


def mesh_local_feature_size(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """LFS estimate at each vertex of a triangle mesh ((n,) float, same units as V)."""
    V = np.asarray(V, dtype=np.float64)
    return local_feature_size(V, vertex_normals(V, np.asarray(F, dtype=np.int64)))
