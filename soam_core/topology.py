"""Simplicial complexes from connection graphs: triangles, χ, orientability, boundary, genus.

A SOAM's complex is the clique complex of its connection graph truncated at
dimension 2 (spec §5.1, A7): its triangles are the 3-cliques.  The same
functions analyse an input mesh, whose own χ, orientability and components
are the reference a reconstruction is compared with ([P09] §V).

A compact connected surface is classified by its χ, its orientability and
its number of boundary loops b: orientable of genus g = (2 − χ − b) / 2, or
non-orientable with k = 2 − χ − b crosscaps (a disk: χ 1, b 1; a Möbius
strip: χ 0, non-orientable, b 1, k 1).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from numba import njit
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ["triangles_from_edges", "orient_triangles", "Component", "Topology", "analyse",
           "homeomorphic", "surface_genus"]


def _csr(n: int, edges: np.ndarray):
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    rows = np.concatenate([e[:, 0], e[:, 1]])
    cols = np.concatenate([e[:, 1], e[:, 0]])
    m = coo_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)), shape=(n, n)).tocsr()
    m.sum_duplicates()
    m.sort_indices()
    return m.indptr.astype(np.int64), m.indices.astype(np.int64)


@njit(cache=True)
def _cliques3(indptr, indices):
    n = indptr.shape[0] - 1
    cap = 16
    out = np.zeros((cap, 3), dtype=np.int64)
    m = 0
    for i in range(n):
        for a in range(indptr[i], indptr[i + 1]):
            j = indices[a]
            if j <= i:
                continue
            # common neighbours k > j of i and j (both lists sorted)
            p = indptr[i]
            q = indptr[j]
            while p < indptr[i + 1] and q < indptr[j + 1]:
                u = indices[p]
                w = indices[q]
                if u < w:
                    p += 1
                elif w < u:
                    q += 1
                else:
                    if u > j:
                        if m == cap:
                            cap *= 2
                            new = np.zeros((cap, 3), dtype=np.int64)
                            new[:m] = out[:m]
                            out = new
                        out[m, 0] = i
                        out[m, 1] = j
                        out[m, 2] = u
                        m += 1
                    p += 1
                    q += 1
    return out[:m]


def triangles_from_edges(n_vertices: int, edges: np.ndarray) -> np.ndarray:
    """All 3-cliques of the graph, as (t, 3) int32 rows ``i < j < k``."""
    if len(edges) == 0:
        return np.zeros((0, 3), dtype=np.int32)
    indptr, indices = _csr(n_vertices, edges)
    return _cliques3(indptr, indices).astype(np.int32)


def short_boundary_loops(n_vertices: int, edges: np.ndarray, max_edges: int) -> np.ndarray:
    """(n_vertices,) bool: the vertices on a component of boundary edges (edges of
    exactly one 3-clique) that has at most ``max_edges`` edges: a small hole of the
    complex rather than a border."""
    out = np.zeros(n_vertices, dtype=bool)
    tris = triangles_from_edges(n_vertices, edges)
    if len(tris) == 0 or max_edges < 3:
        return out
    sides = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [0, 2]]]), axis=1)
    key, count = np.unique(sides, axis=0, return_counts=True)
    b = key[count == 1]
    if len(b) == 0:
        return out
    g = coo_matrix((np.ones(len(b)), (b[:, 0], b[:, 1])), shape=(n_vertices, n_vertices))
    _, label = connected_components(g, directed=False)
    comp_edges = np.bincount(label[b[:, 0]], minlength=label.max() + 1)
    short = comp_edges <= max_edges
    on_b = np.zeros(n_vertices, dtype=bool)
    on_b[b.ravel()] = True
    out[on_b & short[label]] = True
    return out


def _edge_incidence(tris: np.ndarray):
    """Per triangle-side: undirected edge id, and +1/-1 for its direction."""
    t = np.asarray(tris, dtype=np.int64)
    a = np.stack([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]], axis=1).reshape(-1, 2)
    direction = np.where(a[:, 0] < a[:, 1], 1, -1).astype(np.int64)
    key = np.sort(a, axis=1)
    uniq, eid = np.unique(key, axis=0, return_inverse=True)
    return uniq, eid.reshape(-1), direction


@njit(cache=True)
def _orient_bfs(n_tris, eid, direction, n_edges):
    # side s = 3*t + c belongs to triangle t; sides grouped by edge id
    order = np.argsort(eid, kind="mergesort")
    start = np.zeros(n_edges + 1, dtype=np.int64)
    for s in range(eid.shape[0]):
        start[eid[s] + 1] += 1
    for e in range(n_edges):
        start[e + 1] += start[e]
    sign = np.zeros(n_tris, dtype=np.int64)
    comp = np.full(n_tris, -1, dtype=np.int64)
    orientable_comp = np.ones(n_tris, dtype=np.bool_)
    queue = np.zeros(n_tris, dtype=np.int64)
    nc = 0
    for seed in range(n_tris):
        if sign[seed] != 0:
            continue
        sign[seed] = 1
        comp[seed] = nc
        head = 0
        tail = 0
        queue[tail] = seed
        tail += 1
        while head < tail:
            t = queue[head]
            head += 1
            for c in range(3):
                s = 3 * t + c
                e = eid[s]
                for q in range(start[e], start[e + 1]):
                    s2 = order[q]
                    t2 = s2 // 3
                    if t2 == t:
                        continue
                    # consistent: sign[t]*dir[s] == -sign[t2]*dir[s2]
                    want = -sign[t] * direction[s] * direction[s2]
                    if sign[t2] == 0:
                        sign[t2] = want
                        comp[t2] = nc
                        queue[tail] = t2
                        tail += 1
                    elif sign[t2] != want:
                        orientable_comp[nc] = False
        nc += 1
    return sign, comp, orientable_comp[:nc]


def orient_triangles(tris: np.ndarray) -> tuple[np.ndarray, bool]:
    """Flip triangles so that neighbours agree where the surface allows.

    Returns the re-oriented (t, 3) array and whether every edge-connected
    piece could be oriented consistently.
    """
    t = np.asarray(tris, dtype=np.int64)
    if len(t) == 0:
        return t.astype(np.int32), True
    uniq, eid, direction = _edge_incidence(t)
    sign, _, orientable = _orient_bfs(len(t), eid, direction, len(uniq))
    out = t.copy()
    flip = sign < 0
    out[flip] = out[flip][:, [0, 2, 1]]
    return out.astype(np.int32), bool(orientable.all())


@dataclass(frozen=True)
class Component:
    """One connected component.  ``manifold``: a surface, possibly with boundary
    (every edge on one or two triangles, every vertex's link one path or one
    cycle); for a curve, a closed curve.  ``boundary_loops``: the cycles of
    edges that lie on one triangle only.  ``genus`` (for a surface: g if
    orientable, the crosscap number k if not) is None unless ``manifold``."""

    vertices: int
    edges: int
    faces: int
    euler: int
    orientable: bool
    closed: bool
    genus: int | None
    boundary_loops: int = 0
    manifold: bool = True

    def key(self) -> tuple[int, bool, int]:
        """What classifies a compact surface: (χ, orientable, boundary loops)."""
        return (self.euler, self.orientable, self.boundary_loops)


@dataclass(frozen=True)
class Topology:
    """Topological summary of a complex (a curve graph or a triangulated surface)."""

    dim: int
    vertices: int
    edges: int
    faces: int
    euler: int
    orientable: bool
    closed: bool
    components: tuple[Component, ...] = field(default_factory=tuple)

    @property
    def n_components(self) -> int:
        return len(self.components)

    @property
    def boundary_loops(self) -> int:
        """Boundary loops over all components (0 for a closed surface)."""
        return int(sum(c.boundary_loops for c in self.components))

    @property
    def manifold(self) -> bool:
        """Every component is a surface (possibly with boundary) or a closed curve."""
        return bool(self.components) and all(c.manifold for c in self.components)

    @property
    def genus(self) -> int | None:
        """Sum of the components' genera (None if any is not a surface, or a curve)."""
        if self.dim != 2 or not self.manifold:
            return None
        return int(sum(c.genus for c in self.components))

    def to_dict(self) -> dict:
        return {
            "euler": self.euler,
            "orientable": self.orientable,
            "components": self.n_components,
            "genus": self.genus,
            "closed": self.closed,
            "boundary_loops": self.boundary_loops,
            "manifold": self.manifold,
            "vertices": self.vertices,
            "edges": self.edges,
            "faces": self.faces,
            "per_component": [c.__dict__ for c in self.components],
        }


