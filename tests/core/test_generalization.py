"""The mechanisms that let one default fit inputs it was not tuned on (issue 10):
area-weighted draws of finite samples, refinement where holes persist, the bare
point-cloud mode of a mesh, and the "still refining" diagnosis."""

import numpy as np
import pytest
from soam_core import SOAM, SOAMParams, UnitState, load_input, run
from soam_core import _kernels as K
from soam_core.io import InputError
from soam_core.params import PRESETS, preset
from soam_core.runner import REFINING_GROWTH, diagnose, remedy_for
from soam_core.sources import MeshSource, PointSetSource


def _uneven_plane_mesh():
    """A unit square in z = 0 meshed finely on its left half (x < 0.5) and
    coarsely on its right half: the same area, very different vertex counts."""
    verts, faces = [], []
    for x0, x1, nx, ny in ((0.0, 0.5, 40, 80), (0.5, 1.0, 4, 8)):
        xs = np.linspace(x0, x1, nx + 1)
        ys = np.linspace(0, 1, ny + 1)
        base = len(verts)
        for x in xs:
            for y in ys:
                verts.append((x, y, 0.0))
        for i in range(nx):
            for j in range(ny):
                a = base + i * (ny + 1) + j
                b = a + ny + 1
                faces += [(a, b, a + 1), (a + 1, b, b + 1)]
    return np.array(verts), np.array(faces)


def test_mesh_vertex_areas_sum_to_the_surface_area():
    V, F = _uneven_plane_mesh()
    src = MeshSource(V, F, name="plane")
    w = src.point_areas()
    assert w.sum() == pytest.approx(256.0 ** 2, rel=1e-9)  # the unit square at scale 256
    assert w.min() >= 0


def test_area_weighted_draws_follow_the_area_not_the_vertex_count():
    """The fine half holds ~95 % of the vertices and half of the area: uniform
    draws give it ~95 % of the signals, area-weighted draws half."""
    V, F = _uneven_plane_mesh()
    src = MeshSource(V, F, name="plane")
    fine = src.points[:, 0] < 0.5 * 256
    share_vertices = fine.mean()
    assert share_vertices > 0.9
    X, *_ = src.sample_full(200_000, np.random.default_rng(1), weighted=False)
    assert (X[:, 0] < 128 - 1e-9).mean() == pytest.approx(share_vertices, abs=0.01)
    X, *_ = src.sample_full(200_000, np.random.default_rng(1), weighted=True)
    # vertices on the seam x = 0.5 stand for area on both sides
    left = (X[:, 0] < 128 - 1e-9).mean()
    seam = (np.abs(X[:, 0] - 128) < 1e-9).mean()
    assert left == pytest.approx(0.5, abs=0.03), (left, seam)


def test_point_cloud_weights_follow_the_local_spacing_and_clip_outliers():
    rng = np.random.default_rng(2)
    dense = rng.uniform(0, 1, size=(4000, 2))
    sparse = rng.uniform(1, 2, size=(250, 2))
    outlier = np.array([[40.0, 40.0]])
    P = np.hstack([np.vstack([dense, sparse, outlier]), np.zeros((4251, 1))])
    src = PointSetSource(P, dim_hint=2)
    w = src.point_areas()
    med = np.median(w)
    # a sparse point stands for about 16x the area of a dense one
    ratio = np.median(w[4000:4250]) / np.median(w[:4000])
    assert 8 < ratio < 30
    assert w[-1] == pytest.approx(PointSetSource.MAX_WEIGHT_RATIO * med)
    idx = src._draw(100_000, np.random.default_rng(3), True)
    share_sparse = ((idx >= 4000) & (idx < 4250)).mean()
    assert 0.35 < share_sparse < 0.65  # by area the two squares are equal
    idx = src._draw(100_000, np.random.default_rng(3), False)
    assert ((idx >= 4000) & (idx < 4250)).mean() == pytest.approx(250 / 4251, abs=0.01)


def test_same_seed_same_weighted_draws():
    V, F = _uneven_plane_mesh()
    src = MeshSource(V, F, name="plane")
    a = src.sample_full(1000, np.random.default_rng(7), weighted=True)[0]
    b = src.sample_full(1000, np.random.default_rng(7), weighted=True)[0]
    assert np.array_equal(a, b)


def test_cloud_sampling_of_a_mesh_keeps_its_reference_and_drops_faces(data_dir):
    src = load_input(str(data_dir / "torus.ply"), sampling="cloud")
    mesh = load_input(str(data_dir / "torus.ply"))
    assert type(src) is PointSetSource
    assert src.faces is None and src.normals_estimated and not mesh.normals_estimated
    assert src.reference.euler == mesh.reference.euler == 0
    assert src.reference.orientable
    assert src.n_points == mesh.n_points
    np.testing.assert_allclose(src.points, mesh.points)


def test_unknown_sampling_is_refused_with_the_choices():
    with pytest.raises(InputError, match="cloud"):
        load_input("sphere", sampling="spray")


def _two_unit_model(hole_wins, **kw):
    """Two units that only ever see signals on themselves: each becomes
    CONNECTED (its link is one isolated neighbour) and stays so, a hole that
    no signal can close."""
    p = SOAMParams(hole_wins=hole_wins, inactivity_limit=0, **kw)
    m = SOAM(p, scale_to=None, random_state=0)
    a, c = np.array([0.0, 0.0, 0.0]), np.array([10.0, 0.0, 0.0])
    m.partial_fit(np.vstack([a, c]))
    return m, a, c


def _feed_alternating(m, a, c, wins):
    X = np.empty((2 * wins, 3))
    X[0::2] = a
    X[1::2] = c
    m.partial_fit(X)
    return m.snapshot()


@pytest.mark.parametrize("hole_wins", [0, 30])
def test_a_persistent_hole_refines_only_after_hole_wins(hole_wins):
    m, a, c = _two_unit_model(hole_wins)
    snap = _feed_alternating(m, a, c, 20)
    assert (snap.states == UnitState.CONNECTED).all()
    assert snap.thresholds == pytest.approx([25.0, 25.0])  # not yet persistent
    snap = _feed_alternating(m, a, c, 100)
    assert (snap.states == UnitState.CONNECTED).all()
    if hole_wins == 0:
        assert snap.thresholds == pytest.approx([25.0, 25.0])  # the paper: CONNECTED keeps r
    else:
        # wins 31.. habituate r like singular wins: (α_r (R − r) − 1) / τ_r,hab each
        p = m.params_
        r = 25.0
        alpha = 1.0 / (p.R - p.r_min)
        # the run of CONNECTED wins starts a few wins in (after habituation) and
        # the threshold moves once it exceeds 30: it sits on the singular rule's path
        rs = [r]
        for _ in range(200):
            r += (alpha * (p.R - r) - 1.0) / p.tau_r_hab
            rs.append(r)
        got = float(snap.thresholds[0])
        assert got < 20.0
        k = int(np.argmin(np.abs(np.array(rs) - got)))
        assert abs(rs[k] - got) < 1e-9, "the threshold follows the singular rule exactly"
        assert 60 < k < 100  # 120 wins, minus habituation, minus the 30 of grace


@pytest.mark.parametrize("spacing", [5.0, 20.0])
def test_holes_refine_only_while_the_sample_can_witness_a_finer_network(spacing):
    """c_h = 2: a hole's rim refines while r > 2 × the local sample spacing."""
    m, a, c = _two_unit_model(5, hole_spacing=2.0, r_min_local=0.0)
    X = np.empty((800, 3))
    X[0::2] = a
    X[1::2] = c
    m.partial_fit(X, spacing=np.full(800, spacing))
    thr = m.snapshot().thresholds
    assert (m.snapshot().states == UnitState.CONNECTED).all()
    if spacing == 20.0:  # 2 × 20 > R: the sample is too sparse for any refinement
        assert thr == pytest.approx([25.0, 25.0])
    else:  # refined down to 2 × 5 = 10, and no further (one step past it at most)
        assert (thr <= 10.0).all() and (thr > 9.0).all()


def _triangle_model(params):
    """Three mutually adjacent habituated units, built by hand: each one's link
    is a single edge, a half-disk; together they are a disk with a boundary."""
    m = SOAM(params, scale_to=None, random_state=0)
    pts = np.array([[0.0, 0, 0], [10.0, 0, 0], [5.0, 8.0, 0]])
    m.partial_fit(pts[:2])
    st = m._st
    K.add_unit(pts[2], params.R, st["pos"], st["firing"], st["thr"], st["state"],
               st["last_win"], st["alive"], st["counts"], st["deg"], m._cell, st["head"],
               st["nxt"], st["prv"], st["bucket"], st["free"], st["cnt"], m._grid_d)
    for i, j in ((0, 1), (1, 2), (0, 2)):
        K._add_edge(st["nbr"], st["age"], st["deg"], i, j, st["lt"])
    st["firing"][:3] = 0.2
    st["counts"][st["state"][:3]] -= 1
    st["state"][:3] = UnitState.HABITUATED
    st["counts"][UnitState.HABITUATED] += 3
    return m, pts


@pytest.mark.parametrize("bstable", [True, False])
def test_boundary_units_count_as_holes_only_when_boundaries_are_not_stable(bstable):
    # (hole_loop = 0: this lone triangle's border is a loop of 3 edges, which the
    # short-loop rule of open inputs would take for a hole, see test_open_surfaces)
    m, pts = _triangle_model(SOAMParams(hole_wins=5, inactivity_limit=0, hole_loop=0,
                                        boundary_stable=bstable))
    m.partial_fit(np.tile(pts, (40, 1)))  # each unit wins 40 times, on itself
    snap = m.snapshot()
    assert snap.n_units == 3 and len(snap.edges) == 3
    assert set(snap.states.tolist()) == {UnitState.BOUNDARY}
    if bstable:  # a true boundary: the threshold stays at R
        assert snap.thresholds == pytest.approx([25.0] * 3)
    else:  # on a closed surface a boundary is the rim of a hole: it refines
        assert (snap.thresholds < 24.0).all()


