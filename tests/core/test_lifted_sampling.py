"""The signals follow the surface the units compete on (issue 10).

With the lift on (``normal_lift``), units compete in position-and-normal space, on
the lifted surface ``(x, λ n)``.  A crease one triangle wide, or a thin part, is a
large area of that surface and a small one of the mesh, so the draws are weighted
by lifted area.  The normals the signals carry are first averaged at
``normal_scale``, so that normals turning back and forth within a few samples do
not lift into roughness the network would have to resolve."""

import numpy as np
import pytest
from soam_core import SOAM
from soam_core.lfs import smooth_normals
from soam_core.params import PRESETS, preset
from soam_core.runner import feed
from soam_core.sources import MeshSource, PointSetSource

from netfix import octahedron_faces, octahedron_positions


def _angle(a, b):
    return np.degrees(np.arccos(np.clip((a * b).sum(1), -1.0, 1.0)))


def _grid(n, z=0.0, h=2.5):
    u = np.arange(n) * h
    x, y = np.meshgrid(u, u, indexing="ij")
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, z)])


def _noisy_plane(n, h, seed):
    """An n x n grid of spacing h in z = 0 whose normals are off by ~20° at random:
    the points, the normals, the true normal and the points at least 6 from the edge."""
    rng = np.random.default_rng(seed)
    P = _grid(n, h=h)
    N = np.column_stack([rng.normal(0, 0.3, (len(P), 2)), np.ones(len(P))])
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    up = np.tile([0.0, 0.0, 1.0], (len(P), 1))
    inner = (P[:, :2].min(1) > 6) & (P[:, :2].max(1) < (n - 1) * h - 6)
    return P, N, up, inner


# ------------------------------------------------------------------ smoothing
def test_smoothing_takes_out_normal_noise():
    """A plane whose normals are off by ~20° at random: averaged at scale 3 (spacing
    1) they are off by a few degrees, and scale 0 leaves them as they are."""
    P, N, up, inner = _noisy_plane(40, 1.0, 0)
    before = np.median(_angle(N, up)[inner])
    S = smooth_normals(P, N, np.ones(len(P)), 3.0)
    after = np.median(_angle(S, up)[inner])
    assert before > 12 and after < before / 3, (before, after)
    np.testing.assert_allclose(np.linalg.norm(S, axis=1), 1.0)
    assert np.array_equal(smooth_normals(P, N, np.ones(len(P)), 0.0), N)


def test_smoothing_a_dense_sample_averages_over_every_kth_point():
    """At spacing 0.5 about 450 points fall within 2 x the scale of each: with the
    default cap of 128, every 3rd point stands for 3, and the noise goes as with
    all of them (to within a degree)."""
    P, N, up, inner = _noisy_plane(100, 0.5, 1)
    full = smooth_normals(P, N, np.ones(len(P)), 3.0, max_neighbours=10**6)
    capped = smooth_normals(P, N, np.ones(len(P)), 3.0)
    assert not np.allclose(capped, full)  # the cap was applied
    err_full = np.median(_angle(full, up)[inner])
    err_capped = np.median(_angle(capped, up)[inner])
    assert err_capped < np.median(_angle(N, up)[inner]) / 5 and err_capped < err_full + 1.0


def test_smoothing_keeps_the_two_sides_of_a_thin_part_apart():
    """Two sheets 1 apart facing away from each other (a thin plate, thinner than the
    scale): each side averages only with its own, so the normals stay exact; and a
    point with nothing to average with keeps its normal."""
    P = np.vstack([_grid(20, 0.0), _grid(20, 1.0), [[500.0, 500.0, 500.0]]])
    N = np.vstack([np.tile([0, 0, -1.0], (400, 1)), np.tile([0, 0, 1.0], (400, 1)),
                   [[1.0, 0.0, 0.0]]])
    w = np.ones(len(P))
    w[-1] = 0.0
    S = smooth_normals(P, N, w, 3.0, chunk=97)  # chunks that split the sheets
    np.testing.assert_allclose(S, N, atol=1e-12)


# ------------------------------------------------------------------ lifted areas
def _folded_sheet(n=64):
    """A strip bent by 90° along the line u = 1: the flat half z = 0 (u < 1) and the
    upright half x = 1 (u > 1), 2n x n squares of side 1/n, each cut in two."""
    us = np.linspace(0.0, 2.0, 2 * n + 1)
    vs = np.linspace(0.0, 1.0, n + 1)
    V = np.array([(min(u, 1.0), v, max(u - 1.0, 0.0)) for u in us for v in vs])
    F = []
    for i in range(2 * n):
        for j in range(n):
            a = i * (n + 1) + j
            b = a + n + 1
            F += [(a, b, a + 1), (a + 1, b, b + 1)]
    return V, np.array(F), us


