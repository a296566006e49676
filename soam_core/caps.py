"""Flat faces that a point cloud left unsampled, found and filled.

A mesh whose flat faces are large triangles (a CAD part's faces, the flat soles of a
scanned figure standing on the ground) has vertices only on those faces' edges.  Given
as a bare cloud, such a face is a hole: a loop of samples with nothing inside, which no
osculating disk reaches across, so the network keeps a hole there (scorpion.ply: its
eight soles, radius about 5 times the spacing, are its eight boundary loops).  The
mesh knew the face; the cloud does not, but a closed surface has no boundary, so a loop
that can only be the rim of a flat face stands for one:

* its points are **at the edge of the sampled region**: their 16 nearest samples,
  seen in their own best-fit plane, leave an angular gap of more than 120° around them;
* they form **one closed, planar loop**: boundary points linked to those within 2.5
  times their local spacing, the piece lying on a plane (least over summed eigenvalue of
  its scatter below 0.01) and going round its centre (no angular gap above 60°), star-shaped
  about it (taken in their order round the centre, consecutive points are within 2.5 local
  spacings of each other, as linked points are, so that order is the rim's own);
* the surface meets it **from one side only**: of the samples next to the loop (among
  its samples' 16 nearest; at least 8 of them), more than 30 % lie beyond half a spacing
  on one side of its plane and fewer than 2 % on the other.  A loop of samples round a tube (a mesh made of rings, like the heptoroid's) has
  the tube on both sides, and a loop on a flat region has nothing on either;
* it is **empty**: no sample lies inside it on its plane farther than 1.5 spacings from
  the loop, and its radius exceeds 1.5 spacings (smaller gaps the disks already close).

Such a loop is filled with points of a hexagonal grid at its own spacing, inside it on
its plane and at least half a spacing from its samples; the normals are then estimated with those
points as with the others.  Only clouds of closed surfaces are filled (not with
``--open``, where a loop may be the surface's own border), and only those whose normals
are estimated from the points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

__all__ = ["Cap", "find_caps", "cap_points"]

#: a sample is at the edge of the sampled region when its nearest samples leave an
#: angular gap of more than this around it, seen in their best-fit plane
EDGE_GAP_DEGREES = 120.0
#: how many nearest samples that gap, and a loop's one-sidedness, are judged by
EDGE_NEIGHBOURS = 16
#: edge samples within this many local spacings of each other belong to one loop
LINK_SPACINGS = 2.5
#: a loop is planar when the least eigenvalue of its scatter is below this share of the sum
PLANAR_SHARE = 0.01
#: and closed when, seen from its centre, no angular gap between its points exceeds this
LOOP_GAP_DEGREES = 60.0
#: the surface meets a cap from one side: above this share of the loop's neighbours on it
ONE_SIDE_MIN = 0.3
#: and below this share on the other
OTHER_SIDE_MAX = 0.02
#: a loop's radius must exceed this many spacings (smaller gaps are not holes)
MIN_RADIUS_SPACINGS = 1.5
#: a loop is empty when no sample on its plane inside it lies farther than this many
#: spacings from its own samples
INSIDE_CLEAR_SPACINGS = 1.5
#: fill points keep at least this many spacings from the loop's samples: nearer, one would
#: stand where a rim sample already does; kept farther, the band between rim and fill would
#: be sparser than the sample (0.75 left one of scorpion's soles open in seed 4 of 0-5)
FILL_CLEAR_SPACINGS = 0.5


@dataclass(frozen=True)
class Cap:
    """A loop of samples bounding an unsampled flat face."""

    members: np.ndarray  # indices of the loop's samples
    centre: np.ndarray   # (3,)
    normal: np.ndarray   # (3,) unit normal of its plane (sign arbitrary)
    radius: float        # median distance of the loop from its centre, in its plane
    spacing: float       # median local spacing of the loop's samples


def _edge_points(P: np.ndarray, tree: cKDTree, k: int) -> np.ndarray:
    """(n,) bool: the samples whose k nearest leave an angular gap of more than
    :data:`EDGE_GAP_DEGREES` around them in their best-fit plane (the normal fit's own
    gap test, :meth:`~soam_core.sources.PointSetSource._max_gap`)."""
    from .sources import PointSetSource as PS

    k = min(k, len(P) - 1)
    Q = P[tree.query(P, k=k + 1, workers=-1)[1][:, 1:]] - P[:, None, :]
    return PS._max_gap(PS._scatter_eig(Q)[1], Q) > np.radians(EDGE_GAP_DEGREES)


def _plane_axes(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = a - (a @ normal) * normal
    u /= np.linalg.norm(u)
    return u, np.cross(normal, u)


def _inside(poly: np.ndarray, Z: np.ndarray) -> np.ndarray:
    """(m,) bool: whether the 2-D points ``Z`` lie inside the closed polygon ``poly``
    (even-odd rule), in chunks so that a long loop and many points stay small in memory."""
    x0, y0 = poly[:, 0][None, :], poly[:, 1][None, :]
    x1, y1 = np.roll(poly[:, 0], -1)[None, :], np.roll(poly[:, 1], -1)[None, :]
    out = np.zeros(len(Z), dtype=bool)
    step = max(1, 4_000_000 // max(len(poly), 1))
    for s in range(0, len(Z), step):
        x, y = Z[s:s + step, 0][:, None], Z[s:s + step, 1][:, None]
        crosses = (y0 > y) != (y1 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xc = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        out[s:s + step] = (crosses & (x < xc)).sum(axis=1) % 2 == 1
    return out


def _loop_polygon(X: np.ndarray, centre: np.ndarray, normal: np.ndarray):
    """The loop's points in its plane, sorted by angle about the centre: ``(poly, u, v,
    order)``, ``order`` the rows of ``X`` in that order."""
    u, v = _plane_axes(normal)
    Y = X - centre
    uv = np.stack([Y @ u, Y @ v], axis=1)
    order = np.argsort(np.arctan2(uv[:, 1], uv[:, 0]), kind="stable")
    return uv[order], u, v, order


def find_caps(P: np.ndarray, tree: cKDTree, spacing: np.ndarray) -> list[Cap]:
    """The loops of samples of the cloud ``P`` (in R^3; ``tree`` its k-d tree, ``spacing``
    each sample's local spacing) that bound an unsampled flat face (module docstring)."""
    n = len(P)
    k = EDGE_NEIGHBOURS
    if n <= k or P.shape[1] != 3:
        return []
    edge = np.flatnonzero(_edge_points(P, tree, k))
    if len(edge) < 8:
        return []
    et = cKDTree(P[edge])
    nbrs = et.query_ball_point(P[edge], LINK_SPACINGS * spacing[edge], workers=-1)
    rows = np.repeat(np.arange(len(edge)), [len(b) for b in nbrs])
    cols = np.fromiter((j for b in nbrs for j in b), dtype=np.int64, count=len(rows))
    ncomp, lab = connected_components(
        coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(edge),) * 2), directed=False)
    caps = []
    for c in range(ncomp):
        mem = edge[lab == c]
        if len(mem) < 8:
            continue
        X = P[mem]
        centre = X.mean(axis=0)
        ev, vec = np.linalg.eigh((X - centre).T @ (X - centre))
        if ev[0] >= PLANAR_SHARE * ev.sum():
            continue
        normal = vec[:, 0]
        poly, u, v, order = _loop_polygon(X, centre, normal)
        ang = np.arctan2(poly[:, 1], poly[:, 0])
        if np.diff(np.concatenate([ang, ang[:1] + 2 * np.pi])).max() > np.radians(LOOP_GAP_DEGREES):
            continue
        hs = float(np.median(spacing[mem]))
        radius = float(np.median(np.linalg.norm(poly, axis=1)))
        if radius <= MIN_RADIUS_SPACINGS * hs:
            continue
        # star-shaped about its centre: then the order round the centre is the order along
        # the rim, and the polygon it makes is the face (a U-shaped rim is not, and its
        # polygon would cross itself and spill outside the face)
        step = np.linalg.norm(np.diff(np.vstack([poly, poly[:1]]), axis=0), axis=1)
        s_o = spacing[mem][order]
        if (step > LINK_SPACINGS * np.maximum(s_o, np.roll(s_o, -1))).any():
            continue
        around = np.setdiff1d(tree.query(X, k=k + 1, workers=-1)[1].ravel(), mem)
        if len(around) < 8:  # nothing next to the loop but itself: no side to judge
            continue
        h = (P[around] - centre) @ normal
        up, down = np.mean(h > 0.5 * hs), np.mean(h < -0.5 * hs)
        if min(up, down) >= OTHER_SIDE_MAX or max(up, down) <= ONE_SIDE_MIN:
            continue
        near = np.asarray(tree.query_ball_point(centre, float(np.linalg.norm(poly, axis=1).max())),
                          dtype=np.int64)
        near = np.setdiff1d(near[np.abs((P[near] - centre) @ normal) < 0.5 * hs], mem)
        if len(near):
            near = near[cKDTree(X).query(P[near])[0] > INSIDE_CLEAR_SPACINGS * hs]
            Z = P[near] - centre
            if _inside(poly, np.stack([Z @ u, Z @ v], axis=1)).any():
                continue
        caps.append(Cap(mem, centre, normal, radius, hs))
    return caps


def cap_points(P: np.ndarray, caps: list[Cap]) -> np.ndarray:
    """(m, 3) points filling each cap: a hexagonal grid at the loop's spacing, inside the
    loop on its plane and at least :data:`FILL_CLEAR_SPACINGS` from its samples."""
    out = [np.zeros((0, 3))]
    for cap in caps:
        poly, u, v, _ = _loop_polygon(P[cap.members], cap.centre, cap.normal)
        h = cap.spacing
        m = int(np.ceil(np.abs(poly).max() / h)) + 1
        i, j = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1))
        G = np.stack([((i + 0.5 * (j % 2)) * h).ravel(), (j * h * np.sqrt(3) / 2).ravel()], 1)
        G = G[_inside(poly, G)]
        if len(G):
            G = G[cKDTree(poly).query(G)[0] >= FILL_CLEAR_SPACINGS * h]
        out.append(cap.centre + G[:, :1] * u + G[:, 1:] * v)
    return np.vstack(out)