def test_presets_paper_and_jsoam_keep_the_papers_protocol():
    for name in ("paper", "jsoam"):
        p = PRESETS[name]
        assert p.sample_weights == "uniform" and p.hole_wins == 0
        assert p.sample_jitter == 0 and p.normal_lift == 0
    d = preset("default")
    assert d.sample_weights == "area" and d.r_min_local == 1.0
    assert d.hole_wins == 0  # an option: it over-refined fresh-sample runs
    for name in ("paper", "jsoam"):
        p = PRESETS[name]
        assert p.r_min_local == 0.0 and p.normal_spread == 0.0
        assert p.vertex_jitter == 0.0 and p.cloud_normals == "none"
    assert d.vertex_jitter == 0.5 and d.cloud_normals == "crust"


def _fake_snapshot(n_units):
    m = SOAM(SOAMParams(), random_state=0)
    m.partial_fit(np.random.default_rng(0).normal(size=(n_units, 3)))
    return m.snapshot()


def test_diagnosis_names_a_run_that_was_still_refining():
    snap = _fake_snapshot(50)
    counts = lambda n: [0, 0, n, 0, 0, 0, 0, 0]  # noqa: E731  (all CONNECTED)
    growing = [(k * 1000, counts(100 + 10 * k)) for k in range(1, 41)]
    d = diagnose(snap, growing)
    assert d["symptom"] == "refining"
    assert "grew from 410 to 500 units" in d["explanation"]
    flat = [(k * 1000, counts(500)) for k in range(1, 41)]
    assert diagnose(snap, flat)["symptom"] == "a"
    # just under the growth limit is not refining
    n0 = 1000
    edge = [(k, counts(n0 if k <= 30 else int(n0 * (1 + REFINING_GROWTH) - 1)))
            for k in range(1, 41)]
    assert diagnose(snap, edge)["symptom"] == "a"
    src = load_input("sphere")
    assert "max-signals" in remedy_for("refining", src, SOAMParams())


def test_diagnosis_blames_a_clouds_estimated_normals_where_their_fits_are_not_flat(data_dir):
    """homer's vertices as a bare cloud keep singular units at the gap between its legs and
    its lips, where the estimated normals are off (README): the diagnosis says so and what
    to give it; its mesh, and the same points with their normals given, get no such line.
    (With the edge rules of session 16, quad flips and bridge guards, the cloud converges
    at seed 0; without them, and with the fitted normals alone, not refined by the cloud's
    crust, it is the failing run this diagnosis is about.)"""
    from soam_core.sources import PointSetSource

    path = str(data_dir / "homer.ply")
    cloud = load_input(path, sampling="cloud")
    r = run(cloud, SOAMParams(quad_flip="off", bridge_guard="off", cloud_normals="estimate"),
            seed=0, max_signals=1_000_000)
    assert not r.converged
    d = r.diagnosis
    blame = d["normals_unreliable"]
    assert d["symptom"] in ("a", "b") and blame is not None
    assert blame["share"] >= 0.5 and blame["share"] >= 1.5 * blame["all_units_share"]
    assert "estimated normals are unreliable" in d["explanation"]
    assert d["remedy"].startswith("give the points their own normals")
    # the flatness the rule reads: a plane's points are flat, a crease's not
    g = np.stack(np.meshgrid(np.arange(6.0), np.arange(6.0)), -1).reshape(-1, 2)
    plane = PointSetSource(np.c_[g, np.zeros(len(g))])
    assert np.allclose(plane.fit_flatness(), 0.0, atol=1e-12)
    fold = PointSetSource(np.c_[g, np.abs(g[:, 0] - 2.5) * 2.0])  # a sharp V-shaped crease
    crease, flank = np.abs(g[:, 0] - 2.5) < 1, np.abs(g[:, 0] - 2.5) > 2
    assert np.median(fold.fit_flatness()[crease]) > 0.03
    assert np.allclose(fold.fit_flatness()[flank], 0.0, atol=1e-12)
    # no estimate, no blame: the same points with the mesh's normals given
    mesh = load_input(path)
    given = PointSetSource(mesh.points, normals=mesh.normals, normalise=False,
                           reference=mesh.reference)
    assert given.normals_given and not given.normals_estimated
    r2 = run(given, SOAMParams(), seed=0, max_signals=200_000)
    assert r2.converged or r2.diagnosis["normals_unreliable"] is None


def test_diagnosis_says_when_a_cloud_is_not_a_1_sample_of_its_thin_parts(data_dir):
    """A cloud whose points are spaced wider than the surface's local feature size at most
    of them (knight_sparse: 502 vertices) is not a 1-sample: the diagnosis says so, with the
    share, and what to give it; the measure itself: every point of a plate thinner than
    its spacing, no point of a sphere far larger than it."""
    from soam_core.runner import UNDERSAMPLED_SHARE
    from soam_core.sources import PointSetSource

    g = np.stack(np.meshgrid(np.arange(12.0), np.arange(12.0)), -1).reshape(-1, 2)
    plate = PointSetSource(np.r_[np.c_[g, np.zeros(len(g))], np.c_[g, np.full(len(g), 0.3)]],
                           normalise=False, estimate_normals=True)
    assert plate.undersampled().mean() > 0.9
    k = np.arange(1500) + 0.5
    phi, z = np.pi * (1 + 5 ** 0.5) * k, 1 - 2 * k / 1500
    ball = 10 * np.c_[np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z]
    sphere = PointSetSource(ball, normalise=False, estimate_normals=True)
    assert sphere.local_spacing.max() < 2 and not sphere.undersampled().any()
    assert PointSetSource(g, normalise=False).undersampled() is None  # a plane curve's

    path = str(data_dir / "knight_sparse.ply")
    r = run(load_input(path, sampling="cloud"), SOAMParams(), seed=0, max_signals=300_000)
    assert not r.converged
    d = r.diagnosis
    assert d["symptom"] in ("a", "b", "refining")
    assert d["undersampled"]["share"] > max(0.8, UNDERSAMPLED_SHARE)
    assert "not a 1-sample" in d["explanation"] and "scan its thin parts" in d["remedy"]
    assert d["remedy"].startswith("give the points their own normals")
    # its mesh's vertices know their sides: no such line
    m = run(load_input(path), SOAMParams(), seed=0, max_signals=30_000)
    assert m.converged or m.diagnosis["undersampled"] is None


def test_jittered_cloud_signals_carry_no_spacing_so_no_floor():
    """r_min_local bounds the resolution by the spacing of a sample drawn as it is;
    jittered signals are fresh points of each sample's disk, so they carry 0."""
    rng = np.random.default_rng(4)
    P = np.c_[rng.uniform(0, 1, (3000, 2)), np.zeros(3000)]
    src = PointSetSource(P, dim_hint=2)
    _, _, S0, _ = src.sample_full(500, np.random.default_rng(5), jitter=0.0)
    _, _, S1, _ = src.sample_full(500, np.random.default_rng(5), jitter=1.0)
    assert (S0 > 0).all() and np.isin(S0, src.local_spacing).all()
    assert (S1 == 0).all()


# --- normals of a bare point cloud (cloud_normals) --------------------------

def _sign_agreement(est, ref):
    d = (est * ref).sum(1)
    return max(np.mean(d > 0.9), np.mean(d < -0.9))


def _flipped_share(est, ref):
    """The share of points whose normal in ``est`` points away from ``ref``'s, up to
    one global sign (only consistency matters to the lift)."""
    d = (est * ref).sum(1)
    return min(np.mean(d < 0), np.mean(d > 0))


def test_estimated_cloud_normals_agree_with_the_meshs_with_one_sign(data_dir):
    """PCA gives each point's normal line; the spanning-tree walk must give the
    whole torus one consistent side (the mesh's normals, or all flipped)."""
    cloud = load_input(str(data_dir / "torus.ply"), sampling="cloud")
    mesh = load_input(str(data_dir / "torus.ply"))
    assert _sign_agreement(cloud.normals, mesh.normals) > 0.99
    # the walk is what makes them agree: PCA alone picks signs at random
    rng = np.random.default_rng(0)
    flipped = cloud.normals * rng.choice([-1.0, 1.0], size=(cloud.n_points, 1))
    assert _sign_agreement(flipped, mesh.normals) < 0.7


def test_the_walk_does_not_cross_thin_parts(data_dir):
    """homer's fingers and ears are thinner than two sample spacings, so the
    k-NN graph joins their two sides; a walk that crosses there freely gives
    about 2 % of the points the wrong side (measured), one that avoids
    leaving a point along its normal under 0.3 %."""
    cloud = load_input(str(data_dir / "homer.ply"), sampling="cloud")
    mesh = load_input(str(data_dir / "homer.ply"))
    assert _flipped_share(cloud.normals, mesh.normals) < 0.01


def test_cloud_normals_none_feeds_no_normals(data_dir):
    from soam_core.runner import feed

    from soam_core.tracking import Reframed, TrackSource

    cloud = load_input(str(data_dir / "torus.ply"), sampling="cloud")
    # a sequence's frames are wrapped (re-framed, then tracked): the same rule holds
    framed = Reframed(cloud, cloud.scale, cloud.offset)
    for src in (cloud, framed, TrackSource([framed, framed], name="seq")):
        seen = {}
        for mode in ("estimate", "none"):
            m = SOAM(preset("default").replace(cloud_normals=mode), random_state=0)
            feed(m, src, 2000, np.random.default_rng(0))
            seen[mode] = m._st["pos"].shape[1]  # the space the units live in
        # with normals the network lives in position-and-normal space (R^6)
        assert seen == {"estimate": 6, "none": 3}, type(src).__name__


# --- vertex_jitter: a drawn vertex moves on its osculating disk ---------------

