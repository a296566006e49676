"""Options that act outside the kernel's one-signal rules, or on a whole run:
r_min_spacing, lfs_factor and lfs.py, max_units, convergence_hold, what the
runner passes to the kernel, and the built-in shapes' area-uniform sampling."""

import numpy as np
import pytest
import trimesh

from soam_core import SOAMParams, UnitState as S, load_input, preset, run
from soam_core.lfs import mesh_local_feature_size, shrinking_ball_radii, vertex_normals
from soam_core.runner import feed, make_model
from soam_core.sources import PointSetSource, make_shape

from netfix import Net


def _sphere_cloud(n, seed=0):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


# ------------------------------------------------------------------ r_min_spacing
def test_r_min_spacing_derives_r_min_from_the_sample():
    src = PointSetSource(_sphere_cloud(2000))
    assert 3 < src.spacing < 7  # working units (box side 256)
    m = make_model(src, SOAMParams(r_min_spacing=2.0))
    assert m.r_min_override == pytest.approx(2.0 * src.spacing)
    m = make_model(src, SOAMParams(r_min_spacing=3.0))
    assert m.r_min_override == 12.5  # capped at R / 2
    assert getattr(make_model(src, SOAMParams()), "r_min_override", None) is None
    # fresh samples have no spacing: nothing to derive
    sphere = make_model(load_input("sphere"), SOAMParams(r_min_spacing=2.0))
    assert getattr(sphere, "r_min_override", None) is None
    r = run(src, preset("default").replace(r_min_spacing=2.0), seed=1, max_signals=3000)
    assert r.report()["r_min_used"] == pytest.approx(2.0 * src.spacing)


def test_the_derived_r_min_is_the_kernels_floor_and_rate():
    """A singular winner's threshold decays towards the derived r_min, with
    α_r = 1/(R − r_min) of that value."""
    P = np.vstack([[0.0, 0, 0], 10 * np.eye(3), [[0, -10, 0]]])
    for r_min in (0.5, 5.0):
        net = Net(P, [(0, i) for i in range(1, 5)] + [(1, 2), (1, 3), (1, 4)],
                  params=SOAMParams(inactivity_limit=0))
        net.m.r_min_override = r_min if r_min != 0.5 else None
        net.set_states([S.SINGULAR] + [S.HABITUATED] * 4)
        net.signal([0, 0, 0])
        assert S(net.state(0)) == S.SINGULAR
        factor = 1 - (1 / (25 - r_min)) / 3.0
        assert net.thr(0) == pytest.approx(r_min + (25 - r_min) * factor, abs=1e-9)


# ------------------------------------------------------------------ lfs.py
def test_vertex_normals_of_a_sphere_point_outwards():
    m = trimesh.creation.icosphere(subdivisions=3)
    N = vertex_normals(m.vertices, m.faces)
    np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0)
    assert np.min((N * m.vertices).sum(1)) > 0.995  # radial, outwards
    # a vertex on no face has no normal
    V = np.vstack([m.vertices, [[5, 5, 5]]])
    assert np.all(vertex_normals(V, m.faces)[-1] == 0)


def test_shrinking_ball_radii_on_a_sphere():
    m = trimesh.creation.icosphere(subdivisions=4, radius=2.0)
    V = np.asarray(m.vertices)
    N = vertex_normals(V, m.faces)
    inner = shrinking_ball_radii(V, -N, r_init=10.0)
    assert np.median(inner) == pytest.approx(2.0, rel=0.05)  # the medial axis is the centre
    outer = shrinking_ball_radii(V, N)
    np.testing.assert_allclose(outer, 0.25 * 4.0, rtol=1e-6)  # no sample outside: r_init
    assert shrinking_ball_radii(V[:10], np.zeros((10, 3)), r_init=7.0).tolist() == [7.0] * 10


def test_local_feature_size_of_a_torus_is_its_tube_radius():
    m = trimesh.creation.torus(major_radius=1.0, minor_radius=0.3, major_sections=120,
                               minor_sections=48)
    lfs = mesh_local_feature_size(m.vertices, m.faces)
    assert np.median(lfs) == pytest.approx(0.3, rel=0.03)
    assert np.percentile(lfs, 5) > 0.25 and np.percentile(lfs, 95) < 0.33
    thin = trimesh.creation.torus(major_radius=1.0, minor_radius=0.1, major_sections=200,
                                  minor_sections=32)
    assert np.median(mesh_local_feature_size(thin.vertices, thin.faces)) == \
        pytest.approx(0.1, rel=0.05)


