"""Numbers of the spec (§4) observed in the compiled network itself."""

import numpy as np
import pytest

from soam_core import SOAM, SOAMParams, UnitState
from soam_core import _kernels as K
from soam_core.params import ParameterError, preset


def test_firing_counter_sequence_and_habituation_at_ninth_win():
    """Unit 0 wins every signal (signals sit on it): f follows spec §4.1 and the
    unit becomes HABITUATED exactly at its 9th win."""
    m = SOAM(SOAMParams(), scale_to=None, random_state=0)
    start = np.array([[0.0, 0.0, 0.0], [100.0, 0.0, 0.0]])
    m.partial_fit(start)  # the two initial units, no signal processed yet
    assert m.n_signals_ == 0 and m.n_units_ == 2
    expected = [0.6997, 0.5166, 0.4050, 0.3370, 0.2955, 0.2703, 0.2548, 0.2454, 0.2397]
    for k, f in enumerate(expected, 1):
        m.partial_fit(np.zeros((1, 3)))
        snap = m.snapshot()
        i = int(np.argmin(np.linalg.norm(snap.positions, axis=1)))
        assert snap.firing[i] == pytest.approx(f, abs=1e-4)
        state = UnitState(snap.states[i])
        assert state == (UnitState.HABITUATED if k == 9 else UnitState.ACTIVE), k


def test_counters_and_thresholds_settle_at_their_floors():
    """Run long enough, the kernel's counters reach the limits of spec §4: a
    winner's f the floor 1 − 1/α_h = 0.230769, a singular winner's r the r_min,
    a regular winner's r the R; and T_f must lie above that floor."""
    from netfix import Net, octahedron_edges, octahedron_positions

    P = np.vstack([[0.0, 0, 0], 10 * np.eye(3), [[0, -10, 0]]])
    net = Net(P, [(0, i) for i in range(1, 5)] + [(1, 2), (1, 3), (1, 4)],
              params=SOAMParams(inactivity_limit=0, T_age=10**5))
    net.set_states([UnitState.SINGULAR] + [UnitState.HABITUATED] * 4)
    net.signal([0, 0, 0], times=3000)
    assert UnitState(net.state(0)) == UnitState.SINGULAR
    assert net.firing(0) == pytest.approx(0.230769, abs=1e-6)
    assert net.thr(0) == pytest.approx(0.5, abs=1e-9)
    net = Net(octahedron_positions(), octahedron_edges(), states=UnitState.PATCH, thr=0.5,
              params=SOAMParams(inactivity_limit=0))
    net.signal(net.pos(0), times=6000)
    assert net.thr(0) == pytest.approx(25.0, abs=1e-6) and net.thr(0) <= 25.0
    assert preset("paper").alpha_r == pytest.approx(1 / 24.5)
    with pytest.raises(ParameterError, match="floor"):
        SOAMParams(T_f=0.2307)


def _sphere(rng, n):
    X = rng.normal(size=(n, 3))
    return X / np.linalg.norm(X, axis=1, keepdims=True)


def test_grid_search_matches_brute_force(rng):
    pos = rng.uniform(0, 256, size=(3000, 4))
    alive = np.ones(3000, dtype=np.bool_)
    alive[::7] = False
    for h in (2.0, 9.0, 40.0):
        head = np.full(8192, -1, np.int64)
        nxt = np.full(3000, -1, np.int64)
        prv = np.full(3000, -1, np.int64)
        bucket = np.full(3000, -1, np.int64)
        for g in (4, 2):  # all coordinates, or a grid keyed by the first two only
            K.grid_rebuild(pos, alive, 3000, h, head, nxt, prv, bucket, g)
            for x in rng.uniform(-20, 276, size=(200, 4)):
                out = [K.nearest_k(x[None, :], 0, pos, alive, 3000, int(alive.sum()), h, head,
                                   nxt, brute, 3, np.zeros((3, g), np.int64), np.zeros((1, 4)),
                                   np.zeros((3000, 4)), -1.0)
                       for brute in (0, 1)]
                assert out[0] == out[1]


