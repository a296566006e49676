"""The link predicates (spec §5.2–5.3), the cusp rule and the state machine (§5.4)."""

import numpy as np
import pytest

from soam_core import _kernels as K
from soam_core.states import UnitState as S

from graphs import Graph, cone, cycle, path

NONE, HALF, SPHERE, SING, CUSP = (K.LINK_NONE, K.LINK_HALF_SPHERE, K.LINK_SPHERE,
                                  K.LINK_SINGULAR, K.LINK_CUSP)


# the worked examples of spec §5.3 (k = 2), with the canonical rule
@pytest.mark.parametrize("name, n, link_edges, expected", [
    ("cycle C4", 4, cycle([1, 2, 3, 4]), SPHERE),
    ("cycle C6", 6, cycle([1, 2, 3, 4, 5, 6]), SPHERE),
    ("triangle C3 (tetrahedron)", 3, cycle([1, 2, 3]), CUSP),
    ("path P2 (one edge)", 2, [(1, 2)], HALF),
    ("path P5", 5, path([1, 2, 3, 4, 5]), HALF),
    ("star K1,3", 4, [(1, 2), (1, 3), (1, 4)], SING),
    ("theta graph", 4, cycle([1, 2, 3, 4]) + [(1, 3)], SING),
    ("C5 + isolated", 6, cycle([1, 2, 3, 4, 5]), SING),
    ("two disjoint cycles", 8, cycle([1, 2, 3, 4]) + cycle([5, 6, 7, 8]), SING),
    ("C4 + path", 6, cycle([1, 2, 3, 4]) + [(5, 6)], SING),
    ("two disjoint paths", 4, [(1, 2), (3, 4)], NONE),
    ("path + isolated", 3, [(1, 2)], NONE),
    ("all isolated", 3, [], NONE),
    ("single neighbour", 1, [], NONE),
    ("C4 + path + isolated (canonical: singular)", 7, cycle([1, 2, 3, 4]) + [(5, 6)], SING),
])
def test_link_type_table(name, n, link_edges, expected):
    assert cone(link_edges, n).link(0) == expected, name


def test_link_type_isolated_unit():
    assert Graph(1, []).link(0) == NONE


@pytest.mark.parametrize("deg, expected", [(0, NONE), (1, HALF), (2, SPHERE), (3, SING),
                                           (5, SING)])
def test_link_type_curves_depends_on_degree_only(deg, expected):
    g = cone([], deg) if deg else Graph(1, [])
    assert g.link(0, dim=1) == expected


def test_cusp_rule_sends_connected_to_singular():
    # K4: every unit's link is a triangle
    g = Graph(4, [(0, 1), (0, 2), (0, 3), (1, 2), (2, 3), (1, 3)])
    states = [S.CONNECTED] * 4
    assert g.next_state(0, states) == S.SINGULAR
    # with k = 1 there is no cusp rule: degree 3 is singular anyway
    assert g.next_state(0, states, dim=1) == S.SINGULAR


def octahedron():
    # vertices 0..5, 0/5 poles; every link is a 4-cycle
    eq = [1, 2, 3, 4]
    edges = cycle(eq) + [(0, v) for v in eq] + [(5, v) for v in eq]
    return Graph(6, edges)


def test_octahedron_state_sequence():
    g = octahedron()
    st = np.full(6, S.HABITUATED, dtype=np.int8)
    # habituated with habituated neighbours -> connected
    assert g.next_state(0, st) == S.CONNECTED
    st[:] = S.CONNECTED
    assert g.next_state(0, st) == S.DISK          # link is a C4
    st[0] = S.DISK
    assert g.next_state(0, st) == S.DISK          # neighbours not yet regular
    st[:] = S.DISK
    assert g.next_state(0, st) == S.PATCH         # all neighbours regular
    st[:] = S.PATCH
    st[1] = S.CONNECTED
    assert g.next_state(0, st) == S.DISK          # a neighbour fell back
    st[1] = S.ACTIVE
    assert g.next_state(0, st) == S.HABITUATED    # a fresh neighbour: back to habituated


def test_one_transition_per_win_from_singular():
    g = octahedron()
    st = np.full(6, S.PATCH, dtype=np.int8)
    st[0] = S.SINGULAR
    seq = []
    for _ in range(3):
        st[0] = g.next_state(0, st)
        seq.append(S(st[0]))
    assert seq == [S.CONNECTED, S.DISK, S.PATCH]


def test_active_needs_habituated_counter():
    g = octahedron()
    st = np.zeros(6, dtype=np.int8)
    f = np.full(6, 0.5)
    assert g.next_state(0, st, firing=f) == S.ACTIVE
    f[0] = 0.24
    assert g.next_state(0, st, firing=f) == S.HABITUATED


def test_half_disk_and_boundary():
    # a unit on the rim of a fan: link is a path
    g = cone(path([1, 2, 3, 4]), 4)
    st = np.full(5, S.CONNECTED, dtype=np.int8)
    assert g.next_state(0, st) == S.HALF_DISK
    st[:] = S.HALF_DISK
    assert g.next_state(0, st) == S.BOUNDARY
    st[0] = S.PATCH  # a patch whose link became a path falls back to connected
    assert g.next_state(0, st) == S.CONNECTED


def test_euler_relation_on_octahedron():
    from soam_core.topology import analyse, triangles_from_edges

    g = octahedron()
    edges = [(i, int(j)) for i in range(6) for j in g.nbr[i, :g.deg[i]] if i < j]
    tris = triangles_from_edges(6, np.array(edges))
    t = analyse(6, np.array(edges), tris, 2)
    assert (t.vertices, t.edges, t.faces, t.euler) == (6, 12, 8, 2)
    assert t.closed and t.orientable and t.genus == 0
    assert t.edges == 3 * (t.vertices - t.euler) and t.faces == 2 * (t.vertices - t.euler)
