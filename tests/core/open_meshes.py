"""Open surfaces for the tests: hand-made complexes, and development meshes cut by a plane."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components


def disk(n=6, first=0):
    """A fan of n triangles round vertex ``first``."""
    ring = [first + 1 + i for i in range(n)]
    return np.array([(first, ring[i], ring[(i + 1) % n]) for i in range(n)])


def strip(n=6, twist=False):
    """A band of n squares (two triangles each) closed into a ring: an annulus,
    or with a half twist a Möbius strip.  Top vertices 0..n-1, bottom n..2n-1."""
    tris = []
    for i in range(n):
        t0, b0 = i, n + i
        if i < n - 1:
            t1, b1 = i + 1, n + i + 1
        else:
            t1, b1 = (n, 0) if twist else (0, n)
        tris += [(t0, t1, b0), (t1, b1, b0)]
    return np.array(tris)


def cylinder(rings=3, n=8):
    """``rings`` rings of n vertices, consecutive rings joined by triangles."""
    tris = []
    for r in range(rings - 1):
        for i in range(n):
            a, b = r * n + i, r * n + (i + 1) % n
            c, d = a + n, b + n
            tris += [(a, b, c), (b, d, c)]
    return np.array(tris)


def hemisphere(rings=4, n=10):
    """A latitude-longitude hemisphere: a pole (vertex 0) and ``rings`` rings of n."""
    V = [(0.0, 0.0, 1.0)]
    for r in range(1, rings + 1):
        th = 0.5 * np.pi * r / rings
        V += [(np.sin(th) * np.cos(2 * np.pi * i / n), np.sin(th) * np.sin(2 * np.pi * i / n),
               np.cos(th)) for i in range(n)]
    F = [tuple(x) for x in disk(n)]
    F += [tuple(x + 1) for x in cylinder(rings, n)]
    return np.array(V), np.array(F)


def euler_and_loops(F):
    """χ = V − E + F and the number of boundary loops (pieces of the graph of
    edges on one face), counted directly from the face list."""
    F = np.asarray(F)
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    nv = len(np.unique(F))
    be = uniq[count == 1]
    loops = 0
    if len(be):
        n = int(F.max()) + 1
        _, lab = connected_components(coo_matrix((np.ones(len(be)), (be[:, 0], be[:, 1])),
                                                 shape=(n, n)), directed=False)
        loops = len(np.unique(lab[np.unique(be)]))
    return nv - len(uniq) + len(F), loops


def cut_mesh(V, F, normal, frac=0.5):
    """The faces of (V, F) wholly on the positive side of a plane of the given
    normal through the ``frac`` quantile of the vertices' heights, trimmed to
    one connected surface with boundary (faces at pinched vertices and small
    pieces are dropped), with unused vertices removed: ``(V', F')``."""
    from soam_core.topology import _links

    n = np.asarray(normal, dtype=float)
    n /= np.linalg.norm(n)
    h = V @ n
    F = F[(h[F] > np.quantile(h, frac)).all(axis=1)]
    for _ in range(50):
        used = np.unique(F)
        remap = -np.ones(len(V), dtype=np.int64)
        remap[used] = np.arange(len(used))
        F2 = remap[F]
        bad = _links(len(used), F2)
        e = np.concatenate([F2[:, [0, 1]], F2[:, [1, 2]]])
        _, lab = connected_components(coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])),
                                                 shape=(len(used),) * 2), directed=False)
        main = np.argmax(np.bincount(lab))
        drop = bad[F2].any(axis=1) | (lab[F2[:, 0]] != main)
        if not drop.any():
            return V[used], F2
        F = F[~drop]
    raise RuntimeError("the cut did not give one surface")