def _sphere_mesh(n=400):
    import trimesh
    m = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
    return np.asarray(m.vertices), np.asarray(m.faces)


def test_vertex_jitter_moves_a_vertex_within_its_dual_cell_on_the_triangles():
    """A drawn vertex stands for its dual cell: it moves to a point of one of its own
    faces, in the third of it nearest to the vertex (the area its weight counts),
    with the normal interpolated there; its spacing is kept (r_min_local)."""
    V, F = _sphere_mesh()
    src = MeshSource(V, F, name="sphere")
    rng = np.random.default_rng(3)
    X0, _, S0, N0 = src.sample_full(4000, np.random.default_rng(3), weighted=True)
    X, _, S, N = src.sample_full(4000, np.random.default_rng(3), weighted=True,
                                 vertex_jitter=0.5)
    P = src.points
    vid = np.array([np.flatnonzero((P == x).all(1))[0] for x in X0])  # the drawn vertices
    moved = np.linalg.norm(X - X0, axis=1)
    assert np.median(moved) > 0.2 * np.median(S)
    # each signal is in one of its vertex's faces, with the largest weight at the vertex
    best = np.full(len(X), -np.inf)
    for f in F:
        for c in range(3):
            v, a, b = f[c], f[(c + 1) % 3], f[(c + 2) % 3]
            on = vid == v
            if not on.any():
                continue
            A = np.stack([P[a] - P[v], P[b] - P[v]], axis=1)  # (3, 2)
            uv, *_ = np.linalg.lstsq(A, (X[on] - P[v]).T, rcond=None)
            res = np.linalg.norm(A @ uv - (X[on] - P[v]).T, axis=0)
            w0 = 1 - uv.sum(0)
            inside = (res < 1e-6) & (uv.min(0) >= -1e-9) & (w0 >= uv.max(0) - 1e-9)
            best[np.flatnonzero(on)[inside]] = 1.0
    assert (best == 1.0).all()
    # the normal is the interpolated one, close to the sphere's there
    c = -src.offset * src.scale
    radial = (X - c) / np.linalg.norm(X - c, axis=1, keepdims=True)
    unit = N / np.linalg.norm(N, axis=1, keepdims=True)
    assert np.median((unit * radial).sum(1)) > 0.999
    assert np.array_equal(S, S0)
    # half the jitter reaches half as far; none draws the vertices as they are
    Xh, _, _, _ = src.sample_full(4000, np.random.default_rng(3), weighted=True,
                                  vertex_jitter=0.25)
    assert np.allclose(np.linalg.norm(Xh - X0, axis=1), 0.5 * moved)
    assert np.isin(X0, src.points).all()


def test_vertex_jitter_makes_the_signals_follow_the_area_of_uneven_triangles():
    """On a flat square cut into very uneven triangles, the jittered signals fall in
    each triangle in proportion to its area (the drawn vertices alone only reach
    its corners)."""
    rng = np.random.default_rng(0)
    pts = np.vstack([[0, 0], [1, 0], [1, 1], [0, 1], rng.random((40, 2)) ** 3])
    from scipy.spatial import Delaunay

    tri = Delaunay(pts).simplices
    V = np.column_stack([pts, np.zeros(len(pts))])
    src = MeshSource(V, tri, name="square")
    X, _, _, _ = src.sample_full(60000, np.random.default_rng(1), weighted=True,
                                 vertex_jitter=0.5)
    lo, hi = src.points.min(0)[:2], src.points.max(0)[:2]  # the flat square's own axes
    found = Delaunay(pts).find_simplex((X[:, :2] - lo) / (hi - lo))
    assert (found >= 0).all()
    share = np.bincount(found, minlength=len(tri)) / len(X)
    a = src.triangle_areas()
    expect = a / a.sum()
    assert np.abs(share - expect).sum() < 0.05  # total variation against the areas


def test_a_cloud_with_normals_is_jittered_like_mesh_vertices():
    """A cloud whose normals were estimated is a vertex sample without faces: its
    drawn points move on their osculating disks (on the surface, normal turned
    with them) and keep their spacing, so r_min_local bounds the resolution as for
    mesh vertices.  Run without its normals, it gets the flat tangent disk."""
    from soam_core.runner import feed

    V, F = _sphere_mesh()
    cloud = PointSetSource(V, name="sphere-cloud", estimate_normals=True)
    assert cloud.normals_estimated
    R = 1.0 * cloud.scale
    c = -cloud.offset * cloud.scale
    X0, _, S0, N0 = cloud.sample_full(4000, np.random.default_rng(3), weighted=True)
    X, _, S, N = cloud.sample_full(4000, np.random.default_rng(3), weighted=True,
                                   jitter=1.0, vertex_jitter=0.5)
    moved = np.linalg.norm(X - X0, axis=1)
    assert np.median(moved) > 0.2 * np.median(S)
    err = np.abs(np.linalg.norm(X - c, axis=1) - R)
    assert np.median(err) < 0.03 * np.median(moved)  # estimated normals: PCA of 8
    radial = (X - c) / np.linalg.norm(X - c, axis=1, keepdims=True)
    turned = np.median(np.abs((N * radial).sum(1)))
    assert turned > 0.999 and turned > np.median(np.abs((N0 * radial).sum(1)))
    assert np.array_equal(S, S0) and S.min() > 0
    # without vertex_jitter the flat disk of sample_jitter, whose points bound nothing
    Xf, _, Sf, _ = cloud.sample_full(4000, np.random.default_rng(3), weighted=True,
                                     jitter=1.0)
    errf = np.abs(np.linalg.norm(Xf - c, axis=1) - R)
    assert np.median(errf) > 2 * np.median(err) and not Sf.any()
    # feed: cloud_normals = none draws the flat disk (no normals to bend it by)
    asked = {}

    class Spy(PointSetSource):
        def sample_full(self, n, rng, **kw):
            asked[mode] = kw["vertex_jitter"]
            return super().sample_full(n, rng, **kw)

    spy = Spy(V, name="spy", estimate_normals=True)
    for mode in ("estimate", "none"):
        feed(SOAM(preset("default").replace(cloud_normals=mode), random_state=0), spy, 500,
             np.random.default_rng(0))
    assert asked == {"estimate": 0.5, "none": 0.0}


def test_the_remedy_for_a_sparse_cloud_names_its_own_jitter(data_dir):
    from soam_core.runner import remedy_for

    cloud = load_input(str(data_dir / "torus.ply"), sampling="cloud")
    p = preset("default")
    assert "vertex_jitter=0.5" in remedy_for("a", cloud, p.replace(vertex_jitter=0.0))
    bare = p.replace(cloud_normals="none", sample_jitter=0.0)
    assert "sample_jitter=1" in remedy_for("a", cloud, bare)


def test_estimated_normals_agree_across_a_thin_hull(data_dir):
    """boat's hull is thin: the spanning-tree walk alone crossed it once and flipped
    42 % of the points in one piece; with the spectral step the estimated normals'
    signs agree with the mesh's own normals almost everywhere (one global sign)."""
    cloud = load_input(str(data_dir / "boat.ply"), sampling="cloud")
    mesh = load_input(str(data_dir / "boat.ply"))
    flipped = _flipped_share(cloud.normals, mesh.normals)
    assert flipped < 0.01, flipped


def test_spectral_orientation_undoes_a_flipped_region():
    """The walk's signs with a whole cap flipped (what a bad crossing leaves): the
    spectral step makes the sphere's normals agree again, outward from the +x point."""
    V, F = _sphere_mesh()
    cloud = PointSetSource(V, name="sphere-cloud", estimate_normals=True)
    P = cloud.points
    c = -cloud.offset * cloud.scale
    radial = (P - c) / np.linalg.norm(P - c, axis=1, keepdims=True)
    assert ((cloud.normals * radial).sum(1) > 0).all()
    n = cloud.n_points
    rows = np.repeat(np.arange(n), cloud._knn.shape[1])
    cols = cloud._knn.ravel()
    dv = P[cols] - P[rows]
    across = np.abs((dv * radial[rows]).sum(1)) / np.linalg.norm(dv, axis=1)
    bad = radial.copy()
    bad[radial[:, 2] > 0.3] *= -1.0  # a cap the walk got wrong
    lab = np.zeros(n, dtype=np.int64)
    out = cloud._orient_spectral(bad, rows, cols, across, lab, [int(np.argmax(P[:, 0]))])
    assert ((out * radial).sum(1) > 0).all()


# --- estimated normals: signs by mirror agreement -----------------------------

def test_mirror_agreement_holds_on_a_circle_however_far_it_turns():
    """Two points of a circle with its outward normals agree (+1) at any angle
    between them, up to nearly opposite points; flipping one gives -1.  The plain
    n_p . n_q is negative beyond 90°: it calls a sharp crease or the two sides of a
    thin part a flip.  Across a thin plate (outward normals opposite, facing away)
    and across a narrow gap (normals facing each other) the mirror test agrees."""
    from soam_core.sources import _mirror_agreement

    t = np.radians([0.0, 10.0, 60.0, 120.0, 170.0])
    P = np.stack([np.cos(t), np.sin(t), np.zeros_like(t)], axis=1)
    N = P.copy()
    i = np.zeros(4, dtype=np.int64)
    j = np.arange(1, 5)
    assert np.allclose(_mirror_agreement(N, P, i, j), 1.0)
    assert np.allclose(_mirror_agreement(N * np.array([[1], [-1], [-1], [-1], [-1]]), P, i, j),
                       -1.0)
    assert ((N[i] * N[j]).sum(1)[2:] < 0).all()  # the plain test calls 120° and 170° flips
    plate = np.array([[0.0, 0, 0], [0.0, 0, 0.02]])  # the two sides, 0.02 apart
    i1, j1 = np.array([0]), np.array([1])
    assert np.isclose(_mirror_agreement(np.array([[0.0, 0, -1], [0, 0, 1]]), plate, i1, j1), 1)
    assert np.isclose(_mirror_agreement(np.array([[0.0, 0, 1], [0, 0, -1]]), plate, i1, j1), 1)
    assert np.isclose(_mirror_agreement(np.array([[0.0, 0, 1], [0, 0, 1]]), plate, i1, j1), -1)


