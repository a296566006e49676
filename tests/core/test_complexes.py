"""soam_core.topology on hand-made complexes with known χ, orientability, boundary
loops, components and genus: closed and open, orientable and not, one piece and
several (test_topology.py has the open surfaces' certificate in more detail)."""

import numpy as np
import pytest

from soam_core.topology import analyse, homeomorphic, orient_triangles, triangles_from_edges


def grid_surface(m, n, twist_u=False, wrap_v=True, wrap_u=True, rows=None):
    """An m × n grid of quads, two triangles each, glued into a surface.

    u (index i, m columns) wraps round, with j -> -j (a twist) if ``twist_u``;
    v (index j, n rows) wraps round if ``wrap_v`` (else it is an interval of n
    vertices, n - 1 quads).  Torus: wrap both; Klein bottle: wrap both, twist u;
    annulus: wrap u only; Möbius strip: wrap u with a twist, v an interval.
    """
    def vid(i, j):
        if i == m and wrap_u:
            i = 0
            if twist_u:
                j = (-j) % n if wrap_v else (n - 1 - j)
        j = j % n if wrap_v else j
        return i * n + j

    tris = []
    for i in range(m if wrap_u else m - 1):
        for j in range(n if wrap_v else n - 1):
            a, b, c, d = vid(i, j), vid(i + 1, j), vid(i + 1, j + 1), vid(i, j + 1)
            tris += [(a, b, c), (a, c, d)]
    return (m if wrap_u else m) * n, np.array(tris)


def octahedron(offset=0):
    eq = [1, 2, 3, 4]
    t = [(0, eq[k], eq[(k + 1) % 4]) for k in range(4)] + \
        [(5, eq[(k + 1) % 4], eq[k]) for k in range(4)]
    return 6, np.array(t) + offset


# the 6-vertex real projective plane (hemi-icosahedron)
RP2 = np.array([(0, 1, 2), (0, 2, 3), (0, 3, 4), (0, 4, 5), (0, 5, 1), (1, 2, 4), (2, 3, 5),
                (3, 4, 1), (4, 5, 2), (5, 1, 3)])


def _edges(t):
    t = np.asarray(t)
    e = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [0, 2]]]), axis=1)
    return np.unique(e, axis=0)


def _topo(n, tris):
    return analyse(n, _edges(tris), tris, 2)


def _complexes():
    torus = grid_surface(5, 6)
    klein = grid_surface(5, 6, twist_u=True)
    moebius = grid_surface(7, 2, twist_u=True, wrap_v=False)
    annulus = grid_surface(7, 3, wrap_v=False)
    disk = grid_surface(4, 4, wrap_u=False, wrap_v=False)
    n1, o1 = octahedron()
    n2, o2 = octahedron(6)
    two_spheres = (12, np.vstack([o1, o2]))
    nt, tt = grid_surface(5, 6)
    sphere_torus = (6 + nt, np.vstack([o1, tt + 6]))
    return {
        # name: (complex, χ, orientable, closed, components, genus, boundary loops)
        "sphere": ((n1, o1), 2, True, True, 1, 0, 0),
        "torus": (torus, 0, True, True, 1, 1, 0),
        "klein": (klein, 0, False, True, 1, 2, 0),
        "rp2": ((6, RP2), 1, False, True, 1, 1, 0),
        "moebius": (moebius, 0, False, False, 1, 1, 1),
        "annulus": (annulus, 0, True, False, 1, 0, 2),
        "disk": (disk, 1, True, False, 1, 0, 1),
        "two_spheres": (two_spheres, 4, True, True, 2, 0, 0),
        "sphere_and_torus": (sphere_torus, 2, True, True, 2, 1, 0),
    }


COMPLEXES = _complexes()


@pytest.mark.parametrize("name", list(COMPLEXES))
def test_known_invariants(name):
    (n, tris), chi, orientable, closed, ncomp, genus, loops = COMPLEXES[name]
    t = _topo(n, tris)
    assert t.vertices == n and t.faces == len(tris)
    assert t.euler == chi
    assert t.orientable is orientable
    assert t.closed is closed
    assert t.manifold
    assert t.n_components == ncomp
    assert t.genus == genus
    assert t.boundary_loops == loops
    assert sum(c.euler for c in t.components) == chi
    d = t.to_dict()
    assert (d["euler"], d["orientable"], d["components"], d["genus"], d["closed"],
            d["boundary_loops"]) == (chi, orientable, ncomp, genus, closed, loops)


