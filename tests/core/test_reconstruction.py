"""End-to-end reconstructions with the default parameters (fixed seeds).

Each checks the paper's criterion against the input's own values: all units
stable, and the same Euler characteristic and orientability (per component).
"""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from soam_core import UnitState, load_input, run
from soam_core.params import preset

MESHES = ["torus", "eight", "spot", "kitten", "genus3", "fertility", "bunny", "botijo"]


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


def test_helix_as_a_surface_never_converges():
    """[P09] Fig. 1: told k = 2, the curve's network is one cycle whose units each
    see two unconnected neighbours: no unit gets past CONNECTED (a hole, for a
    surface; holes refine, so it keeps growing), there is no triangle, and the
    run reports persistent holes, with the cause the network shows: it is a curve, so the
    input may be one, to be run with --dim 1 (not a matter of density)."""
    src = load_input("helix")
    r = run(src, preset("default").replace(dim=2), seed=1, max_signals=200_000)
    snap = r.snapshot
    assert not r.converged and len(snap.triangles) == 0
    assert set(np.unique(snap.states)) <= {UnitState.ACTIVE, UnitState.HABITUATED,
                                           UnitState.CONNECTED}
    n_conn = int((snap.states == UnitState.CONNECTED).sum())
    assert n_conn > 0.8 * snap.n_units
    deg = np.bincount(snap.edges.ravel(), minlength=snap.n_units)
    assert np.all(deg == 2) and len(snap.edges) == snap.n_units  # one cycle
    assert r.topology.n_components == 1
    assert r.diagnosis["symptom"] == "a" and r.diagnosis["where"]["units"] == n_conn
    assert r.diagnosis["curve"] == {"units": snap.n_units, "edges": snap.n_units}
    assert "the network is a curve" in r.diagnosis["explanation"]
    assert r.diagnosis["remedy"] == "if the input is a curve, run it as one: --dim 1"


def test_klein_bottle_in_r3_does_not_converge():
    src = load_input("klein3d")
    r = run(src, preset("default"), seed=1, max_signals=1_500_000)
    rep = r.report()
    assert not rep["converged"]
    d = rep["diagnosis"]
    assert d["curve"] is None  # it has triangles: a surface, if not a manifold one
    # at 1.5 M signals it is still growing along the self-intersection (about 12 %
    # in the last quarter): the diagnosis says so, and names the persistent singular units
    assert d["symptom"] == "refining"
    assert d["persistent_states"].get("singular", 0) > 20
    assert "singular units persist" in d["explanation"]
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


@pytest.mark.slow
def test_boot_keeps_singular_units(data_dir):
    """Known open problem (issue 2): in the boot's lace region (straps 1-2 units
    thick, sharp creases) singular units persist: symptom (b), or, since the
    signals follow the lifted surface (issue 10), a network still growing slowly
    at 20 M signals (5.1 % in the last quarter, just over the 5 % of "refining"),
    whose diagnosis names the singular units too.  What fails must be that, not a
    crash or a false certificate."""
    src = load_input(str(data_dir / "boot.ply"))
    r = run(src, preset("default"), seed=1, max_signals=20_000_000)
    rep = r.report()
    assert not rep["converged"] and rep["homeomorphic"] is False
    d = rep["diagnosis"]
    assert d["symptom"] in ("b", "refining"), d["explanation"]
    sing = rep["counts"]["singular"]
    assert sing >= 3 and d["persistent_states"]["singular"] == sing
    if d["symptom"] == "refining":  # and says that they are there
        assert f"{sing} singular units persist" in d["explanation"]


@pytest.mark.slow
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
    ``sample_jitter`` is for; if it ever converges, the default needs a rethink.  With
    quad flips and the bridge guard (the defaults since session 16) it keeps its holes
    too, but grows more slowly (208 units at 3 M signals, 9 % in the last quarter:
    "refining"); the diagnosis of holes is checked with the paper's edge rules."""
    import trimesh

    from soam_core.sources import PointSetSource

    mesh = trimesh.load(data_dir / "kitten.ply")
    idx = np.random.default_rng(0).choice(len(mesh.vertices), 3000, replace=False)
    src = PointSetSource(mesh.vertices[idx], name="kitten-3000")
    r = run(src, preset("default").replace(sample_jitter=0.0), seed=1, max_signals=3_000_000)
    assert not r.converged and r.snapshot.counts[UnitState.CONNECTED] > 0
    r = run(src, preset("default").replace(sample_jitter=0.0, quad_flip="off",
                                           bridge_guard="off"),
            seed=1, max_signals=3_000_000)
    assert not r.converged
    assert r.diagnosis["symptom"] == "a"  # persistent connected units: holes
    assert r.snapshot.counts[UnitState.CONNECTED] > 0
    assert "sample_jitter=1" in r.diagnosis["remedy"]


def test_the_remedy_for_holes_depends_on_the_input(data_dir):
    from soam_core.runner import remedy_for

    p = preset("default")
    mesh = load_input(str(data_dir / "torus.ply"))
    assert "--sampling surface" in remedy_for("a", mesh, p)
    # singular units on a mesh: not a density problem, but maybe a groove
    assert remedy_for("b", mesh, p) is None  # the default lifts already
    assert "normal_lift" in remedy_for("b", mesh, p.replace(normal_lift=0))
    assert remedy_for("b", load_input("klein3d"), p) is None  # not a mesh
    assert remedy_for("a", load_input(str(data_dir / "torus.ply"), sampling="surface"), p) is None
    assert remedy_for("a", load_input("sphere"), p) is None  # fresh samples