def test_grid_search_matches_brute_force_with_normals_and_the_lift(rng):
    """The same with the normal test on and units in position-and-normal space
    (R^6, the grid keyed by the first three coordinates), as for a mesh."""
    n = 3000
    nrm = rng.normal(size=(n, 3))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    pos = np.hstack([rng.uniform(0, 256, (n, 3)), 6.0 * nrm])
    unrm = np.hstack([nrm, np.zeros((n, 3))])
    unrm[::11] = 0.0  # units with no normal yet compete with every signal
    alive = np.ones(n, dtype=np.bool_)
    alive[::7] = False
    head = np.full(8192, -1, np.int64)
    nxt = np.full(n, -1, np.int64)
    prv = np.full(n, -1, np.int64)
    bucket = np.full(n, -1, np.int64)
    differs = 0
    for h in (3.0, 12.0):
        K.grid_rebuild(pos, alive, n, h, head, nxt, prv, bucket, 3)
        for c in (-1.0, -0.5, 0.3):
            for _ in range(150):
                x3 = rng.uniform(-10, 266, 3)
                m = rng.normal(size=3)
                m /= np.linalg.norm(m)
                x = np.hstack([x3, 6.0 * m])[None, :]
                NX = np.hstack([m, np.zeros(3)])[None, :]
                out = [K.nearest_k(x, 0, pos, alive, n, int(alive.sum()), h, head, nxt, brute,
                                   3, np.zeros((3, 3), np.int64), NX, unrm, c)
                       for brute in (0, 1)]
                assert out[0] == out[1], (h, c)
                plain = K.nearest_k(x, 0, pos, alive, n, int(alive.sum()), h, head, nxt, 1, 3,
                                    np.zeros((3, 3), np.int64), NX, unrm, -1.0)
                differs += c > -1 and plain[:3] != out[0][:3]
    assert differs > 50  # the normal test did exclude units


def test_grid_and_brute_force_runs_are_identical_on_a_lifted_mesh(data_dir):
    from soam_core import load_input
    from soam_core.runner import feed, make_model

    src = load_input(str(data_dir / "torus.ply"))
    snaps = []
    for brute in (False, True):
        m = make_model(src, preset("default"), seed=2, brute_force=brute)
        feed(m, src, 40_000, np.random.default_rng(2))
        assert m._st["pos"].shape[1] == 6
        snaps.append(m.snapshot())
    a, b = snaps
    assert a.n_units == b.n_units > 50
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.edges, b.edges)
    np.testing.assert_array_equal(a.states, b.states)


def test_grid_and_brute_force_runs_are_identical(rng):
    X = _sphere(rng, 5000)
    snaps = []
    for brute in (False, True):
        m = SOAM(SOAMParams(), random_state=3, brute_force=brute)
        m.fit(X, max_signals=60_000)
        snaps.append(m.snapshot())
    a, b = snaps
    assert a.n_units == b.n_units and a.signals == b.signals
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.edges, b.edges)
    np.testing.assert_array_equal(a.states, b.states)


def test_same_seed_same_run_and_capacity_growth(rng):
    X = _sphere(rng, 5000)
    runs = []
    for cap in (16, 4096):  # a tiny capacity forces many re-allocations
        m = SOAM(SOAMParams(), random_state=11, capacity=cap)
        m.fit(X, max_signals=40_000)
        runs.append(m.snapshot())
    np.testing.assert_array_equal(runs[0].positions, runs[1].positions)
    np.testing.assert_array_equal(runs[0].edges, runs[1].edges)
    other = SOAM(SOAMParams(), random_state=12).fit(X, max_signals=40_000).snapshot()
    assert other.n_units != runs[0].n_units or not np.array_equal(other.positions,
                                                                  runs[0].positions)


def test_degree_growth_gives_the_same_run(rng):
    X = _sphere(rng, 5000)
    runs = []
    for k0 in (4, 24):
        m = SOAM(SOAMParams(), random_state=2)
        m._initial_degree = k0  # 4 slots fill at once: the arrays must grow mid-batch
        m.fit(X, max_signals=30_000)
        runs.append((m._st["nbr"].shape[1], m.snapshot()))
    assert runs[0][0] > 4
    np.testing.assert_array_equal(runs[0][1].positions, runs[1][1].positions)
    np.testing.assert_array_equal(runs[0][1].edges, runs[1][1].edges)


# the inactivity reaper: test_kernel_step.py (a component that never wins, which
# aging cannot remove)


def test_cached_link_types_match_a_fresh_evaluation(rng):
    """The kernel caches each unit's link type and the edge primitives forget
    it wherever an edge change can alter a link: after runs that grow, age
    and delete edges, every cached value equals a from-scratch evaluation."""
    X = _sphere(rng, 5000)
    m = SOAM(SOAMParams(), random_state=5)
    for _ in range(4):
        m.partial_fit(X[rng.integers(0, len(X), 40_000)])
        st = m._st
        hi = int(st["cnt"][K.C_HIWATER])
        fresh = K.all_link_types(st["nbr"], st["deg"], st["alive"], hi, 2, st["mark"],
                                 st["loc"], st["cnt"])
        cached = st["lt"][:hi]
        known = st["alive"][:hi] & (cached >= 0)
        assert known.sum() > 100  # the cache is in use
        np.testing.assert_array_equal(cached[known], fresh[known])
