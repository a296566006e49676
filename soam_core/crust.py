"""A closed crust of a point cloud from its Delaunay tetrahedra, and the normals it gives.

A bare cloud's normals are estimated point by point (the least principal direction of a
few nearest samples, :meth:`~soam_core.sources.PointSetSource.estimate_normals`); at a
sharp crease that direction is a compromise between the faces, and the signs are made to
agree along a neighbour graph that a thin part can lead astray.  Here the whole cloud is
looked at once instead, as the power crust (Amenta, Choi and Kolluri 2001) and the
eigencrust (Kolluri, Shewchuk and O'Brien 2004) do: every tetrahedron of the points'
Delaunay tetrahedralisation is labelled inside or outside, and the triangles between an
inside and an outside one are a closed surface through the points, oriented outwards.

Labelling.  Two tetrahedra that share a triangle have circumspheres through its three
corners.  Where the triangle lies inside the body (or outside it), both spheres are
large and nearly the same ball: they cross at a small angle, cos θ near 1.  Where the
triangle is on the surface, one sphere lies inside and the other outside, and they only
touch there: cos θ near −1.  (For a sample dense against the local feature size these are
the polar balls of the power crust, which meet the surface at its samples only.)  cos θ
is then the weight of a signed graph on the tetrahedra and one more node, the outside:
a tetrahedron on the hull is linked to it by the cosine of the angle between its sphere
and the hull triangle's plane (a sphere that reaches out beyond the hull is outside).  The
labels are the signs of the leading eigenvector of the graph's degree-normalised signed
matrix: the relaxation of the two-way split that agrees with the most weight, which does
not hang on any one triangle (the eigencrust's argument).

Normals.  A point's crust normal is the area-weighted normal of its crust triangles, as a
mesh vertex's is.  Where the sample is not dense enough for the Delaunay triangles to lie
on the surface (a part thinner than the spacing, a gap narrower than it) the crust bridges
or cuts, and its triangles there are large or meet at an edge more than twice.  So a point
keeps the crust's normal only where the crust about it is a disk of small triangles
(:data:`SMALL_EDGE` times the local spacing), and elsewhere the fitted direction, with the
sign that agrees with the crust's there.  README, Defaults that read the input, has the
measurements.
"""

from __future__ import annotations

import numpy as np

#: a crust triangle counts as small when its longest edge is at most this many times the
#: least local spacing of its corners (the radius of the ball of 6 nearest samples)
SMALL_EDGE = 1.5

#: a sample of a surface has about 5-8 Delaunay tetrahedra per point (the 48 development
#: clouds 5.1-7.6; linear in the number of points, Attali and Boissonnat 2004), while
#: points along a curve can have quadratically many (3,000 points of a trefoil
#: knot, 326 per point): above this many per point the cloud is not taken for a sampled
#: surface, and it gets no crust
MAX_TETS_PER_POINT = 20

#: restarts of the Lanczos iteration for the labels (ARPACK's ``maxiter``, about 19 products
#: each): the development clouds need at most about 40 (camel: 751 products), so this
#: bounds the time a degenerate cloud can take, and such a cloud gets no crust
MAX_RESTARTS = 1000


class CrustError(RuntimeError):
    """The crust could not be made (flat or degenerate points, no convergence)."""