def _groove_box(path, opening_deg):
    """A box (2 x 1 x 1) with a V-groove 0.8 deep along its length whose faces
    meet at ``opening_deg``: a sphere (χ = 2) with a sharp concave crease."""
    import trimesh

    w = 0.8 * np.tan(np.radians(opening_deg / 2))
    P = np.array([(0, 0), (2, 0), (2, 1), (1 + w, 1), (1, 0.2), (1 - w, 1), (0, 1)], float)
    n = len(P)
    V = np.vstack([np.c_[P, np.zeros(n)], np.c_[P, np.ones(n)]])
    cap = [(4, 5, 6), (4, 6, 0), (4, 0, 1), (4, 1, 2), (4, 2, 3)]
    F = [(a, c, b) for a, b, c in cap] + [(a + n, b + n, c + n) for a, b, c in cap]
    for i in range(n):
        j = (i + 1) % n
        F += [(i, j, j + n), (i, j + n, i + n)]
    m = trimesh.Trimesh(V, F)
    m.fix_normals()
    for _ in range(5):
        m = m.subdivide()
    m.export(path)
    return path


def test_quad_flips_and_the_bridge_guard_together_settle_the_groove_without_the_lift(tmp_path):
    """Near the groove's crease the two faces' units trade edges: a witness of the other
    face adds an edge that no triangle of either face can hold (at most one neighbour in
    common) or that is the second diagonal of a quad.  Refusing the first at units whose
    links are already disks, and keeping the Delaunay diagonal of the second, the groove
    converges even without the lift (seed 1: 2.6 M signals, 264 units); either rule alone
    does not (χ -12 and -3 at 3 M)."""
    src = load_input(_groove_box(str(tmp_path / "groove20.ply"), 20), sampling="surface")
    base = preset("default").replace(normal_lift=0)
    r = run(src, base, seed=1, max_signals=3_000_000)
    _check_homeomorphic(r, src)
    for one_off in (dict(quad_flip="off"), dict(bridge_guard="off")):
        assert not run(src, base.replace(**one_off), seed=1, max_signals=3_000_000).converged


def test_a_narrow_groove_defeats_the_normal_test_but_not_the_normal_lift(tmp_path):
    # A 20-degree V-groove: its two faces face almost opposite ways (cos -0.94),
    # so the normal test keeps them apart, except near the crease, where the
    # units' normals mix and the two faces' units keep trading edges.  (With the
    # paper's edge rules; quad flips and the bridge guard settle those trades: below.)
    src = load_input(_groove_box(str(tmp_path / "groove20.ply"), 20), sampling="surface")
    assert src.reference.euler == 2
    r = run(src, preset("default").replace(normal_lift=0, quad_flip="off", bridge_guard="off"),
            seed=1, max_signals=3_000_000)
    rep = r.report()
    assert not rep["converged"]
    # at 3 M signals the groove's singular units persist (symptom b; with the paper's
    # η_stable rule the network still grows around them: refining): the diagnosis
    # names them, and says what to try
    assert rep["diagnosis"]["symptom"] in ("b", "refining")
    assert rep["diagnosis"]["persistent_states"]["singular"] > 0
    assert "normal_lift" in rep["diagnosis"]["remedy"]
    # In position-and-normal space the two faces are far apart at any distance.
    for seed in (1, 2):
        r = run(src, preset("default"), seed=seed, max_signals=10_000_000)  # lifts: λ_n = 6
        _check_homeomorphic(r, src)
        # the network is reported in the input's space, on the surface
        P = r.snapshot.positions
        assert P.shape[1] == 3
        X, _ = src.sample(400_000, np.random.default_rng(0))
        d, _ = cKDTree(X).query(P)
        assert np.median(d) < 1.0  # scale 256; units at the box's edges sit a little inside


def test_the_normal_lift_is_fixed_for_a_network_and_seeded(data_dir):
    from soam_core.runner import feed, make_model

    src = load_input(str(data_dir / "torus.ply"))
    p = preset("default")
    assert p.normal_lift > 0
    runs = []
    for _ in range(2):
        m = make_model(src, p, seed=3)
        feed(m, src, 100_000, np.random.default_rng(3))
        runs.append(m.snapshot())
    assert runs[0].positions.shape[1] == 3  # the normal part stays inside
    assert np.array_equal(runs[0].positions, runs[1].positions)
    assert np.array_equal(runs[0].edges, runs[1].edges)
    assert m._st["pos"].shape[1] == 6  # inside, units live in position-and-normal space
    m.set_params(params=p.replace(normal_lift=0))  # weighs the next signals' normals
    feed(m, src, 1000, np.random.default_rng(4))
    assert m._st["pos"].shape[1] == 6
    # without normals (a built-in shape) there is nothing to lift
    sphere = load_input("sphere")
    m = make_model(sphere, p, seed=3)
    feed(m, sphere, 1000, np.random.default_rng(3))
    assert m._st["pos"].shape[1] == 3