def surface_genus(euler: int, orientable: bool, boundary_loops: int = 0) -> int | None:
    """g = (2 − χ − b) / 2 if orientable, k = 2 − χ − b crosscaps if not
    (None when no compact surface has these numbers)."""
    d = 2 - int(euler) - int(boundary_loops)
    if orientable:
        return d // 2 if d >= 0 and d % 2 == 0 else None
    return d if d >= 1 else None


def analyse(n_vertices: int, edges: np.ndarray, triangles: np.ndarray | None, dim: int) -> Topology:
    """χ, orientability, closedness, boundary loops and genus, per connected component.

    For ``dim == 1`` the complex is the graph itself: a component is closed
    when every vertex has degree 2 (a closed curve, χ = 0).  For ``dim == 2``
    it is the triangles plus their edges and vertices (edges not on any
    triangle count too); a component is a surface (``manifold``) when every
    edge lies on one or two triangles and every vertex's link is one path or
    one cycle, and closed when moreover every edge lies on exactly two
    triangles and every vertex's triangle fan is one cycle.  Its boundary
    loops are the connected pieces of the edges on one triangle only.
    """
    e = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    t = np.zeros((0, 3), dtype=np.int64) if triangles is None else np.asarray(triangles, np.int64)
    if dim == 2 and len(t):
        tri_edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [0, 2]]]), axis=1)
        e = np.unique(np.concatenate([np.sort(e, axis=1), tri_edges]), axis=0)
    elif len(e):
        e = np.unique(np.sort(e, axis=1), axis=0)
    n = int(n_vertices)
    if n == 0:
        return Topology(dim, 0, 0, 0, 0, True, False, ())
    g = coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
    nc, label = connected_components(g, directed=False)
    vcount = np.bincount(label, minlength=nc)
    ecount = np.bincount(label[e[:, 0]], minlength=nc) if len(e) else np.zeros(nc, int)
    degree = np.bincount(e.ravel(), minlength=n) if len(e) else np.zeros(n, int)
    comps = []
    if dim == 1:
        for c in range(nc):
            closed = bool(np.all(degree[label == c] == 2))
            eu = int(vcount[c] - ecount[c])
            comps.append(Component(int(vcount[c]), int(ecount[c]), 0, eu, True, closed, None,
                                   0, closed))
        return Topology(1, n, len(e), 0, int(n - len(e)), True,
                        all(c.closed for c in comps), tuple(comps))
    fcount = np.bincount(label[t[:, 0]], minlength=nc) if len(t) else np.zeros(nc, int)
    orient_ok = np.ones(nc, dtype=bool)
    closed_ok = np.ones(nc, dtype=bool)
    manifold_ok = np.zeros(nc, dtype=bool)
    loops = np.zeros(nc, dtype=np.int64)
    if len(t):
        uniq, eid, direction = _edge_incidence(t)
        _, tcomp, orientable = _orient_bfs(len(t), eid, direction, len(uniq))
        # triangle-components → vertex components
        for k in range(len(orientable)):
            if not orientable[k]:
                orient_ok[label[t[tcomp == k][0, 0]]] = False
        per_edge = np.bincount(eid, minlength=len(uniq))
        bad_e = uniq[per_edge != 2]
        closed_ok[np.unique(label[bad_e[:, 0]])] = False
        # edges of the graph not on any triangle: neither closed nor a surface
        manifold_ok[:] = True
        if len(e) != len(uniq):
            lone = ~np.isin(e[:, 0] * n + e[:, 1], uniq[:, 0] * n + uniq[:, 1])
            closed_ok[np.unique(label[e[lone, 0]])] = False
            manifold_ok[np.unique(label[e[lone, 0]])] = False
        manifold_ok[np.unique(label[uniq[per_edge > 2][:, 0]])] = False
        # boundary loops: pieces of the graph of the edges on one triangle
        be = uniq[per_edge == 1]
        if len(be):
            gb = coo_matrix((np.ones(len(be)), (be[:, 0], be[:, 1])), shape=(n, n))
            _, blab = connected_components(gb, directed=False)
            bv = np.unique(be.ravel())
            pieces = np.unique(np.stack([label[bv], blab[bv]], axis=1), axis=0)
            loops = np.bincount(pieces[:, 0], minlength=nc)
        # vertex fans: in a closed surface, faces around v = edges around v
        fan_f = np.bincount(t.ravel(), minlength=n)
        bad_v = (fan_f != degree) | (degree < 3)
        # a single fan cycle: the link (edges opposite v) is connected
        closed_ok[np.unique(label[bad_v])] = False
        closed_ok &= _fans_connected(n, t, label, nc)
        # a surface with boundary: every vertex's link one path or one cycle
        bad_link = _links(n, t)
        bad_link |= np.bincount(t.ravel(), minlength=n) == 0  # a vertex on no triangle
        manifold_ok[np.unique(label[bad_link])] = False
    else:
        closed_ok[:] = False
    for c in range(nc):
        eu = int(vcount[c] - ecount[c] + fcount[c])
        closed = bool(closed_ok[c] and fcount[c] > 0)
        man = bool((manifold_ok[c] or closed) and fcount[c] > 0)
        b = 0 if closed else int(loops[c])
        g = surface_genus(eu, bool(orient_ok[c]), b) if man else None
        comps.append(Component(int(vcount[c]), int(ecount[c]), int(fcount[c]), eu,
                               bool(orient_ok[c]), closed, g, b, man and g is not None))
    comps.sort(key=lambda c: -c.vertices)
    return Topology(2, n, len(e), len(t), int(n - len(e) + len(t)), bool(orient_ok.all()),
                    all(c.closed for c in comps), tuple(comps))