def test_lfs_factor_caps_the_thresholds_of_a_run(data_dir):
    src = load_input(str(data_dir / "torus.ply"), lfs=True)
    assert src.lfs is not None and src.lfs.shape == (src.n_points,)
    assert load_input(str(data_dir / "torus.ply"), lfs=False).lfs is None
    cap = 0.1 * src.lfs.max()
    # (r_min_local = 0: the floor from the sample's spacing would lift r above this cap)
    with_cap = run(src, preset("default").replace(lfs_factor=0.1, r_min_local=0.0), seed=1,
                   max_signals=20000)
    without = run(src, preset("default"), seed=1, max_signals=20000)
    assert np.median(with_cap.snapshot.thresholds) <= cap
    assert np.median(without.snapshot.thresholds) > 15
    assert with_cap.snapshot.n_units > 5 * without.snapshot.n_units  # the finer network


def test_the_cli_loads_the_feature_size_only_when_asked(data_dir, monkeypatch, capsys):
    from soam_core import cli

    asked = []
    real = cli.load_input

    def spy(*a, **kw):
        asked.append(kw.get("lfs"))
        return real(*a, **kw)

    monkeypatch.setattr(cli, "load_input", spy)
    path = str(data_dir / "torus.ply")
    assert cli.main(["run", path, "--max-signals", "500"]) == 1
    assert cli.main(["run", path, "--max-signals", "500", "--set", "lfs_factor=1"]) == 1
    assert asked == [False, True]


# ------------------------------------------------------------------ what feed passes on
def test_feed_passes_spacing_lfs_and_normals_to_the_model(data_dir, monkeypatch):
    src = load_input(str(data_dir / "torus.ply"), lfs=True)
    # the vertices as they are, so that each signal names its vertex
    m = make_model(src, preset("default").replace(vertex_jitter=0.0))
    got = {}
    monkeypatch.setattr(m, "partial_fit", lambda X, **kw: got.update(kw, X=X) or m)
    feed(m, src, 500, np.random.default_rng(0))
    idx = [int(np.flatnonzero((src.points == x).all(1))[0]) for x in got["X"][:50]]
    np.testing.assert_array_equal(got["spacing"][:50], src.local_spacing[idx])
    np.testing.assert_array_equal(got["lfs"][:50], src.lfs[idx])
    np.testing.assert_array_equal(got["normals"][:50], src.normals[idx])


# ------------------------------------------------------------------ max_units, convergence_hold
def test_max_units_caps_a_run():
    src = load_input("sphere")
    r = run(src, preset("default").replace(max_units=40), seed=1, max_signals=60000)
    sizes = [int(sum(c)) for _, c in r.history]
    assert max(sizes) == 40 and r.snapshot.n_units <= 40
    free = run(src, preset("default"), seed=1, max_signals=60000)
    assert free.snapshot.n_units > 80


def test_convergence_hold_keeps_a_run_going_after_it_first_converges():
    src = load_input("sphere")
    r0 = run(src, preset("default"), seed=1, max_signals=2_000_000)
    assert r0.converged and r0.snapshot.signals == r0.first_convergence
    r = run(src, preset("default").replace(convergence_hold=30000), seed=1,
            max_signals=2_000_000)
    assert r.converged
    assert r.first_convergence == r0.first_convergence  # the same run up to there
    assert r.snapshot.signals >= r.first_convergence + 30000


# ------------------------------------------------------------------ built-in shapes
def _original(src, X):
    return X / src.scale + src.offset


def test_sphere_is_sampled_uniformly_by_area():
    src = make_shape("sphere")
    X = _original(src, src.sample(200_000, np.random.default_rng(0))[0])
    np.testing.assert_allclose(np.linalg.norm(X, axis=1), 1.0, atol=1e-9)
    # Archimedes: z is uniform on [-1, 1] (uniform (u, v) would put 1/3 in |z| < 0.5)
    assert np.mean(np.abs(X[:, 2]) < 0.5) == pytest.approx(0.5, abs=0.006)
    hist = np.histogram(X[:, 2], bins=10, range=(-1, 1))[0] / len(X)
    np.testing.assert_allclose(hist, 0.1, atol=0.004)