def circumspheres(P: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centres, radii and which tetrahedra ``P[T]`` are not flat (a flat one gets its
    corners' centroid and ten times the largest radius).  Raises :class:`CrustError` when
    every one is flat."""
    a = P[T[:, 0]]
    E = P[T[:, 1:]] - a[:, None, :]
    rhs = 0.5 * (E * E).sum(-1)
    det = np.linalg.det(E)
    ok = np.abs(det) > 1e-12 * np.abs(E).max(axis=(1, 2)) ** 3
    C = P[T].mean(1)
    C[ok] = a[ok] + np.linalg.solve(E[ok], rhs[ok][..., None])[..., 0]
    r = np.linalg.norm(C - a, axis=1)
    if ok.any():  # a flat one: a huge sphere, which agrees with nothing in particular
        r[~ok] = 10.0 * float(r[ok].max())
    else:
        raise CrustError("every Delaunay tetrahedron is flat")
    return C, r, ok


def face_normals_away(P, F, apex):
    """Normals of the triangles ``F`` (unnormalised), turned away from ``apex``."""
    fn = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    toward = (fn * (apex - P[F[:, 0]])).sum(1) > 0
    fn[toward] *= -1.0
    return fn, toward


def delaunay_crust(P: np.ndarray) -> np.ndarray:
    """(f, 3) the crust triangles of the points ``P`` (n, 3), each ordered so that its
    normal (right-hand rule) points out of the labelled inside.  Raises
    :class:`CrustError` when the points span no volume or the labelling fails."""
    from scipy.sparse import coo_matrix, diags
    from scipy.sparse.linalg import ArpackError, eigsh
    from scipy.spatial import Delaunay, QhullError

    P = np.asarray(P, dtype=np.float64)
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 5:
        raise CrustError("a crust needs at least 5 points in R^3")
    try:
        D = Delaunay(P)
    except QhullError as e:
        raise CrustError(f"no Delaunay tetrahedralisation ({str(e).splitlines()[0]})") from None
    T, NB = D.simplices, D.neighbors
    m = len(T)
    if m > MAX_TETS_PER_POINT * len(P):
        raise CrustError(f"{m / len(P):.0f} Delaunay tetrahedra per point, more than "
                         f"{MAX_TETS_PER_POINT}: the points are not a sample of a surface "
                         "(points along a curve give this)")
    C, r, _ = circumspheres(P, T)
    rows, cols, w = [], [], []
    for i in range(4):
        other = [j for j in range(4) if j != i]
        nb = NB[:, i]
        inner = (nb >= 0) & (np.arange(m) < nb)  # each shared triangle once
        a, b = np.flatnonzero(inner), nb[inner]
        d2 = ((C[a] - C[b]) ** 2).sum(1)
        rows += [a]
        cols += [b]
        w += [np.clip((r[a] ** 2 + r[b] ** 2 - d2) / (2.0 * r[a] * r[b]), -1.0, 1.0)]
        h = np.flatnonzero(nb < 0)  # a hull triangle: the outside beyond its plane
        F = T[h][:, other]
        fn, _ = face_normals_away(P, F, P[T[h, i]])
        fn /= np.maximum(np.linalg.norm(fn, axis=1, keepdims=True), 1e-300)
        rows += [h]
        cols += [np.full(len(h), m)]
        w += [np.clip(((C[h] - P[F[:, 0]]) * fn).sum(1) / r[h], -1.0, 1.0)]
    rows, cols, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
    W = coo_matrix((w, (rows, cols)), shape=(m + 1, m + 1)).tocsr()
    W = W + W.T
    deg = np.asarray(abs(W).sum(1)).ravel()
    dinv = diags(1.0 / np.sqrt(np.maximum(deg, 1e-12)))
    try:
        _, v = eigsh(dinv @ W @ dinv, k=1, which="LA", v0=np.ones(m + 1), tol=1e-6,
                     maxiter=MAX_RESTARTS)
    except ArpackError:
        raise CrustError("the inside/outside labelling did not converge") from None
    x = v[:, 0]
    if x[m] == 0:
        raise CrustError("the labelling does not tell inside from outside")
    inside = (np.sign(x[:m]) != np.sign(x[m]))
    out = []
    for i in range(4):
        nb = NB[:, i]
        sel = inside & ~np.where(nb < 0, False, inside[np.maximum(nb, 0)])
        F = T[sel][:, [j for j in range(4) if j != i]]
        _, toward = face_normals_away(P, F, P[T[sel, i]])
        F[toward] = F[toward][:, [0, 2, 1]]  # so that the right-hand normal points out
        out.append(F)
    return np.ascontiguousarray(np.vstack(out), dtype=np.int64)


def crust_normals(P: np.ndarray, F: np.ndarray, spacing: np.ndarray,
                  small_edge: float = SMALL_EDGE) -> tuple[np.ndarray, np.ndarray]:
    """Per point: the area-weighted unit normal of its crust triangles ``F`` (zero for a
    point on none), and whether the crust about it is a disk of small triangles: every
    triangle at it has its longest edge at most ``small_edge`` times the least ``spacing``
    of its corners, every crust edge at it lies in exactly two triangles, and it has as
    many triangles as neighbours (one fan, not two meeting at the point)."""
    from .lfs import vertex_normals
    from .topology import _edge_incidence

    n = len(P)
    N = vertex_normals(P, F)
    longest = np.max([np.linalg.norm(P[F[:, a]] - P[F[:, b]], axis=1)
                      for a, b in ((0, 1), (1, 2), (2, 0))], axis=0)
    big = longest > small_edge * spacing[F].min(1)
    bad = np.zeros(n, dtype=bool)
    bad[F[big].ravel()] = True
    edges, eid, _ = _edge_incidence(F)
    count = np.bincount(eid, minlength=len(edges))
    bad[edges[count != 2].ravel()] = True
    faces_at = np.bincount(F.ravel(), minlength=n)
    nbrs_at = np.bincount(edges.ravel(), minlength=n)
    good = (faces_at > 0) & ~bad & (faces_at == nbrs_at)
    return N, good


def crust_refined(P: np.ndarray, fitted: np.ndarray, spacing: np.ndarray,
                  small_edge: float = SMALL_EDGE) -> tuple[np.ndarray, dict]:
    """The fitted unit normals ``fitted`` of the cloud ``P`` refined by its crust: the
    crust's normal where the crust about a point is a disk of small triangles, the fitted
    direction elsewhere, turned to agree with the crust's normal there (a point on no
    crust triangle keeps its fitted normal).  Also a summary: of how many points (with any
    a closed cloud's caps added), how many took the crust's normal and how many fitted ones
    were turned.  Raises :class:`CrustError`."""
    F = delaunay_crust(P)
    N, good = crust_normals(P, F, spacing, small_edge)
    turn = (fitted * N).sum(1) < 0
    out = np.where(turn[:, None], -fitted, fitted)
    out[good] = N[good]
    info = {"points": int(len(P)), "triangles": int(len(F)), "crust_normals": int(good.sum()),
            "turned": int((turn & ~good).sum())}
    return np.ascontiguousarray(out), info