def _opposite_edges(n, t):
    """``(starts, opp)``: the edges opposite each vertex in its triangles (for a in
    (a, b, c): (b, c)), grouped by vertex; vertex v's are ``opp[starts[v]:starts[v+1]]``."""
    v = t.ravel()
    opp = np.stack([t[:, [1, 2]], t[:, [2, 0]], t[:, [0, 1]]], axis=1).reshape(-1, 2)
    order = np.argsort(v, kind="stable")
    starts = np.searchsorted(v[order], np.arange(n + 1))
    return starts, np.ascontiguousarray(opp[order])


def _links(n, t) -> np.ndarray:
    """Per vertex: True if its link (the edges opposite it) is neither one path
    nor one cycle (vertices on no triangle: False)."""
    return _link_check(*_opposite_edges(n, t))


@njit(cache=True)
def _link_check(starts, opp):
    n = starts.shape[0] - 1
    bad = np.zeros(n, dtype=np.bool_)
    for v in range(n):
        a, b = starts[v], starts[v + 1]
        m = b - a
        if m == 0:
            continue
        # the link's vertices, their degrees, and its pieces (a small union-find)
        ids = np.unique(opp[a:b].ravel())
        k = ids.shape[0]
        deg = np.zeros(k, dtype=np.int64)
        root = np.arange(k)
        for i in range(m):
            x = np.searchsorted(ids, opp[a + i, 0])
            y = np.searchsorted(ids, opp[a + i, 1])
            deg[x] += 1
            deg[y] += 1
            while root[x] != x:
                x = root[x]
            while root[y] != y:
                y = root[y]
            if x != y:
                root[x] = y
        pieces = 0
        for i in range(k):
            if root[i] == i:
                pieces += 1
        one_piece = pieces == 1 and deg.max() <= 2
        # a connected graph of degree ≤ 2 is a cycle (m = k ≥ 3) or a path (m = k − 1)
        if not one_piece or not ((m == k and k >= 3) or m == k - 1):
            bad[v] = True
    return bad