def test_torus_is_sampled_uniformly_by_area():
    src = make_shape("torus")
    X = _original(src, src.sample(200_000, np.random.default_rng(1))[0])
    rho = np.hypot(X[:, 0], X[:, 1])
    np.testing.assert_allclose(np.hypot(rho - 1.0, X[:, 2]), 0.4, atol=1e-9)
    # the area element is ∝ (R + r cos v): the outer half holds 1/2 + r/(πR) = 0.627
    assert np.mean(rho > 1.0) == pytest.approx(0.5 + 0.4 / np.pi, abs=0.006)


def test_helix_is_sampled_uniformly_by_arc_length():
    src = make_shape("helix")
    X = _original(src, src.sample(400_000, np.random.default_rng(2))[0])
    rho = np.hypot(X[:, 0], X[:, 1])
    # speed |γ'(t)| = sqrt((1 + 0.4 cos 8t)^2 + 3.2^2): the outer half's share of the length
    t = np.linspace(0, 2 * np.pi, 400_001)
    speed = np.sqrt((1 + 0.4 * np.cos(8 * t)) ** 2 + 3.2 ** 2)
    want = speed[np.cos(8 * t) > 0].sum() / speed.sum()
    assert want > 0.51  # arc-length uniform; uniform in t would give 0.5
    assert np.mean(rho > 1.0) == pytest.approx(want, abs=0.004)


def test_shape_sampling_is_seeded():
    src = make_shape("torus")
    a, _ = src.sample(1000, np.random.default_rng(5))
    b, _ = src.sample(1000, np.random.default_rng(5))
    c, _ = src.sample(1000, np.random.default_rng(6))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_mesh_surface_samples_are_uniform_by_area():
    """Two triangles of areas 1 and 3: a quarter of the samples on the first, and
    within a triangle uniform (a quarter of them nearer than halfway to vertex 0)."""
    from soam_core.sources import MeshSource

    V = np.array([[0, 0, 0], [2, 0, 0], [0, 1, 0], [4, 0, 0], [4, 3, 0]], float)
    F = np.array([[0, 1, 2], [1, 3, 4]])
    src = MeshSource(V, F, sampling="surface")
    X, L, tri, w = src._surface(200_000, np.random.default_rng(0))
    assert np.mean(tri[:, 0] == 0) == pytest.approx(0.25, abs=0.005)
    assert np.mean(w[:, 0] > 0.5) == pytest.approx(0.25, abs=0.005)
    np.testing.assert_allclose(w.sum(1), 1.0)
    assert np.all(w >= 0)
    on_first = tri[:, 0] == 0
    P = X[on_first] / src.scale + src.offset
    assert np.all(P[:, 0] / 2 + P[:, 1] <= 1 + 1e-9) and np.all(P[:, 2] == 0)
    assert src.spacing is None and np.all(np.isinf(L))


def test_local_spacing_is_the_radius_of_the_six_nearest_samples():
    x = np.arange(40.0)
    src = PointSetSource(np.c_[x, np.zeros(40), 0.5 * np.sin(x)], normalise=False,
                         dim_hint=1)
    P = src.points
    for i in (10, 20, 30):
        d = np.sort(np.linalg.norm(P - P[i], axis=1))
        assert src.local_spacing[i] == pytest.approx(d[6])  # d[0] is the point itself
    assert src.spacing == pytest.approx(np.median(
        np.sort(np.linalg.norm(P[:, None] - P[None], axis=2), axis=1)[:, 1]))


@pytest.mark.parametrize("kw, fragment", [
    ({"r_min": 25.0}, "smaller than R"),
    ({"T_age": 2.5}, "must be an integer"),
    ({"R": 0.0}, "outside (0.0"),
    ({"eta_b": 1.5}, "outside [0.0, 1.0]"),
    ({"tau_f": 1.2, "alpha_h": 1.3}, "smaller than τ_f"),
    ({"aging_exemption": "sometimes"}, "is not one of"),
    ({"R": float("nan")}, "not finite"),
])
def test_parameter_validation(kw, fragment):
    from soam_core.params import ParameterError

    with pytest.raises(ParameterError) as e:
        SOAMParams(**kw)
    assert fragment in str(e.value)
    assert SOAMParams(r_min=24.9).r_min == 24.9 and SOAMParams(T_age=3.0).T_age == 3
    assert type(SOAMParams(T_age=3.0).T_age) is int