@pytest.mark.parametrize("name, most", [("boot", 0.02), ("thing_697224", 0.005),
                                        ("knight_sparse", 0.055)])
def test_estimated_normals_keep_their_signs_at_creases_and_thin_parts(data_dir, name, most):
    """The estimated normals' signs agree with the mesh's own (up to one global sign)
    on all but a few points: boot's laces and tongue, thing_697224's sharp CAD creases
    and the 502 points of knight_sparse.  Judged by the plain n_p . n_q the signs were
    wrong on 3.98 %, 1.62 % and 7.17 % of their points."""
    cloud = load_input(str(data_dir / f"{name}.ply"), sampling="cloud")
    mesh = load_input(str(data_dir / f"{name}.ply"))
    flipped = _flipped_share(cloud.normals, mesh.normals)
    assert flipped < most, flipped


def test_a_piece_the_nearest_neighbours_do_not_reach_is_oriented_with_the_rest():
    """A densely sampled cap on the -x side of a sphere, with a gap around it wider
    than the sphere's spacing: no point's 8 nearest neighbours cross the gap, so the
    cap is a piece of its own.  Oriented alone, from its largest x (its rim, facing
    -x), it came out inward; linked to the rest by its shortest edges out, it
    points outward like the sphere."""
    k = np.arange(3000) + 0.5
    phi = np.arccos(1 - 2 * k / 3000)
    th = np.pi * (1 + 5 ** 0.5) * k
    S = np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], axis=1)
    S = S[np.arccos(np.clip(-S[:, 0], -1, 1)) > 0.25]  # a hole around -x
    g = np.linspace(-0.1, 0.1, 15)
    yy, zz = np.meshgrid(g, g)
    keep = yy ** 2 + zz ** 2 < 0.1 ** 2
    cap = np.stack([-np.sqrt(1 - yy[keep] ** 2 - zz[keep] ** 2), yy[keep], zz[keep]], axis=1)
    P = np.vstack([S, cap])
    cloud = PointSetSource(P, name="capped", estimate_normals=True)
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = cloud.n_points
    rows = np.repeat(np.arange(n), cloud._knn.shape[1])
    pieces, _ = connected_components(coo_matrix((np.ones(len(rows)), (rows, cloud._knn.ravel())),
                                                shape=(n, n)), directed=False)
    assert pieces == 2  # the cap is a piece of the k-NN graph by itself
    c = -cloud.offset * cloud.scale
    radial = (cloud.points - c) / np.linalg.norm(cloud.points - c, axis=1, keepdims=True)
    out = (cloud.normals * radial).sum(1)
    assert (out[len(S):] > 0).all()  # the cap points outward
    assert (out > 0).mean() > 0.99


# --- benchmarks/cloud_ablation.py: a cloud with its estimates swapped for its mesh's ----

