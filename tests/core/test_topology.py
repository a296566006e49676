"""The certificate on hand-made complexes: χ, orientability, boundary loops, genus."""

import numpy as np
import pytest

from soam_core.topology import Topology, analyse, homeomorphic, surface_genus

from open_meshes import cut_mesh, cylinder, disk, euler_and_loops, hemisphere, strip


def topo(F, n=None):
    F = np.asarray(F)
    return analyse(n or int(F.max()) + 1, np.zeros((0, 2), np.int64), F, 2)


def classes(t: Topology):
    return sorted((c.euler, c.orientable, c.boundary_loops, c.genus) for c in t.components)


@pytest.mark.parametrize("name, F, expected", [
    ("disk", disk(6), [(1, True, 1, 0)]),
    ("annulus", strip(6), [(0, True, 2, 0)]),
    ("moebius", strip(6, twist=True), [(0, False, 1, 1)]),
    ("cylinder", cylinder(4, 8), [(0, True, 2, 0)]),
    ("two disks", np.vstack([disk(5), disk(7, first=6)]), [(1, True, 1, 0)] * 2),
    ("hemisphere", hemisphere()[1], [(1, True, 1, 0)]),
])
def test_surfaces_with_boundary_are_classified(name, F, expected):
    t = topo(F)
    assert classes(t) == expected
    assert t.manifold and not t.closed
    assert t.boundary_loops == sum(x[2] for x in expected)
    assert (t.euler, t.boundary_loops) == euler_and_loops(F)


def test_moebius_strip_is_not_an_annulus():
    moebius, annulus = topo(strip(6, twist=True)), topo(strip(6))
    assert moebius.euler == annulus.euler == 0
    assert homeomorphic(moebius, annulus) is False
    assert homeomorphic(moebius, [(0, False, 1)]) is True
    assert homeomorphic(annulus, topo(cylinder(3, 7))) is True


def test_holes_are_counted_against_the_reference():
    # a hemisphere with one triangle removed (a hole) is an annulus, not a disk
    V, F = hemisphere()
    ref = topo(F)
    holed = topo(F[np.arange(len(F)) != 25])
    assert (holed.euler, holed.boundary_loops) == (0, 2)
    assert homeomorphic(holed, ref) is False
    assert homeomorphic(topo(F), ref) is True
    # the same χ with other loops is another surface: a cylinder with a hole is a pair
    # of pants (χ −1, b 3), not a torus with a hole (χ −1, b 1)
    F = cylinder(4, 8)
    pants = topo(F[np.arange(len(F)) != 20])
    assert classes(pants) == [(-1, True, 3, 0)]
    assert homeomorphic(pants, [(-1, True, 3)]) is True
    assert homeomorphic(pants, [(-1, True, 1)]) is False


def test_closed_surfaces_keep_no_loops():
    # an octahedron: closed, χ 2, no boundary, genus 0
    F = np.array([(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4),
                  (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)])
    t = topo(F)
    assert t.closed and t.manifold and t.boundary_loops == 0 and t.genus == 0
    assert homeomorphic(t, [(2, True)]) is True
    assert homeomorphic(t, [(2, True, 1)]) is False


def test_non_manifold_complexes_are_not_surfaces():
    bowtie = np.array([(0, 1, 2), (0, 3, 4)])  # two triangles sharing one vertex
    t = topo(bowtie)
    assert not t.manifold and t.genus is None
    assert homeomorphic(t, [(1, True, 1)]) is False
    fin = np.array([(0, 1, 2), (0, 1, 3), (0, 1, 4)])  # an edge on three triangles
    assert not topo(fin).manifold
    # a disk with a dangling edge is not a surface
    F = disk(5)
    e = np.array([[1, 9]])
    t = analyse(10, e, F, 2)
    assert not t.components[0].manifold


def test_surface_genus_formula():
    assert surface_genus(1, True, 1) == 0     # disk
    assert surface_genus(-1, True, 1) == 1    # torus with a hole
    assert surface_genus(0, False, 1) == 1    # Möbius strip
    assert surface_genus(0, False, 0) == 2    # Klein bottle
    assert surface_genus(2, True, 1) is None  # no surface has χ 2 and a boundary loop


def test_cut_meshes_are_open_surfaces(data_dir):
    import trimesh

    for name, normal in (("torus", (0, 0, 1)), ("genus3", (1, 0, 0))):
        m = trimesh.load(data_dir / f"{name}.ply", process=False)
        V, F = cut_mesh(np.asarray(m.vertices), np.asarray(m.faces), normal)
        t = topo(F, len(V))
        chi, loops = euler_and_loops(F)
        assert t.n_components == 1 and t.manifold and loops > 0
        assert (t.euler, t.boundary_loops) == (chi, loops)
        assert t.genus == (2 - chi - loops) // 2
