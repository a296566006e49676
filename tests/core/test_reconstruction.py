"""End-to-end reconstructions with the default parameters (fixed seeds).

Each checks the paper's criterion against the input's own values: all units
stable, and the same Euler characteristic and orientability (per component).
"""

import numpy as np
import pytest

from soam_core import UnitState, load_input, run
from soam_core.params import preset

MESHES = ["torus", "eight", "spot", "kitten", "genus3", "fertility", "bunny", "botijo",
          pytest.param("boot", marks=pytest.mark.xfail(
              reason="known open problem (issue 2): the boot's lace straps lie 0.5-2 units "
                     "above the tongue, finer than its vertex sample supports; the default run "
                     "keeps holes and singular units there", strict=True))]


def _check_homeomorphic(result, source):
    rep = result.report()
    assert rep["converged"], rep["diagnosis"]
    assert result.verified
    assert np.all(result.snapshot.states == UnitState.PATCH)
    ref = source.reference
    assert rep["euler"] == ref.euler
    assert rep["orientable"] == ref.orientable
    assert rep["components"] == ref.n_components
    assert rep["homeomorphic"] is True
    t = result.topology
    # a closed triangulated surface: E = 3(V - χ), F = 2(V - χ)
    assert t.edges == 3 * (t.vertices - t.euler)
    assert t.faces == 2 * (t.vertices - t.euler)


@pytest.mark.parametrize("shape", ["sphere", "torus", "klein4d"])
def test_builtin_surfaces(shape):
    src = load_input(shape)
    r = run(src, preset("default").replace(dim=2), seed=1, max_signals=3_000_000)
    _check_homeomorphic(r, src)
    if shape == "klein4d":
        assert r.report()["orientable"] is False and r.report()["euler"] == 0


@pytest.mark.parametrize("shape", ["helix", "knot"])
def test_curves_close_with_degree_two(shape):
    src = load_input(shape)
    r = run(src, preset("default").replace(dim=1), seed=1, max_signals=2_000_000)
    rep = r.report()
    assert rep["converged"] and rep["homeomorphic"]
    assert rep["components"] == 1 and rep["euler"] == 0
    deg = np.bincount(r.snapshot.edges.ravel(), minlength=r.snapshot.n_units)
    assert np.all(deg == 2)


def test_helix_as_a_surface_is_not_a_curve():
    # [P09] Fig. 1: told k = 2, the same sample is treated as a surface
    src = load_input("helix")
    r = run(src, preset("default").replace(dim=2), seed=1, max_signals=200_000)
    assert r.snapshot.triangles.shape[0] > 0 or not r.converged


def test_klein_bottle_in_r3_does_not_converge():
    src = load_input("klein3d")
    r = run(src, preset("default"), seed=1, max_signals=1_500_000)
    rep = r.report()
    assert not rep["converged"]
    d = rep["diagnosis"]
    assert d["symptom"] == "b"
    # singular units sit on the self-intersection: the figure-8 immersion crosses
    # itself where the tube's profile passes through its centre circle, i.e. close
    # to the circle of radius a = 2 (in the parametrisation's units) round the z axis
    snap = r.snapshot
    sing = snap.original_positions()[snap.states == UnitState.SINGULAR]
    assert len(sing) >= 3
    radial = np.hypot(sing[:, 0], sing[:, 1])
    assert np.median(np.abs(radial - 2.0)) < 0.35 and np.median(np.abs(sing[:, 2])) < 0.35


@pytest.mark.slow
@pytest.mark.parametrize("mesh", MESHES)
def test_sample_meshes(mesh, data_dir):
    src = load_input(str(data_dir / f"{mesh}.ply"))
    r = run(src, preset("default"), seed=1, max_signals=20_000_000)
    _check_homeomorphic(r, src)


@pytest.mark.parametrize("n_points", [3000, 10000])
def test_sparse_and_dense_samples_of_one_surface(data_dir, n_points):
    """The defaults hold across sample densities: a vertex subset of kitten.ply
    as a bare point cloud (no faces, no normals), and the full 40,000-vertex mesh."""
    import trimesh

    from soam_core.sources import PointSetSource

    full = load_input(str(data_dir / "kitten.ply"))
    mesh = trimesh.load(data_dir / "kitten.ply")
    idx = np.random.default_rng(0).choice(len(mesh.vertices), n_points, replace=False)
    sparse = PointSetSource(mesh.vertices[idx], name=f"kitten-{n_points}",
                            reference=full.reference)
    for src in (sparse, full):
        r = run(src, preset("default"), seed=1, max_signals=10_000_000)
        _check_homeomorphic(r, src)


def test_sparse_cloud_keeps_holes_without_the_jitter(data_dir):
    """The paper's protocol (the samples themselves) on 3,000 of kitten's
    vertices: edges go unwitnessed and the holes never close.  This is what
    ``sample_jitter`` is for; if it ever converges, the default needs a rethink."""
    import trimesh

    from soam_core.sources import PointSetSource

    mesh = trimesh.load(data_dir / "kitten.ply")
    idx = np.random.default_rng(0).choice(len(mesh.vertices), 3000, replace=False)
    src = PointSetSource(mesh.vertices[idx], name="kitten-3000")
    r = run(src, preset("default").replace(sample_jitter=0.0), seed=1, max_signals=3_000_000)
    assert not r.converged
    assert r.diagnosis["symptom"] == "a"  # persistent connected units: holes
    assert r.snapshot.counts[UnitState.CONNECTED] > 0
    assert "sample_jitter=1" in r.diagnosis["remedy"]


def test_the_remedy_for_holes_depends_on_the_input(data_dir):
    from soam_core.runner import remedy_for

    p = preset("default")
    mesh = load_input(str(data_dir / "torus.ply"))
    assert "--sampling surface" in remedy_for("a", mesh, p)
    assert remedy_for("b", mesh, p) is None  # singular units: not a density problem
    assert remedy_for("a", load_input(str(data_dir / "torus.ply"), sampling="surface"), p) is None
    assert remedy_for("a", load_input("sphere"), p) is None  # fresh samples