def test_lifted_triangle_areas_are_larger_only_where_the_normal_turns():
    V, F, us = _folded_sheet()
    src = MeshSource(V, F, name="fold")
    flat = src.triangle_areas(0.0)
    lifted = src.triangle_areas(6.0)
    u = np.array([p[0] + p[2] for p in V])  # the strip's own coordinate
    crease = (np.abs(u[F] - 1.0) < 1e-9).any(1)
    assert crease.sum() == 4 * 64  # one row of squares on each side
    np.testing.assert_allclose(lifted[~crease], flat[~crease], rtol=1e-9)
    # a square's side is 4 working units; across it the normal turns by 45°, which
    # the lift makes 6 x 0.77 = 4.6 long: the lifted triangles are ~1.5 x larger
    assert (lifted[crease] > 1.15 * flat[crease]).all()
    assert np.median(lifted[crease] / flat[crease]) > 1.4
    assert src.triangle_areas().tolist() == flat.tolist()  # no lift given yet


@pytest.mark.parametrize("sampling", ["surface", "vertices"])
def test_signals_follow_the_lifted_area(sampling):
    """Fresh surface points, and vertices drawn by area in their dual cells, fall
    near the crease in proportion to the lifted area there; without the lift, in
    proportion to the flat area (2 of the strip's 128 rows of squares)."""
    V, F, us = _folded_sheet()
    src = MeshSource(V, F, name="fold", sampling=sampling)
    h = src.scale / 64  # one square's side, working units
    x1 = (1.0 - src.offset[0]) * src.scale  # the crease line x = 1, z = 0
    z0 = -src.offset[2] * src.scale
    lifted_share = {}
    for lift in (0.0, 6.0):
        X, _, _, _ = src.sample_full(100_000, np.random.default_rng(4), weighted=True,
                                     vertex_jitter=0.5, lift=lift)
        near = (X[:, 0] > x1 - h - 1e-6) & (X[:, 2] < z0 + h + 1e-6)
        a = src.triangle_areas(lift)
        u = V[:, 0] + V[:, 2]
        crease = (np.abs(u[F] - 1.0) < 1e-9).any(1)
        expect = a[crease].sum() / a.sum()
        if sampling == "vertices":  # the crease vertices' cells reach half a square
            expect = None
        lifted_share[lift] = near.mean()
        if expect is not None:
            assert near.mean() == pytest.approx(expect, abs=0.01), (lift, near.mean(), expect)
    assert lifted_share[0.0] == pytest.approx(2 / 128, abs=0.003)
    assert lifted_share[6.0] > 1.3 * lifted_share[0.0]


def test_cloud_weights_follow_the_lifted_area_of_a_sphere():
    """On a sphere of radius ρ the normal turns by 1/ρ per unit length, so the lifted
    area element is 1 + λ²/ρ² times the flat one: 4.6 on a small sphere (ρ ≈ 3.2
    working units, λ = 6), ~1 on a large one (ρ ≈ 63)."""
    def fib(n, r, c):
        k = np.arange(n) + 0.5
        z = 1 - 2 * k / n
        t = np.pi * (1 + 5 ** 0.5) * k
        s = np.sqrt(1 - z * z)
        return np.column_stack([s * np.cos(t), s * np.sin(t), z]) * r + c

    P = np.vstack([fib(2000, 1.0, [0, 0, 0]), fib(400, 0.05, [3.0, 0, 0])])
    cloud = PointSetSource(P, name="two spheres", estimate_normals=True)
    ratio = cloud.point_areas(6.0) / cloud.point_areas(0.0)
    rho = 0.05 * cloud.scale
    assert np.median(ratio[2000:]) == pytest.approx(1 + 36 / rho ** 2, rel=0.1)
    assert np.median(ratio[:2000]) == pytest.approx(1.0, abs=0.02)


# ------------------------------------------------------------------ the source's view
def test_normal_scale_smooths_and_gives_back_the_normals_as_given():
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=3)
    rng = np.random.default_rng(5)
    V = np.asarray(m.vertices) + rng.normal(0, 0.01, m.vertices.shape)  # a rough sphere
    src = MeshSource(V, np.asarray(m.faces), name="rough")
    given = src.normals.copy()
    a = src.sample_full(3000, np.random.default_rng(1), weighted=True, normal_scale=15.0)
    assert np.median(_angle(src.normals, given)) > 1.0
    radial = src.points - src.points.mean(0)
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert np.median(_angle(src.normals, radial)) < np.median(_angle(given, radial))
    src.sample_full(10, np.random.default_rng(1), weighted=True, normal_scale=0.0)
    assert np.array_equal(src.normals, given)
    b = src.sample_full(3000, np.random.default_rng(1), weighted=True, normal_scale=15.0)
    for x, y in zip(a, b):  # the smoothed normals are cached, the same draws again
        assert np.array_equal(x, y)