def _benchmark(name):
    """The module ``benchmarks/<name>.py`` (the benchmarks are scripts, not a package)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[2] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _cloud_ablation():
    return _benchmark("cloud_ablation")


def _distance_to_faces(X, V, F):
    """Each point's distance to the nearest of the triangles ``V[F]`` whose plane
    it projects into (brute force, for a small mesh)."""
    A, B, C = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(B - A, C - A)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    out = np.full(len(X), np.inf)
    for i, x in enumerate(X):
        h = ((x - A) * n).sum(1)
        p = x - h[:, None] * n
        inside = np.ones(len(F), dtype=bool)
        for P0, P1 in ((A, B), (B, C), (C, A)):
            inside &= (np.cross(P1 - P0, p - P0) * n).sum(1) >= -1e-9
        if inside.any():
            out[i] = np.abs(h[inside]).min()
    return out


def test_cloud_ablation_swaps_exactly_the_named_ingredients(data_dir):
    ab = _cloud_ablation()
    path = str(data_dir / "torus.ply")
    mesh = load_input(path)
    plain = ab.hybrid_source(path, ())
    assert plain.normals_estimated and not np.allclose(plain.normals, mesh.normals)
    assert np.allclose(ab.hybrid_source(path, ("normals",)).normals, mesh.normals)
    assert isinstance(ab.hybrid_source(path, ("mesh",)), MeshSource)

    def signals(src):
        X, _, _, N = src.sample_full(300, np.random.default_rng(0), weighted=True,
                                     vertex_jitter=0.5, lift=6.0, normal_scale=0.0)
        return X, N

    # cells: every signal lies on one of the mesh's own (flat) triangles; the cloud's
    # osculating disks are curved, off the coarse torus's faces
    X, N = signals(ab.hybrid_source(path, ("cells",)))
    assert _distance_to_faces(X, mesh.points, mesh.faces).max() < 1e-6
    X0, _ = signals(plain)
    assert np.median(_distance_to_faces(X0, mesh.points, mesh.faces)) > 1e-3
    # the cells' normals are blends of unit normals of one face's corners
    assert np.isfinite(N).all() and (np.linalg.norm(N, axis=1) > 0.9).all()
    # weights: the draws follow the mesh's area weights, not the cloud's spacing
    w = ab.hybrid_source(path, ("weights",))
    w._prepare(6.0, 0.0)
    mesh._prepare(6.0, 0.0)
    assert np.allclose(w.point_areas(), mesh.point_areas())
    assert not np.allclose(plain.point_areas(6.0), mesh.point_areas())


def test_cloud_ablation_cocone_triangulates_the_cloud_alone(data_dir):
    """``cocone``: the cloud's signals go to dual cells of triangles made from its own points
    (the cocone triangles of their Delaunay tetrahedralisation), local ones, covering every
    point; a wrong axis (a tangent direction) keeps a different, far larger set."""
    ab = _cloud_ablation()
    path = str(data_dir / "torus.ply")
    cloud = load_input(path, sampling="cloud")
    F = ab.cocone_faces(cloud.points, cloud.normals)
    assert len(np.unique(F)) == cloud.n_points
    longest = np.linalg.norm(cloud.points[F] - cloud.points[np.roll(F, 1, axis=1)], axis=2)
    assert (longest.max(1) <= 1.01 * cloud.local_spacing[F].max(1)).all()
    assert len(ab.cocone_faces(cloud.points, cloud.tangent_frames()[:, 0])) > 3 * len(F)
    src = ab.hybrid_source(path, ("cocone",))
    X, _, _, N = src.sample_full(300, np.random.default_rng(0), weighted=True,
                                 vertex_jitter=0.5, lift=6.0, normal_scale=0.0)
    assert _distance_to_faces(X, cloud.points, F).max() < 1e-6
    assert (np.linalg.norm(N, axis=1) > 0.9).all()
    with pytest.raises(SystemExit, match="cells and cocone"):
        ab.hybrid_source(path, ("cells", "cocone"))


def test_cloud_ablation_names_a_bad_variant():
    ab = _cloud_ablation()
    assert ab.parse_variant("normals+cells") == ("normals", "cells")
    assert ab.parse_variant("none") == ()
    with pytest.raises(SystemExit, match="normal\\+cells"):
        ab.parse_variant("normal+cells")


def test_cloud_ablation_worst_replaces_only_the_normals_far_off(data_dir):
    """``worst``: the estimates keep their directions where within 25° of the mesh's, take
    the mesh's signs everywhere, and take the mesh's normal only where more than 25° off."""
    ab = _cloud_ablation()
    path = str(data_dir / "torus.ply")
    mesh = load_input(path)
    est = ab.hybrid_source(path, ()).normals
    got = ab.hybrid_source(path, ("worst",)).normals
    dot = (est * mesh.normals).sum(1)
    off = np.abs(dot) < np.cos(np.radians(ab.WORST_DEGREES))
    assert np.allclose(got[off], mesh.normals[off])
    assert np.allclose(np.abs(got[~off]), np.abs(est[~off]))  # the same directions
    assert ((got * mesh.normals).sum(1) > 0).all()  # and the mesh's signs
    # on a made-up case: a right estimate kept (its sign mended), a wrong one replaced
    ref = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    e = np.array([[0.0, np.sin(0.2), -np.cos(0.2)], [0.0, 1.0, 0.0]])
    w = ab.worst_replaced(e, ref)
    assert np.allclose(w[0], -e[0]) and np.allclose(w[1], ref[1])
    with pytest.raises(SystemExit, match="name one"):
        ab.hybrid_source(path, ("normals", "worst"))
    # signs: every estimated direction kept, every sign the mesh's
    sg = ab.hybrid_source(path, ("signs",)).normals
    assert np.allclose(np.abs((sg * est).sum(1)), 1.0)
    assert ((sg * mesh.normals).sum(1) > 0).all()
    # ... however far off (the torus has none beyond 25°: a made-up one, 80° off)
    far = np.array([[np.cos(np.radians(80)), np.sin(np.radians(80)), 0.0]])
    assert np.allclose(ab.worst_replaced(-far, ref[1:], degrees=90.0), far)
    assert np.allclose(ab.worst_replaced(-far, ref[1:]), ref[1:])
    with pytest.raises(SystemExit, match="worst and signs"):
        ab.hybrid_source(path, ("worst", "signs"))


def test_dev_meshes_measures_where_the_vertices_are_not_a_1_sample(data_dir):
    """``ε ≥ 1``: the share of vertices whose local spacing exceeds the local feature size,
    none on the evenly sampled torus, most on the knight sampled with 502 vertices; and the
    rates are split by it."""
    dm = _benchmark("dev_meshes")
    assert dm.undersampled_share(str(data_dir / "torus.ply")) < 0.02
    assert dm.undersampled_share(str(data_dir / "knight_sparse.ply")) > 0.8
    cat = [{"name": "a", "undersampled": 0.1}, {"name": "b", "undersampled": 0.9},
           {"name": "c", "undersampled": None}]
    rows = [{"mesh": m, "mode": "cloud", "seed": s, "status": "ok", "homeomorphic": ok,
             "converged": ok, "signals": 10, "euler": 2, "ref_euler": 2, "orientable": True,
             "ref_orientable": True}
            for m, s, ok in (("a", 0, True), ("a", 1, False), ("b", 0, False), ("c", 0, True))]
    meta = {"settings": "defaults", "max_signals": 10, "done": 4, "total": 4, "wall": 1.0}
    text = dm.table(rows, cat, ["cloud"], [0, 1], meta)
    cells = {ln.split("|")[1].strip(): [c.strip() for c in ln.split("|")[6:8]]
             for ln in text.splitlines() if ln.startswith("| ") and "mesh" not in ln}
    assert cells == {"a": ["10 %", "1/2"], "b": ["90 %", "0/1"], "c": ["–", "1/1"]}
    assert "2 of 4 runs homeomorphic (50.0 %)" in text
    assert ("at most 30 % of the vertices (1 mesh): 1 of 2 (50.0 %); "
            "on more (1 mesh): 0 of 1 (0.0 %)") in text


def test_scan_clouds_draws_by_area_and_moves_the_points_by_seeded_noise_of_their_spacing():
    """A scan-like cloud follows the surface's area, not where the vertices are (half its
    points on each half of the unevenly meshed square, whose fine half holds 97 % of the
    vertices); ``--noise`` moves each point by a Gaussian of that share of the clean cloud's
    median spacing; the same generator gives the same cloud, and no noise leaves it as
    drawn."""
    sc = _benchmark("scan_clouds")
    mesh = MeshSource(*_uneven_plane_mesh())
    P = sc.scan_points(mesh, 20_000, np.random.default_rng(0))
    x_mid = 0.5 * (mesh.points[:, 0].min() + mesh.points[:, 0].max())
    assert np.mean(mesh.points[:, 0] < x_mid) > 0.95
    assert np.mean(P[:, 0] < x_mid) == pytest.approx(0.5, abs=0.02)
    assert np.abs(P[:, 2] - mesh.points[0, 2]).max() < 1e-9  # on the triangles

    from scipy.spatial import cKDTree

    spacing = np.median(cKDTree(P).query(P, k=2)[0][:, 1])
    assert sc.noisy(P, 0.0, np.random.default_rng(1)) is P
    Q = sc.noisy(P, 0.5, np.random.default_rng(1))
    assert (Q - P).std() == pytest.approx(0.5 * spacing, rel=0.03)
    assert np.abs((Q - P)[:, 2]).std() > 0.3 * spacing  # off the surface too, not along it
    np.testing.assert_array_equal(Q, sc.noisy(P, 0.5, np.random.default_rng(1)))
    assert sc.mode_name(3, 0) == "scan ×3" and sc.mode_name(3, 0.5) == "scan ×3, noise 0.5"


@pytest.mark.slow
def test_a_noisy_scan_of_a_genus_2_surface_converges_to_its_topology(data_dir):
    """A cloud as a scanner gives it (three fresh points per vertex of eight.ply, uniform by
    area, each moved by Gaussian noise of half the points' spacing; no faces, no normals)
    converges with the defaults to the mesh's χ and orientability, every unit stable
    (``benchmarks/scan_clouds.py --noise 0.5``: 37 of 48 development meshes at seed 0, the
    clean clouds' failures and two more)."""
    sc = _benchmark("scan_clouds")
    mesh = load_input(str(data_dir / "eight.ply"))
    _, cloud = sc.scan_cloud(mesh, 0, 3, 0.5, name="eight-scan")
    r = run(cloud, SOAMParams(), seed=0, max_signals=10_000_000)
    rep = r.report()
    assert rep["converged"], rep["diagnosis"]
    assert (r.snapshot.states == UnitState.PATCH).all()
    ref = mesh.reference
    assert (ref.euler, ref.orientable) == (-2, True)
    assert (rep["euler"], rep["orientable"], rep["components"]) == \
        (ref.euler, ref.orientable, ref.n_components)
    assert rep["homeomorphic"] is True


def test_cloud_normals_finds_the_facing_samples_of_a_thin_part():
    cn = _benchmark("cloud_normals")
    # a thin plate: two faces 0.2 apart, normals facing out; a lone far point
    g = np.stack(np.meshgrid(np.arange(5.0), np.arange(5.0)), -1).reshape(-1, 2)
    top = np.c_[g, np.full(len(g), 0.1)]
    bot = np.c_[g, np.full(len(g), -0.1)]
    P = np.vstack([top, bot])
    N = np.vstack([np.tile([0, 0, 1.0], (len(g), 1)), np.tile([0, 0, -1.0], (len(g), 1))])
    assert cn.facing_neighbour(P, N).all()
    # one face alone: no sample faces the other way
    assert not cn.facing_neighbour(top, N[:len(g)]).any()


def test_param_cost_compares_the_values_on_the_same_grown_network(capsys):
    pc = _benchmark("param_cost")
    assert pc.main(["--set", "eta_stable=0,0.002", "--inputs", "sphere", "--grow", "3000",
                    "--signals", "2000", "--repeats", "1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("eta_stable: 0.0, 0.002")
    assert out[1].startswith("sphere") and "eta_stable=0.0:" in out[1]
    assert "(1.000 x)" in out[1] and "eta_stable=0.002:" in out[1]
    with pytest.raises(SystemExit):
        pc.main(["--set", "eta_stable=0.002"])  # one value: nothing to compare
    assert "at least two values" in capsys.readouterr().err


# --- recovery_wait: a threshold recovers only after a run of wins not singular ---------

def _recovery_path(p, r, wins):
    alpha = 1.0 / (p.R - p.r_min)
    for _ in range(wins):
        r += alpha * (p.R - r) / p.tau_r_dis
    return r


@pytest.mark.parametrize("wait", [0, 50])
def test_a_threshold_recovers_only_after_recovery_wait_regular_wins(wait):
    # the lone triangle of stable BOUNDARY units, just refined (r = 10) and just singular
    p = SOAMParams(hole_wins=0, inactivity_limit=0, hole_loop=0, boundary_stable=True,
                   recovery_wait=wait)
    m, pts = _triangle_model(p)
    m._st["thr"][:3] = 10.0
    m._st["sw"][:3] = 0
    m.partial_fit(np.tile(pts, (30, 1)))  # 30 wins each, none singular
    snap = m.snapshot()
    assert set(snap.states.tolist()) == {UnitState.BOUNDARY}
    if wait == 0:  # the paper: every regular win recovers (all but the first, CONNECTED
        # while each unit's link forms)
        assert snap.thresholds == pytest.approx([_recovery_path(p, 10.0, 29)] * 3)
    else:  # within the wait: not at all
        assert snap.thresholds == pytest.approx([10.0] * 3)
        m.partial_fit(np.tile(pts, (40, 1)))  # wins 31-70: recovers from win 51 on
        assert m.snapshot().thresholds == pytest.approx([_recovery_path(p, 10.0, 20)] * 3)


def test_the_default_waits_25_wins_and_the_paper_presets_recover_at_every_regular_win():
    # 25 converged the heptoroid on surface points in all of seeds 0-5 (none without it);
    # over the whole set, 6 seeds, surface +5 runs, clouds +1, vertices -2 (README)
    assert preset("default").recovery_wait == 25
    assert all(preset(n).recovery_wait == 0 for n in ("paper", "jsoam"))
    # DISK winners keep their place by default; the paper's presets move them
    assert preset("default").eta_stable_on == "disk"
    assert all(preset(n).eta_stable_on == "stable" for n in ("paper", "jsoam"))


def test_recovery_wait_converges_homer_where_recovering_at_every_win_does_not(data_dir):
    """homer's seed 0 from its vertices: with thresholds that recover at every regular win
    a few units at its fingers and ears turn singular now and then and never refine enough
    (χ = -1 after 10 M signals); with the default wait they refine until they stay regular
    (626,435 signals).  Both with the paper's η_stable rule and settled units that never
    move (η_stable = 0): with DISK winners still too (the default) the seed converges either
    way, which is not what this test is about.  And with the lift at 6, as it was measured:
    raised to homer's floor (7.7, ``lift_per_floor``) its runs take other paths.  And with
    the paper's edge rules (no quad flips, no bridge guard) and the floor of then
    (r_min_local = 2.5), as measured: with the rules the seed converges either way."""
    src = load_input(str(data_dir / "homer.ply"))
    base = preset("default").replace(eta_stable_on="stable", eta_stable=0.0,
                                     lift_per_floor=0.0, quad_flip="off", bridge_guard="off",
                                     r_min_local=2.5)
    r = run(src, base, seed=0, max_signals=3_000_000)
    rep = r.report()
    assert rep["converged"] and rep["homeomorphic"] is True, rep["diagnosis"]
    assert (r.snapshot.states == UnitState.PATCH).all()
    ref = src.reference
    assert (rep["euler"], rep["orientable"]) == (ref.euler, ref.orientable)
    r0 = run(src, base.replace(recovery_wait=0), seed=0, max_signals=3_000_000)
    assert not r0.report()["converged"]


def test_the_default_stable_rate_keeps_the_papers_ratio_to_eta_b():
    d, paper = preset("default"), preset("paper")
    assert d.eta_stable / d.eta_b == pytest.approx(paper.eta_stable / paper.eta_b)
    assert preset("jsoam").eta_stable == 0.01  # the lab code's own, unchanged


@pytest.mark.parametrize("name,sampling,seed", [("sword", "surface", 0), ("boat", "cloud", 7)])
def test_settled_units_that_drift_close_a_hole_that_frozen_ones_keep(data_dir, name, sampling,
                                                                     seed):
    """With DISK winners still (the default) and η_stable = 0, the units around a hole
    never move again once their own links are disks, and the hole stays: sword's surface
    points (seed 0) end with χ = -2 after 10 M signals, boat's cloud (seed 7) with χ = 1.
    With the default η_stable (the paper's ratio to η_b) they drift, and both converge
    homeomorphic (about 229,000 and 42,000 signals).  (Boat's cloud at seed 0 was this
    case until its normals' fits closed their gaps: now it fails either way there, and
    converges either way at seeds 1, 2, 3, 5 and 6.)  With blended normals made unit in the
    lift, as it was measured: keeping part of their length (``lift_blend``, the default
    since) the sword's seed 0 converges either way; and with the paper's edge rules, since
    with quad flips and the bridge guard (session 16) both converge either way; and
    without ``sign_repair``, as measured: with it (the default since session 21) boat's
    cloud has a normal or two turned and converges either way; and with the fitted normals
    alone (``cloud_normals = "estimate"``), as measured: refined by the cloud's crust (the
    default since session 22) boat's seed 7 converges either way too."""
    src = load_input(str(data_dir / f"{name}.ply"), sampling=sampling)
    ref = src.reference
    base = preset("default").replace(lift_blend=0.0, quad_flip="off", bridge_guard="off",
                                     sign_repair=False, cloud_normals="estimate")
    r = run(src, base, seed=seed, max_signals=1_500_000)
    rep = r.report()
    assert rep["converged"] and rep["homeomorphic"] is True, rep["diagnosis"]
    assert (rep["euler"], rep["orientable"]) == (ref.euler, ref.orientable)
    assert (r.snapshot.states == UnitState.PATCH).all()
    r0 = run(src, base.replace(eta_stable=0.0), seed=seed, max_signals=1_500_000)
    assert not r0.report()["converged"]


def test_a_network_saved_before_recovery_wait_goes_on_with_the_rules_it_ran_with():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(20000, 3))
    X /= np.linalg.norm(X, axis=1, keepdims=True)
    m = SOAM(SOAMParams(recovery_wait=50), random_state=0)
    m.partial_fit(X[:10000])
    old = m.state_dict()
    del old["arrays"]["sw"]  # as a network saved before the run counts existed
    del old["meta"]["params"]["recovery_wait"]
    del old["meta"]["params"]["eta_stable_on"]  # nor the DISK winners' rule
    m0 = SOAM(None).load_state_dict(old)
    assert m0.params_.recovery_wait == 0
    assert m0.params_.eta_stable_on == "stable"
    before = m0.n_signals_
    m0.partial_fit(X[10000:])  # and it runs on
    assert m0.n_signals_ == before + 10000
    # a current one keeps its counts and its wait
    m1 = SOAM(None).load_state_dict(m.state_dict())
    assert m1.params_.recovery_wait == 50
    assert m1.params_.eta_stable_on == "disk"
    np.testing.assert_array_equal(m1._st["sw"], m._st["sw"])


# --- the lift raised to the resolution floor (lift_per_floor) ----------------------------

def test_floor_lift_is_a_share_of_the_median_floor_for_finite_samples_only(data_dir):
    """λ_n is raised to c_λ × median(min(r_min_local × local spacing, R/2)) for mesh
    vertices and clouds, never lowered, and left alone for fresh surface points (no floor),
    without the lift, and in the paper's presets.  At the floor of sessions 12-15
    (r_min_local = 2.5), where it mattered: at the default floor (1, since session 16) the
    heptoroid's share of it is below λ_n, which stays 6."""
    from soam_core.model import floor_lift

    p = preset("default").replace(r_min_local=2.5)
    hep = load_input(str(data_dir / "heptoroid.ply"), lfs=False)
    assert floor_lift(hep, preset("default")) is None
    want = p.lift_per_floor * np.median(np.minimum(p.r_min_local * hep.local_spacing, p.R / 2))
    assert 7.0 < want < 10.0  # the heptoroid: local spacing 4.25, floor 10.6
    assert floor_lift(hep, p) == pytest.approx(want)
    # a cloud with its own normals is raised as the mesh is; one whose normals were
    # estimated is not (a larger lift would weigh their errors more)
    cloud = load_input(str(data_dir / "heptoroid.ply"), sampling="cloud", lfs=False)
    assert cloud.normals_estimated and floor_lift(cloud, p) is None
    given = PointSetSource(cloud.points, normalise=False, normals=hep.normals)
    assert given.normals_given and floor_lift(given, p) == pytest.approx(want)
    assert floor_lift(load_input(str(data_dir / "heptoroid.ply"), sampling="surface", lfs=False), p) is None
    # a sparse sample's floor is capped at R/2, and so is its lift: 0.8 × 12.5
    assert floor_lift(load_input(str(data_dir / "knight_sparse.ply"), lfs=False), p) == pytest.approx(10.0)
    # a dense one keeps λ_n: the floor's share is below it
    assert floor_lift(load_input(str(data_dir / "bunny.ply"), lfs=False), p) is None
    for q in (p.replace(lift_per_floor=0.0), p.replace(normal_lift=0.0),
              p.replace(r_min_local=0.0), preset("paper"), preset("jsoam")):
        assert floor_lift(hep, q) is None
    assert preset("paper").lift_per_floor == 0 and preset("jsoam").lift_per_floor == 0


def test_a_raised_lift_is_the_networks_own_and_survives_a_saved_state(data_dir):
    """The network is lifted with the raised λ_n (its units' normal part is λ_n long), the
    report says which, and a network restored from its state goes on with it."""
    from soam_core.runner import advance, finish_run, start_run

    src = load_input(str(data_dir / "knight_sparse.ply"))
    st = start_run(src, preset("default"), seed=0, max_signals=20_000)
    assert st.model.lift_ == pytest.approx(10.0)
    advance(st)
    m = st.model
    n = int(m._st["cnt"][K.C_HIWATER])
    alive = m._st["alive"][:n].astype(bool)
    normal_part = np.linalg.norm(m._st["pos"][:n][alive, 3:], axis=1)
    # units sit among their signals, whose normal part is 10 long: a little shorter, and
    # far longer than the 6 they would have unraised (5.2 median there)
    assert 8.0 < np.median(normal_part) and normal_part.max() <= 10.0 + 1e-9
    assert finish_run(st).report()["normal_lift_used"] == pytest.approx(10.0)
    again = SOAM(preset("default")).load_state_dict(m.state_dict())
    assert again.lift_ == pytest.approx(10.0)
    # not lifted at all: 0
    bare = run(load_input(str(data_dir / "knight_sparse.ply")),
               preset("default").replace(normal_lift=0.0), seed=0, max_signals=5_000)
    assert bare.report()["normal_lift_used"] == 0.0


def test_the_heptoroid_converges_from_its_vertices_with_the_lift_raised_to_its_floor(data_dir):
    """Its tubes (feature size 2.2) are thinner than its vertex spacing (4.25), so the floor
    (10.6) keeps edges too long to go round a tube lifted with λ_n = 6 (circumference
    2π·sqrt(2.2² + 6²) = 40, under four edges): from its vertices it kept singular units in
    every seed (χ −63 to −38).  Lifted to 0.8 × the floor it converges (seed 0: 1.2 M
    signals, 798 units).  That was the floor of sessions 12-15 (r_min_local = 2.5); at the
    default floor since (1 × the spacing, 4.25) the lift stays 6 and the heptoroid converges
    with its edges shorter instead (seed 0: 0.38 M signals, 834 units)."""
    src = load_input(str(data_dir / "heptoroid.ply"))
    r = run(src, preset("default").replace(r_min_local=2.5), seed=0, max_signals=4_000_000)
    rep = r.report()
    assert rep["normal_lift_used"] > 8.0
    assert rep["converged"] and rep["homeomorphic"] is True, rep["diagnosis"]
    assert rep["euler"] == -42 and rep["orientable"] is True
    assert (r.snapshot.states == UnitState.PATCH).all()
    r = run(src, preset("default"), seed=0, max_signals=4_000_000)
    rep = r.report()
    assert rep["normal_lift_used"] == 6.0
    assert rep["converged"] and rep["homeomorphic"] is True, rep["diagnosis"]
    assert rep["euler"] == -42 and rep["orientable"] is True


def test_the_cow_converges_on_surface_points_once_blended_normals_keep_their_length(data_dir):
    """The cow's tail, horns and ears are thin parts a few triangles across, where
    corners' normals differ by up to 180°.  A signal there carries the blend of its
    triangle's corner normals.  Made unit before the lift (``lift_blend`` = 0, as before
    session 15) the lifted surface tears where the blend nears zero and bends each such
    triangle into a sheet far larger than the area it is drawn by: the cow keeps holes and
    singular units (χ = -7 after 10 M signals, seed 0; none of seeds 0-5 converged).  With
    the blend's length kept (to the power 0.5, the default) it converges (seed 1:
    4.1 M signals, 676 units).  Both with the paper's edge rules, as measured (with quad
    flips and the bridge guard of session 16 the cow's seed 1 takes other paths)."""
    src = load_input(str(data_dir / "cow.ply"), sampling="surface")
    assert src.reference.euler == 0
    base = preset("default").replace(quad_flip="off", bridge_guard="off")
    r = run(src, base, seed=1, max_signals=5_000_000)
    rep = r.report()
    assert rep["converged"] and rep["homeomorphic"] is True, rep["diagnosis"]
    assert rep["euler"] == 0 and rep["orientable"] is True
    assert (r.snapshot.states == UnitState.PATCH).all()
    unit = run(src, base.replace(lift_blend=0.0), seed=1, max_signals=5_000_000).report()
    assert not unit["converged"] and unit["homeomorphic"] is not True


def test_the_falcon_converges_from_its_vertices_once_bridges_are_refused(data_dir):
    """The falcon's thin parts (claws, feathers) lie close beside each other, facing the
    same way: in position-and-normal space too they come within the network's spacing,
    and signals there witness edges from one part to the other.  Such an edge shares at
    most one neighbour of its ends, so no triangle holds it, and at a unit whose link is
    already a disk it only makes that unit singular.  With the paper's edge rules these
    units flicker and the falcon never converges (seeds 0-5, all modes; seed 2 from its
    vertices: χ -26 at 2 M signals); with the bridge guard and quad flips (the default)
    it converges (seed 2: 0.40 M signals, 186 units)."""
    src = load_input(str(data_dir / "falcon.ply"))
    r = run(src, preset("default"), seed=2, max_signals=2_000_000)
    rep = r.report()
    assert rep["converged"] and rep["homeomorphic"] is True, rep["diagnosis"]
    assert rep["euler"] == 2 and rep["orientable"] is True
    assert (r.snapshot.states == UnitState.PATCH).all()
    old = run(src, preset("default").replace(quad_flip="off", bridge_guard="off"), seed=2,
              max_signals=2_000_000).report()
    assert not old["converged"] and old["homeomorphic"] is not True


def _estimated(P):
    return PointSetSource(np.asarray(P, dtype=float), normalise=False, estimate_normals=True)


def test_sign_repair_turns_a_lone_flipped_normal_and_leaves_the_cloud_as_it_was():
    """``sign_repair``: a normal pointing against all its 8 nearest, which agree with one
    another, is turned round in the cloud the signals are drawn from; the cloud itself keeps
    its normals, and a cloud with none standing alone is its own repair."""
    rng = np.random.default_rng(0)
    g = np.stack(np.meshgrid(np.arange(15.0), np.arange(15.0)), -1).reshape(-1, 2)
    src = _estimated(np.c_[g, 0.05 * rng.standard_normal(len(g))])
    assert src.sign_repaired() is src and src.sign_flips == 0
    src = _estimated(np.c_[g, 0.05 * rng.standard_normal(len(g))])
    up = np.sign(src.normals[:, 2].mean())
    assert (src.normals[:, 2] * up > 0.9).all()
    lone = 7 * 15 + 7  # the middle of the grid
    src.normals[lone] *= -1.0  # as the orientation left a noisy scan's outlier
    fixed = src.sign_repaired()
    assert fixed is not src and src.sign_flips == 1
    assert (fixed.normals[:, 2] * up > 0.9).all()
    assert src.normals[lone, 2] * up < 0  # the source as it was
    assert fixed.sign_repaired() is fixed
    assert src.describe()["sign_flips"] == 1


def test_sign_repair_leaves_a_thin_plates_opposite_faces_alone():
    """Two faces 0.3 apart at spacing 1, normals pointing out: each point's 8 nearest hold
    its own face's neighbours as well as the far face's, so none stands alone."""
    g = np.stack(np.meshgrid(np.arange(12.0), np.arange(12.0)), -1).reshape(-1, 2)
    src = _estimated(np.r_[np.c_[g, np.zeros(len(g))], np.c_[g, np.full(len(g), 0.3)]])
    N = np.r_[np.tile([0, 0, -1.0], (len(g), 1)), np.tile([0, 0, 1.0], (len(g), 1))]
    src.normals = N.copy()
    assert src.sign_repaired() is src and src.sign_flips == 0


def test_sign_repair_leaves_a_normal_whose_neighbours_disagree_among_themselves():
    """On a sharp crease the neighbours' normals face two ways: one pointing against all
    eight is not a lone outlier of a surface whose samples agree, and is left as it is."""
    t = np.arange(8) * (np.pi / 4)
    ring = np.c_[np.cos(t), np.sin(t), np.zeros(8)]
    far = 10.0 + np.random.default_rng(0).random((20, 3)) * 5.0
    src = _estimated(np.r_[[[0.0, 0.0, 0.0]], ring, far])
    N = src.normals.copy()
    N[0] = (0.0, 0.0, 1.0)
    side = np.where(ring[:, 0] > -0.1, 1.0, -1.0)  # five face +x, three face -x
    fan = np.c_[side, np.zeros(8), np.full(8, -0.1)]
    N[1:9] = fan / np.linalg.norm(fan, axis=1, keepdims=True)
    src.normals = N
    assert set(src._knn[0].tolist()) == set(range(1, 9))
    assert ((N[1:9] @ N[0]) < 0).all()
    fixed = src.sign_repaired()
    assert fixed.normals[0] @ N[0] > 0


def test_sign_repair_is_on_by_default_and_reaches_the_signals_only_when_on():
    """The signals carry the repaired normals only with ``sign_repair`` (the default; the
    paper's and the lab code's presets keep it off).  With the fitted normals alone: the
    cloud's crust would turn the planted normal itself."""
    from soam_core.runner import feed, make_model

    g = np.stack(np.meshgrid(np.arange(15.0), np.arange(15.0)), -1).reshape(-1, 2)
    src = _estimated(np.c_[g, 0.05 * np.random.default_rng(1).standard_normal(len(g))])
    src.normals[7 * 15 + 7] *= -1.0
    assert SOAMParams().sign_repair is True
    assert preset("paper").sign_repair is False and preset("jsoam").sign_repair is False
    for on in (False, True):
        m = make_model(src, SOAMParams(sign_repair=on, vertex_jitter=0.0, sample_jitter=0.0,
                                       normal_scale=0.0, cloud_normals="estimate"), seed=0)
        got = {}
        orig = m.partial_fit

        def spy(X, normals=None, **kw):
            got["N"] = np.array(normals)
            return orig(X, normals=normals, **kw)

        m.partial_fit = spy
        feed(m, src, 5000, np.random.default_rng(2))
        up = np.sign(np.median(src.normals[:, 2]))
        assert ((got["N"][:, 2] * up > 0).all()) == on


@pytest.mark.slow
def test_a_noisy_scan_whose_outliers_get_flipped_signs_converges_with_sign_repair(data_dir):
    """Three points per vertex of spot, moved by noise of one spacing: about 0.1 % of the
    points, in the noise's tail, get signs against their neighbours', and the normal-aware
    competition grows units for them (χ −7 after 3 M signals, still growing); with
    ``sign_repair`` (19 turned; the default) it converges (``benchmarks/scan_clouds.py
    --noise 1``)."""
    sc = _benchmark("scan_clouds")
    mesh = load_input(str(data_dir / "spot.ply"))
    _, cloud = sc.scan_cloud(mesh, 0, 3, 1.0, name="spot-noisy")
    plain = run(cloud, SOAMParams(sign_repair=False), seed=0, max_signals=1_000_000)
    assert not plain.converged
    r = run(cloud, SOAMParams(), seed=0, max_signals=10_000_000)
    rep = r.report()
    assert rep["converged"], rep["diagnosis"]
    assert (r.snapshot.states == UnitState.PATCH).all()
    assert (rep["euler"], rep["orientable"]) == (mesh.reference.euler, mesh.reference.orientable)
    assert rep["homeomorphic"] is True
    assert 0 < cloud.describe()["sign_flips"] < 0.002 * cloud.n_points


@pytest.mark.slow
def test_diagnosis_names_a_noisy_scan_and_offers_sign_repair(data_dir):
    """A cloud whose points scatter about their surface by more than NOISY_SCATTER of their
    spacing (spot's scan moved by noise of one spacing: 0.43) is named a noisy scan, and the
    remedy offers sign_repair, unless it is on; the development meshes' clean vertices
    scatter less (knight_sparse, the most: 0.39), and their diagnosis does not say so."""
    from soam_core.runner import NOISY_SCATTER

    sc = _benchmark("scan_clouds")
    mesh = load_input(str(data_dir / "spot.ply"))
    _, cloud = sc.scan_cloud(mesh, 0, 3, 1.0, name="spot-noisy")
    assert cloud.scatter() > NOISY_SCATTER > load_input(
        str(data_dir / "knight_sparse.ply"), sampling="cloud").scatter()
    r = run(cloud, SOAMParams(sign_repair=False), seed=0, max_signals=200_000)
    assert not r.converged
    d = r.diagnosis
    assert d["noisy"]["scatter"] == pytest.approx(cloud.scatter(), abs=1e-3)
    assert "noisy scan" in d["explanation"]
    assert "--set sign_repair=true" in d["remedy"]
    on = run(cloud, SOAMParams(), seed=0, max_signals=20_000)
    assert not on.converged and "sign_repair" not in (on.diagnosis.get("remedy") or "")
    knight = run(load_input(str(data_dir / "knight_sparse.ply"), sampling="cloud"),
                 SOAMParams(), seed=0, max_signals=100_000)
    assert not knight.converged and knight.diagnosis["noisy"] is None


# --- the Delaunay crust of a bare cloud (cloud_normals = "crust") -------------

def _fibonacci_sphere(n=600, r=10.0):
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    t = np.pi * (1 + 5 ** 0.5) * k
    s = np.sqrt(1 - z * z)
    return r * np.stack([s * np.cos(t), s * np.sin(t), z], axis=1)


def _crust_topology(F):
    E = np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    edges, count = np.unique(E, axis=0, return_counts=True)
    return len(np.unique(F)) - len(edges) + len(F), count


def test_the_crust_of_a_sphere_is_a_closed_surface_facing_out():
    from soam_core.crust import delaunay_crust

    P = _fibonacci_sphere()
    F = delaunay_crust(P)
    chi, count = _crust_topology(F)
    assert chi == 2 and (count == 2).all()
    assert len(np.unique(F)) == len(P)  # every point is on it
    fn = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    assert ((fn * P[F].mean(1)).sum(1) > 0).all()  # right-hand normals point out


def test_the_crust_of_the_torus_cloud_has_its_genus(data_dir):
    from soam_core.crust import delaunay_crust

    cloud = load_input(str(data_dir / "torus.ply"), sampling="cloud")
    chi, count = _crust_topology(delaunay_crust(cloud.points))
    assert chi == 0 and (count == 2).all()


def test_crust_normals_mend_the_fit_at_a_cad_parts_creases(data_dir):
    """screwdriver's cloud (a CAD part): the fitted directions are more than 30° off the
    mesh's at 4.7 % of the points, on its creases (README, Known limitations); refined by
    the crust, at 2.2 % (0.5 % with the crust's normal everywhere, which is not kept: it
    bridges elsewhere), and the signs agree with the mesh's (which face out) where the
    fit's disagree at some."""
    cloud = load_input(str(data_dir / "screwdriver.ply"), sampling="cloud")
    mesh = load_input(str(data_dir / "screwdriver.ply"))
    ref = mesh.normals / np.linalg.norm(mesh.normals, axis=1, keepdims=True)
    off = lambda N: np.mean(np.abs((N * ref).sum(1)) < np.cos(np.radians(30)))  # noqa: E731
    c = cloud.crusted()
    assert c is not cloud and cloud.crusted() is c and c.crusted() is c
    assert off(cloud.normals) > 0.04 and off(c.normals) < 0.03
    assert np.mean((c.normals * ref).sum(1) < 0) < 0.002 < _flipped_share(cloud.normals, ref)
    info = cloud.crust_info
    assert 0.7 * cloud.n_points < info["crust_normals"] < cloud.n_points
    assert cloud.describe()["crust"] == info
    np.testing.assert_allclose(np.linalg.norm(c.normals, axis=1), 1.0, atol=1e-9)


def test_crust_refinement_keeps_the_fits_direction_where_the_crust_is_no_disk(data_dir):
    """sword's blade is thinner than its spacing: the crust cuts through it with large or
    non-manifold triangles, and there the fitted direction is kept, turned to the crust's
    side; the crust's own normal only where the crust about the point is a disk of small
    triangles."""
    from soam_core.crust import crust_normals, crust_refined, delaunay_crust

    cloud = load_input(str(data_dir / "sword.ply"), sampling="cloud")
    P, fit = cloud.points, cloud.normals
    F = delaunay_crust(P)
    N, good = crust_normals(P, F, cloud.local_spacing)
    assert 0.05 < 1 - good.mean() < 0.5
    out = crust_refined(P, fit, cloud.local_spacing)[0]
    np.testing.assert_allclose(out[good], N[good])
    keep = ~good & (np.linalg.norm(N, axis=1) > 0)
    np.testing.assert_allclose(np.abs((out[keep] * fit[keep]).sum(1)), 1.0, atol=1e-9)
    assert ((out[keep] * N[keep]).sum(1) >= 0).all()
    # none is good at a crust edge in more or fewer than two triangles, nor at a large one
    E = np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    edges, count = np.unique(E, axis=0, return_counts=True)
    assert (count != 2).any() and not good[edges[count != 2].ravel()].any()
    longest = np.max([np.linalg.norm(P[F[:, a]] - P[F[:, b]], axis=1)
                      for a, b in ((0, 1), (1, 2), (2, 0))], axis=0)
    big = longest > 1.5 * cloud.local_spacing[F].min(1)
    assert big.any() and not good[F[big].ravel()].any()
    # with a looser bound on the triangles' size more points count as on a disk
    assert crust_normals(P, F, cloud.local_spacing, small_edge=3.0)[1].sum() > good.sum()


def test_a_flat_cloud_has_no_crust_and_keeps_its_fitted_normals():
    from soam_core.crust import CrustError, delaunay_crust

    g = np.stack(np.meshgrid(np.arange(12.0), np.arange(12.0)), -1).reshape(-1, 2)
    flat = np.hstack([g, np.zeros((len(g), 1))])
    with pytest.raises(CrustError):
        delaunay_crust(flat)
    with pytest.raises(CrustError):
        delaunay_crust(flat[:4])
    src = PointSetSource(flat, estimate_normals=True)
    assert src.crusted() is src and "none" in src.crust_info
    assert src.describe()["crust"] == src.crust_info


def test_points_along_a_curve_get_no_crust_and_keep_their_fitted_normals():
    """The Delaunay tetrahedra of points along a space curve grow quadratically in number
    (400 points of a trefoil knot: about 50 per point, 3,000 of them 326, and the labels
    took minutes), where a surface's sample has 5-8 per point: such a cloud read as a
    surface is refused a crust up front and keeps its fitted normals."""
    from soam_core import crust
    from soam_core.crust import CrustError, delaunay_crust

    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    P = 30 * np.stack([np.sin(t) + 2 * np.sin(2 * t), np.cos(t) - 2 * np.cos(2 * t),
                       -np.sin(3 * t)], axis=1)
    with pytest.raises(CrustError, match="tetrahedra per point"):
        delaunay_crust(P)
    src = PointSetSource(P, estimate_normals=True)
    assert src.crusted() is src and "tetrahedra per point" in src.crust_info["none"]
    # a sphere's sample is well within the bound, and gets its crust
    sphere = _fibonacci_sphere()
    assert len(delaunay_crust(sphere)) > 0 and crust.MAX_TETS_PER_POINT == 20


def test_a_labelling_that_does_not_converge_in_its_restarts_gives_no_crust(data_dir, monkeypatch):
    """The labels' eigen-solve is bounded (MAX_RESTARTS): one that does not converge within
    it is a CrustError, so the cloud keeps its fitted normals instead of waiting."""
    from soam_core import crust

    cloud = load_input(str(data_dir / "screwdriver.ply"), sampling="cloud")
    monkeypatch.setattr(crust, "MAX_RESTARTS", 1)
    with pytest.raises(crust.CrustError, match="did not converge"):
        crust.delaunay_crust(cloud.points)
    assert cloud.crusted() is cloud and "did not converge" in cloud.crust_info["none"]
    monkeypatch.undo()
    assert len(crust.delaunay_crust(cloud.points)) > 0


def test_the_crust_is_the_same_every_time(data_dir):
    from soam_core.crust import crust_refined

    cloud = load_input(str(data_dir / "knight_sparse.ply"), sampling="cloud")
    a = crust_refined(cloud.points, cloud.normals, cloud.local_spacing)
    b = crust_refined(cloud.points, cloud.normals, cloud.local_spacing)
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]


def test_runs_draw_from_the_crusted_cloud_and_the_presets_do_not(data_dir, monkeypatch):
    from soam_core.runner import feed

    cloud = load_input(str(data_dir / "screwdriver.ply"), sampling="cloud")
    drawn = []
    orig = PointSetSource.sample_full

    def spy(self, n, rng, **kw):
        drawn.append(self)
        return orig(self, n, rng, **kw)
    monkeypatch.setattr(PointSetSource, "sample_full", spy)
    for mode in ("crust", "estimate"):
        m = SOAM(preset("default").replace(cloud_normals=mode, sign_repair=False),
                 random_state=0)
        feed(m, cloud, 500, np.random.default_rng(0))
    assert drawn == [cloud.crusted(), cloud] and drawn[0] is not cloud
    for name in ("paper", "jsoam"):
        assert PRESETS[name].cloud_normals == "none"


@pytest.mark.slow
def test_screwdrivers_cloud_converges_with_its_crust_and_not_without(data_dir):
    """screwdriver's cloud with the defaults converges, homeomorphic, once its creases'
    normals come from its crust (seeds 0-2, 0.8, 0.15 and 0.15 M signals); with the fitted
    normals alone it did in none of seeds 0-5 (seed 0: χ −3 after 10 M signals)."""
    cloud = load_input(str(data_dir / "screwdriver.ply"), sampling="cloud")
    ref = cloud.reference
    r = run(cloud, SOAMParams(), seed=0, max_signals=10_000_000)
    rep = r.report()
    assert rep["converged"], rep["diagnosis"]
    assert (r.snapshot.states == UnitState.PATCH).all()
    assert (rep["euler"], rep["orientable"], rep["components"]) == \
        (ref.euler, ref.orientable, ref.n_components)
    assert rep["homeomorphic"] is True
    fit = run(cloud, SOAMParams(cloud_normals="estimate"), seed=0, max_signals=3_000_000)
    assert not fit.converged


def test_the_command_line_says_how_many_normals_came_from_the_crust(data_dir, tmp_path, capsys):
    import re

    from soam_core.cli import main

    f = tmp_path / "screwdriver.xyz"
    np.savetxt(f, load_input(str(data_dir / "screwdriver.ply")).points)
    assert main(["run", str(f), "--max-signals", "20000"]) in (0, 1)
    out = capsys.readouterr().out
    m = re.search(r"normals: ([\d,]+) of 3,395 from the cloud's Delaunay crust", out)
    assert m and 2000 < int(m.group(1).replace(",", "")) < 3395
    main(["run", str(f), "--max-signals", "20000", "--set", "cloud_normals=estimate"])
    assert "normals:" not in capsys.readouterr().out


def test_a_noisy_scan_gets_no_crust():
    """Points moved by noise of half their spacing scatter about their fitted planes by more
    than CRUST_MAX_SCATTER of it: a crust joins them as they lie and its triangles tilt with
    the noise (spot's scan at noise 0.5: 4.5 % of its normals more than 30° off, against 0.2 %
    fitted), so the cloud keeps its fitted normals, and says why; at a quarter of the spacing
    it gets its crust."""
    from soam_core.sources import CRUST_MAX_SCATTER

    P = _fibonacci_sphere(3000)
    clean = PointSetSource(P, estimate_normals=True)
    rng = np.random.default_rng(0)
    noisy = PointSetSource(P + rng.normal(0.0, 0.5 * clean.spacing, P.shape),
                           estimate_normals=True)
    assert clean.scatter() < CRUST_MAX_SCATTER < noisy.scatter()
    assert noisy.crusted() is noisy and "too noisy" in noisy.crust_info["none"]
    assert clean.crusted() is not clean and "none" not in clean.crust_info