def test_per_component_keys_and_genera():
    t = _topo(*COMPLEXES["sphere_and_torus"][0])
    assert sorted((c.euler, c.orientable, c.closed, c.genus) for c in t.components) == \
        [(0, True, True, 1), (2, True, True, 0)]
    n, tris = COMPLEXES["torus"][0]
    nk, tk = COMPLEXES["klein"][0]
    mixed = _topo(n + nk, np.vstack([tris, tk + n]))
    assert not mixed.orientable and mixed.genus == 1 + 2
    assert sorted(c.orientable for c in mixed.components) == [False, True]


def test_an_edge_on_no_triangle_or_a_pinched_vertex_opens_a_surface():
    n, tris = COMPLEXES["sphere"][0]
    e = np.vstack([_edges(tris), [[0, 5]]])  # a chord through the octahedron
    t = analyse(n, e, tris, 2)
    assert not t.closed and not t.manifold and t.genus is None and t.euler == 1
    # two octahedra sharing one vertex: every edge has two triangles, but the
    # shared vertex's fan is two cycles
    o2 = octahedron(5)[1]  # vertex 5 of the first is vertex 0 of the second
    t = _topo(11, np.vstack([tris, o2]))
    assert t.euler == 3 and not t.closed and not t.manifold and t.n_components == 1


def test_curves():
    cyc = np.array([(i, (i + 1) % 6) for i in range(6)])
    t = analyse(6, cyc, None, 1)
    assert (t.euler, t.closed, t.n_components) == (0, True, 1)
    t = analyse(6, cyc[:-1], None, 1)  # a path
    assert (t.euler, t.closed) == (1, False)
    two = np.vstack([cyc, cyc + 6])
    t = analyse(12, two, None, 1)
    assert (t.euler, t.closed, t.n_components) == (0, True, 2)
    t = analyse(4, np.array([(0, 1), (0, 2), (0, 3), (1, 2)]), None, 1)  # degree 3
    assert not t.closed and t.euler == 0


def test_triangles_are_the_3_cliques():
    n, tris = COMPLEXES["sphere"][0]
    got = triangles_from_edges(n, _edges(tris))
    assert sorted(map(tuple, got)) == sorted(tuple(sorted(x)) for x in tris)
    k4 = np.array([(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)])
    assert len(triangles_from_edges(4, k4)) == 4
    assert len(triangles_from_edges(4, k4[:-1])) == 2
    assert triangles_from_edges(3, np.zeros((0, 2), int)).shape == (0, 3)


@pytest.mark.parametrize("name, orientable", [("torus", True), ("sphere", True),
                                              ("disk", True), ("annulus", True),
                                              ("klein", False), ("moebius", False),
                                              ("rp2", False)])
def test_orient_triangles(name, orientable):
    (n, tris) = COMPLEXES[name][0]
    rng = np.random.default_rng(1)
    scrambled = tris.copy()
    flip = rng.random(len(tris)) < 0.5
    scrambled[flip] = scrambled[flip][:, [0, 2, 1]]
    out, ok = orient_triangles(scrambled)
    assert ok is orientable
    assert sorted(map(tuple, np.sort(out, axis=1))) == sorted(map(tuple, np.sort(tris, axis=1)))
    if orientable:  # every interior edge is used once in each direction
        directed = np.concatenate([out[:, [0, 1]], out[:, [1, 2]], out[:, [2, 0]]])
        assert len(np.unique(directed, axis=0)) == len(directed)


def test_homeomorphic():
    T = {name: _topo(*c[0]) for name, c in COMPLEXES.items()}
    assert homeomorphic(T["torus"], T["torus"]) is True
    assert homeomorphic(T["torus"], [(0, True)]) is True
    assert homeomorphic(T["klein"], T["torus"]) is False  # same χ, not orientable
    assert homeomorphic(T["torus"], T["klein"]) is False
    assert homeomorphic(T["klein"], [(0, False)]) is True
    assert homeomorphic(T["sphere"], T["torus"]) is False
    assert homeomorphic(T["two_spheres"], T["sphere"]) is False  # one component too many
    assert homeomorphic(T["two_spheres"], [(2, True), (2, True)]) is True
    assert homeomorphic(T["sphere_and_torus"], [(0, True), (2, True)]) is True  # any order
    assert homeomorphic(T["sphere_and_torus"], [(2, True), (2, True)]) is False
    # open surfaces are told apart by their boundary loops as well
    assert homeomorphic(T["annulus"], T["annulus"]) is True
    assert homeomorphic(T["annulus"], T["moebius"]) is False
    assert homeomorphic(T["moebius"], [(0, False, 1)]) is True
    assert homeomorphic(T["moebius"], [(0, False)]) is False  # a Klein bottle's numbers
    assert homeomorphic(T["disk"], T["sphere"]) is False
    assert homeomorphic(T["torus"], None) is None