def test_feed_passes_the_lift_and_the_scale_and_the_presets_keep_neither():
    asked = {}

    class Spy(MeshSource):
        def sample_full(self, n, rng, **kw):
            asked[name] = (kw["lift"], kw["normal_scale"])
            return super().sample_full(n, rng, **kw)

    import trimesh

    m = trimesh.creation.icosphere(subdivisions=2)
    spy = Spy(np.asarray(m.vertices), np.asarray(m.faces), name="spy")
    for name in ("default", "paper", "jsoam"):
        feed(SOAM(preset(name), random_state=0), spy, 200, np.random.default_rng(0))
    assert asked == {"default": (6.0, 3.0), "paper": (0.0, 0.0), "jsoam": (0.0, 0.0)}
    assert PRESETS["paper"].normal_scale == 0.0 == PRESETS["jsoam"].normal_scale


@pytest.mark.parametrize("power", [1.0, 0.5, 0.0])
def test_a_triangles_signals_lift_onto_its_lifted_corners_flat_triangle_or_near_it(power):
    """On an octahedron the corners' normals are 90° apart, so a face's blended normal
    is as short as 1/√3 at its centre.  Lifted at its length (``lift_blend`` = 1) every
    signal lies on the flat triangle of its face's lifted corners (x_i, λ n_i), the
    surface whose areas weigh the draws; at the default 0.5 and made unit (0), signals
    bulge off it, at a face's centre by λ (3^-1/4 - 1/√3) = 1.1 and λ (1 - 1/√3) = 2.5
    working units."""
    V, F = octahedron_positions(r=1.0), octahedron_faces()
    src = MeshSource(V, F, name="octahedron", sampling="surface")
    assert np.allclose(np.abs(src.normals).max(1), 1.0)  # the corners' normals: the axes
    lam = 6.0
    X, _, _, N = src.sample_full(4000, np.random.default_rng(1), weighted=True, lift=lam)
    m = SOAM(preset("default").replace(normal_lift=lam, lift_blend=power))
    Y, NX = m._lift(X, N)
    np.testing.assert_allclose(Y[:, :3], X)
    np.testing.assert_allclose(np.linalg.norm(NX[:, :3], axis=1), 1.0)  # the test's normal
    # each signal's face and barycentric weights, from its position alone
    P = src.points
    off = np.full(len(X), np.nan)
    for f in F:
        A = np.vstack([P[f].T, np.ones(3)])  # x = w0 p0 + w1 p1 + w2 p2, w0 + w1 + w2 = 1
        w = np.linalg.lstsq(A, np.vstack([X.T, np.ones(len(X))]), rcond=None)[0].T
        on = (w > -1e-9).all(1) & (np.abs(w @ P[f] - X).max(1) < 1e-6)
        blend = w[on] @ src.normals[f]
        flat = lam * blend  # the flat lifted triangle at that point
        off[on] = np.linalg.norm(Y[on, 3:] - flat, axis=1)
        # the lifted normal part is the blend's direction, at its length to the power
        ln = np.linalg.norm(blend, axis=1)
        np.testing.assert_allclose(np.linalg.norm(Y[on, 3:], axis=1), lam * ln ** power)
    assert not np.isnan(off).any()
    if power == 1.0:
        assert off.max() < 1e-9
    else:
        centre = lam * ((3 ** -0.5) ** power - 3 ** -0.5)
        assert np.median(off) > 0.4 * centre and off.max() == pytest.approx(centre, abs=0.15)


def test_the_lift_keeps_unit_normals_and_only_shortens_blends():
    m = SOAM(preset("default"))
    assert m.params_.lift_blend == 0.5 and m.params_.normal_lift == 6.0
    N = np.array([[0.0, 0.0, 1.0], [0.64, 0.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 0.0]])
    Y, NX = m._lift(np.zeros((4, 3)), N)
    np.testing.assert_allclose(Y[:, 3:], [[0, 0, 6.0], [4.8, 0, 0], [0, 6.0, 0], [0, 0, 0]])
    np.testing.assert_allclose(NX[:, :3], [[0, 0, 1], [1, 0, 0], [0, 1, 0], [0, 0, 0]])
    for g, short in ((1.0, 0.64 * 6), (0.0, 6.0)):
        u = SOAM(preset("default").replace(lift_blend=g))._lift(np.zeros((4, 3)), N)[0]
        np.testing.assert_allclose(u[:, 3:], [[0, 0, 6.0], [short, 0, 0], [0, 6.0, 0], [0, 0, 0]])


def test_a_network_saved_before_lift_blend_goes_on_lifting_unit_blends():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(5000, 3))
    X /= np.linalg.norm(X, axis=1, keepdims=True)
    m = SOAM(preset("default"), random_state=0)
    m.partial_fit(X * 50, normals=X)
    state = m.state_dict()
    assert state["meta"]["params"]["lift_blend"] == 0.5
    old = dict(state, meta=dict(state["meta"], params={
        k: v for k, v in state["meta"]["params"].items() if k != "lift_blend"}))
    restored = SOAM().load_state_dict(old)
    assert restored.params_.lift_blend == 0.0
    assert SOAM().load_state_dict(state).params_.lift_blend == 0.5