def _fans_connected(n, t, label, nc) -> np.ndarray:
    """Per component: every vertex's link (opposite edges) is one connected piece."""
    ok = np.ones(nc, dtype=bool)
    bad = _fan_check(*_opposite_edges(n, t))
    if bad.any():
        ok[np.unique(label[np.nonzero(bad)[0]])] = False
    return ok


@njit(cache=True)
def _fan_check(starts, opp):
    n = starts.shape[0] - 1
    bad = np.zeros(n, dtype=np.bool_)
    for v in range(n):
        a, b = starts[v], starts[v + 1]
        m = b - a
        if m == 0:
            continue
        # walk the link from the first edge; all m edges must be reached
        verts = np.zeros(2 * m, dtype=np.int64)
        for i in range(m):
            verts[2 * i] = opp[a + i, 0]
            verts[2 * i + 1] = opp[a + i, 1]
        used = np.zeros(m, dtype=np.bool_)
        used[0] = True
        cur = opp[a, 1]
        first = opp[a, 0]
        steps = 1
        while cur != first and steps < m + 1:
            found = False
            for i in range(m):
                if not used[i] and (opp[a + i, 0] == cur or opp[a + i, 1] == cur):
                    used[i] = True
                    cur = opp[a + i, 1] if opp[a + i, 0] == cur else opp[a + i, 0]
                    steps += 1
                    found = True
                    break
            if not found:
                break
        if steps != m or cur != first:
            bad[v] = True
    return bad


def homeomorphic(result: Topology, reference: Topology | Sequence[tuple] | None) -> bool | None:
    """Same classes of compact surface as the reference, component by component:
    the multisets of (χ, orientable, boundary loops) agree ([P09] §V, extended
    to surfaces with boundary), and every component of ``result`` is a surface
    (a closed curve, for curves).  None without a reference.  A reference given
    as tuples has (χ, orientable[, boundary loops]) per component."""
    if reference is None:
        return None
    if not result.components or not all(c.manifold for c in result.components):
        return False
    if result.dim == 1 and not result.closed:
        return False
    ref = (sorted(c.key() for c in reference.components) if isinstance(reference, Topology)
           else sorted((int(x[0]), bool(x[1]), int(x[2]) if len(x) > 2 else 0)
                       for x in reference))
    return sorted(c.key() for c in result.components) == ref
