"""``run_signals`` itself, one signal at a time, on hand-built networks.

Each test builds a small network inside a real SOAM (tests/core/netfix.py),
feeds it signals placed on a chosen unit so the winner and the second are
known, and checks what the kernel did against the numbers of SOAM_SPEC §3-§5:
the firing counters (§4.1), the thresholds (§4.2), the edges (steps 3-5), the
landmarks (step 9) and the winner's state (step 7), and every option that
changes one of those rules.
"""

import numpy as np
import pytest

from soam_core import SOAMParams, UnitState as S
from soam_core import _kernels as K

from netfix import Net, octahedron_edges, octahedron_positions

FLOOR = 1 - 1 / 1.3  # firing-counter floor, spec §4.1
HAB = 1 - (1 / 24.5) / 3.0  # threshold factor per singular win, spec §4.2: 0.986395
DIS = 1 - (1 / 24.5) / 9.0  # recovery factor per regular win: 0.995465
# kernel rules in isolation: the lab code's mobile stable winner (the default η_stable is 0)
P0 = SOAMParams(inactivity_limit=0, T_age=1000, eta_stable=0.01)


def _star(n=4, r=10.0):
    """Unit 0 at the origin joined to n units on a circle of radius r (z = 0)."""
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    P = np.vstack([[0.0, 0, 0], np.c_[r * np.cos(a), r * np.sin(a), np.zeros(n)]])
    return P, [(0, i) for i in range(1, n + 1)]


# ------------------------------------------------------------------ §4.1 firing counters
def test_winner_and_neighbour_counters_follow_tau_f_and_tau_fn():
    net = Net([[0, 0, 0], [30, 0, 0], [0, 40, 0]], [(0, 1), (0, 2)], params=P0)
    winner = [0.6997, 0.5166, 0.4050, 0.3370, 0.2955, 0.2703, 0.2548, 0.2454, 0.2397]
    prev = 1.0
    for k in range(1, 46):
        net.signal([0, 0, 0])
        if k <= 9:
            assert net.firing(0) == pytest.approx(winner[k - 1], abs=1e-4), k
        fn = net.firing(1)
        # factor 1 - α_h/τ_f,n = 0.90928 per hit (τ_f would give 0.60961)
        assert (fn - FLOOR) / (prev - FLOOR) == pytest.approx(0.90928, abs=1e-5), k
        assert net.firing(2) == fn
        prev = fn
        # with T_f = 0.243 a neighbour habituates after 44 hits (45 with the
        # spec's 0.242308): f = 0.242485 then
        assert (fn < net.params.T_f) == (k >= 44), k
        if k == 44:
            assert fn == pytest.approx(0.242485, abs=1e-6)


def test_edges_of_a_non_exempt_winner_age_and_the_hebbian_edge_is_reset():
    net = Net([[0, 0, 0], [30, 0, 0], [0, 40, 0]], [(0, 1), (0, 2)], params=P0)
    net.set_age(0, 1, 7)
    for k in range(1, 4):
        net.signal([0, 0, 0])
        assert net.age(0, 1) == 1  # step 3 resets {b, s} to 0, step 4 ages it
        assert net.age(0, 2) == k
        assert net.age(2, 0) == k  # both halves of the edge


# ------------------------------------------------------------------ steps 3-4: edges
@pytest.mark.parametrize("winner, exemption, bstable, dropped", [
    (S.ACTIVE, "regular", False, True),
    (S.CONNECTED, "regular", False, True),
    (S.SINGULAR, "regular", False, True),
    (S.DISK, "regular", False, False),
    (S.HALF_DISK, "regular", False, False),
    (S.BOUNDARY, "regular", False, False),
    (S.PATCH, "regular", False, False),
    (S.DISK, "none", False, True),
    (S.PATCH, "none", False, True),
    (S.DISK, "stable", False, True),
    (S.PATCH, "stable", False, False),
    (S.BOUNDARY, "stable", False, True),
    (S.BOUNDARY, "stable", True, False),
])
def test_aging_drops_old_edges_and_isolated_units_unless_exempt(winner, exemption, bstable,
                                                                dropped):
    p = SOAMParams(inactivity_limit=0, T_age=30, aging_exemption=exemption,
                   boundary_stable=bstable)
    net = Net([[0, 0, 0], [10, 0, 0], [0, 50, 0]], [(0, 2)], states=S.HABITUATED, params=p)
    net.set_states([winner, S.HABITUATED, S.HABITUATED])
    net.set_age(0, 2, 30)  # at T_age: one more aging step removes it
    net.signal([0, 0, 0])
    assert (0, 1) in net.edges()  # the competitive Hebbian edge is new
    if dropped:
        assert net.edges() == [(0, 1)]
        assert not net.alive(2) and net.m.n_units_ == 2  # left with no edge: deleted
    else:
        assert net.edges() == [(0, 1), (0, 2)] and net.age(0, 2) == 30
        assert net.alive(2) and net.m.n_units_ == 3


def test_an_edge_at_age_T_age_is_kept_and_dropped_only_above_it():
    p = SOAMParams(inactivity_limit=0, T_age=30)
    net = Net([[0, 0, 0], [10, 0, 0], [0, 50, 0]], [(0, 2)], states=S.HABITUATED, params=p)
    net.set_age(0, 2, 29)
    net.signal([0, 0, 0])
    assert net.edges() == [(0, 1), (0, 2)] and net.age(0, 2) == 30
    net.signal([0, 0, 0])
    assert net.edges() == [(0, 1)] and not net.alive(2)


def test_inactivity_reaper_removes_a_component_that_never_wins():
    """Units 2-3 form their own component and never win; aging cannot touch their
    edge (only a winner's edges age), so only the reaper can remove them."""
    P = [[0, 0, 0], [10, 0, 0], [200, 200, 200], [210, 200, 200]]
    for limit, kept in ((0, True), (1000, False)):
        net = Net(P, [(0, 1), (2, 3)], params=SOAMParams(inactivity_limit=limit))
        net.m.partial_fit(np.tile([[0.0, 0, 0], [10.0, 0, 0]], (600, 1)))  # 0 and 1 win in turn
        assert net.alive(2) == kept and net.alive(3) == kept
        assert net.alive(0) and net.alive(1)
        assert net.m.n_units_ == (4 if kept else 2)


# ------------------------------------------------------------------ step 5: insertion
def _insertion_net(params, firing0=0.235, thr0=5.0):
    # 0 at the origin, 1 its only neighbour; the signal at (-20, 0, 0) has b = 0, s = 1
    return Net([[0, 0, 0], [30, 0, 0], [0, 0, 90], [0, 0, 95]], [(0, 1), (2, 3)],
               states=[S.HABITUATED, S.HABITUATED, S.ACTIVE, S.ACTIVE],
               firing=[firing0, 1, 1, 1], thr=[thr0, 25, 25, 25], params=params)


def test_insertion_between_winner_and_signal_replaces_the_hebbian_edge():
    p = SOAMParams(inactivity_limit=0)
    net = _insertion_net(p)
    net.signal([-20, 0, 0])
    assert net.m.n_units_ == 5
    v = 4
    assert net.edges() == [(0, v), (1, v), (2, 3)]  # {b, s} removed, {b, v}, {v, s} added
    assert net.state(v) == S.ACTIVE and net.thr(v) == p.R
    fv = 1.0 + (1.3 * 0 - 1) / p.tau_fn  # v is a neighbour of b in step 6
    assert net.firing(v) == pytest.approx(fv, rel=1e-12)
    assert net.firing(1) == 1.0  # s is no longer b's neighbour this tick
    # v starts at (p_b + ξ)/2 and moves as a neighbour in step 9
    np.testing.assert_allclose(net.pos(v), [-10 - 10 * p.eta_n * fv, 0, 0], rtol=1e-12)
    fb = net.firing(0)
    np.testing.assert_allclose(net.pos(0), [-20 * p.eta_b * fb, 0, 0], rtol=1e-12)


@pytest.mark.parametrize("change, inserted", [
    ({}, True),
    ({"firing0": 0.3}, False),      # not habituated
    ({"thr0": 25.0}, False),        # the signal is within r_b
    ({"max_units": 4}, False),      # the network is full
    ({"max_units": 5}, True),
])
def test_insertion_condition(change, inserted):
    change = dict(change)
    p = SOAMParams(inactivity_limit=0, max_units=change.pop("max_units", 100000))
    net = _insertion_net(p, **change)
    net.signal([-20, 0, 0])
    assert net.m.n_units_ == (5 if inserted else 4)
    assert ((0, 1) in net.edges()) != inserted


# ------------------------------------------------------------------ §3.1 face completion
@pytest.mark.parametrize("face, states, edges, added", [
    (True, S.CONNECTED, [(0, 1), (1, 2)], (0, 2)),    # {b,t} missing, {s,t} there
    (True, S.CONNECTED, [(0, 1), (0, 2)], (1, 2)),    # {s,t} missing, {b,t} there
    (True, S.HALF_DISK, [(0, 1), (1, 2)], (0, 2)),
    (True, S.BOUNDARY, [(0, 1), (1, 2)], (0, 2)),
    (False, S.CONNECTED, [(0, 1), (1, 2)], None),
    (True, S.DISK, [(0, 1), (1, 2)], None),           # only connected / half-disk / boundary
    (True, S.CONNECTED, [(0, 1)], None),              # two edges missing: not eager
])
def test_face_completion_on_witness(face, states, edges, added):
    p = SOAMParams(inactivity_limit=0, face_completion=face)
    # b = 0, s = 1 (10 away), t = 2 (12 away), a fourth unit far off
    net = Net([[0, 0, 0], [10, 0, 0], [0, 12, 0], [0, 0, 80]], edges + [(2, 3)],
              states=states, params=p)
    net.signal([0, 0, 0])
    got = set(net.edges()) - set(edges) - {(2, 3)}
    assert got == (set() if added is None else {added})


# ------------------------------------------------------------------ step 7: the winner's state
def _oct(states, winner_state, params=P0, **kw):
    net = Net(octahedron_positions(), octahedron_edges(), params=params, **kw)
    st = np.full(6, states, dtype=np.int8)
    st[0] = winner_state
    net.set_states(st)
    return net


@pytest.mark.parametrize("winner, others, odd, expected", [
    (S.DISK, S.DISK, None, S.PATCH),
    (S.DISK, S.DISK, S.CONNECTED, S.DISK),        # a neighbour is not regular
    (S.DISK, S.DISK, S.SINGULAR, S.DISK),
    (S.DISK, S.DISK, S.HABITUATED, S.DISK),
    (S.DISK, S.DISK, S.ACTIVE, S.HABITUATED),     # a neighbour is still active
    (S.PATCH, S.PATCH, None, S.PATCH),
    (S.PATCH, S.PATCH, S.CONNECTED, S.DISK),
    (S.PATCH, S.PATCH, S.HABITUATED, S.DISK),
    (S.CONNECTED, S.CONNECTED, None, S.DISK),
    (S.SINGULAR, S.PATCH, None, S.CONNECTED),
    (S.HABITUATED, S.CONNECTED, None, S.CONNECTED),
    (S.HABITUATED, S.CONNECTED, S.ACTIVE, S.HABITUATED),
])
def test_winner_state_on_an_octahedron(winner, others, odd, expected):
    net = _oct(others, winner, firing=np.full(6, 0.235))
    if odd is not None:
        st = net.st["state"][:6].copy()
        st[1] = odd
        net.set_states(st)
    net.signal(net.pos(0))
    assert S(net.state(0)) == expected
    assert net.st["counts"][expected] == (net.st["state"][:6] == expected).sum()


def test_active_winner_habituates_at_its_ninth_win_in_the_kernel():
    net = _oct(S.HABITUATED, S.ACTIVE)
    x = net.pos(0)
    for k in range(1, 10):
        net.signal(x)
        assert S(net.state(0)) == (S.HABITUATED if k == 9 else S.ACTIVE), k


def test_link_singular_winner_stays_singular_and_half_disk_rim():
    P, E = _star(4)
    net = Net(P, E + [(1, 2), (1, 3), (1, 4)], states=S.HABITUATED, params=P0)  # K1,3 link
    net.set_states([S.CONNECTED] + [S.HABITUATED] * 4)
    net.signal([0, 0, 0])
    assert S(net.state(0)) == S.SINGULAR
    net = Net(P, E + [(1, 2), (2, 3), (3, 4)], params=P0)  # a path: half-disk
    net.set_states([S.CONNECTED] + [S.CONNECTED] * 4)
    net.signal([0, 0, 0])
    assert S(net.state(0)) == S.HALF_DISK


def test_run_signals_step_7_agrees_with_next_state_on_random_graphs():
    """Differential check of the in-place copy of ``next_state`` in ``run_signals``:
    random small graphs, random states and counters, one signal on a random unit
    (placed on it, its nearest other unit joined to it, so no edge changes and no
    insertion); the state the kernel gives the winner must be what ``next_state``
    computes from the graph and counters after the step."""
    rng = np.random.default_rng(7)
    seen = set()
    for case in range(400):
        dim = 1 if case % 4 == 0 else 2
        n = int(rng.integers(4, 11))
        P = rng.uniform(0, 60, (n, 3))
        if case % 2:  # a wheel (link a cycle) with a few edges flipped: disk-like links
            b = 0
            m = int(rng.integers(3, n))
            edges = {(0, i) for i in range(1, m + 1)} | {(i, i % m + 1) for i in range(1, m + 1)}
            edges = {(min(e), max(e)) for e in edges}
            for i in range(n):
                for j in range(i + 1, n):
                    if rng.random() < 0.06:
                        edges ^= {(i, j)}
            pr = [.03, .05, .08, .16, .22, .16, .22, .08]
        else:
            b = int(rng.integers(n))
            edges = {(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.45}
            pr = [.06, .12, .16, .14, .16, .12, .16, .08]
        d = np.linalg.norm(P - P[b], axis=1)
        d[b] = np.inf
        s = int(np.argmin(d))
        edges.add((min(b, s), max(b, s)))
        states = rng.choice(8, n, p=pr).astype(np.int8)
        firing = rng.choice([0.235, 0.24, 0.3, 0.8], n)
        net = Net(P, sorted(edges), states=states, firing=firing,
                  params=SOAMParams(inactivity_limit=0, dim=dim))
        before = net.st["state"].copy()
        net.signal(P[b])
        st = net.st
        Kd = st["nbr"].shape[1]
        want = K.next_state(b, before, st["firing"], st["nbr"], st["deg"], dim, net.params.T_f,
                            np.zeros_like(st["mark"]), np.zeros_like(st["loc"]),
                            np.zeros(K.N_CNT, np.int64), np.zeros(Kd, np.int64),
                            np.zeros(Kd, np.int64), np.full(len(before), -1, np.int8))
        assert net.state(b) == want, (case, S(before[b]), S(want), S(net.state(b)))
        np.testing.assert_array_equal(np.delete(st["state"][:n], b), np.delete(before[:n], b))
        seen.add((int(before[b]), int(want)))
    # the cases cover the transitions that depend on the neighbours
    for t in [(S.DISK, S.PATCH), (S.DISK, S.DISK), (S.PATCH, S.DISK), (S.PATCH, S.PATCH),
              (S.HALF_DISK, S.BOUNDARY), (S.HALF_DISK, S.HALF_DISK),
              (S.BOUNDARY, S.HALF_DISK), (S.DISK, S.HABITUATED), (S.HABITUATED, S.CONNECTED)]:
        assert (int(t[0]), int(t[1])) in seen, t


# ------------------------------------------------------------------ §4.2 thresholds (step 8)
def _singular_net(params, thr0=25.0):
    P, E = _star(4)
    net = Net(P, E + [(1, 2), (1, 3), (1, 4)], params=params, thr=thr0)
    net.set_states([S.SINGULAR] + [S.HABITUATED] * 4)
    return net


def test_singular_winner_threshold_habituates_towards_r_min():
    net = _singular_net(P0)
    prev = 25.0
    for k in range(1, 6):
        net.signal([0, 0, 0])
        assert S(net.state(0)) == S.SINGULAR
        # factor 1 - α_r/τ_r,hab = 0.986395 per singular win
        assert (net.thr(0) - 0.5) / (prev - 0.5) == pytest.approx(0.986395, abs=1e-6), k
        assert net.thr(0) == pytest.approx(0.5 + 24.5 * HAB ** k, abs=1e-9), k
        prev = net.thr(0)
        assert net.thr(1) == 25.0  # only the winner's


def test_regular_winner_threshold_recovers_towards_R_and_stable_neighbours_stay():
    net = _oct(S.PATCH, S.PATCH, thr=5.0)
    x = net.pos(0) + [0.5, 0, 0]
    before = [net.pos(u) for u in range(6)]
    prev = 5.0
    for k in range(1, 4):
        net.signal(x)
        assert S(net.state(0)) == S.PATCH
        # factor 1 - α_r/τ_r,dis = 0.995465 per regular win
        assert (25 - net.thr(0)) / (25 - prev) == pytest.approx(0.995465, abs=1e-6), k
        assert 25 - net.thr(0) == pytest.approx(20 * DIS ** k, abs=1e-9), k
        prev = net.thr(0)
    for u in range(1, 6):  # a stable winner's neighbours do not move (step 9)
        np.testing.assert_array_equal(net.pos(u), before[u])
    # the winner moves with η_stable · f_b
    assert net.pos(0)[0] != before[0][0]


def test_a_winner_singular_within_recovery_wait_wins_does_not_recover_yet():
    net = _oct(S.PATCH, S.PATCH, thr=5.0, params=SOAMParams(inactivity_limit=0, T_age=1000,
                                                            eta_stable=0.01, recovery_wait=3))
    net.st["sw"][0] = 0  # it was singular at its last win
    x = net.pos(0) + [0.5, 0, 0]
    for _ in range(3):  # wins 1-3 after it: regular, no recovery
        net.signal(x)
        assert S(net.state(0)) == S.PATCH and net.thr(0) == 5.0
    net.signal(x)  # the fourth: recovers as any regular win does
    assert 25 - net.thr(0) == pytest.approx(20 * DIS, abs=1e-9)


def test_the_recovery_wait_holds_only_above_hole_spacing_times_the_sample_spacing():
    """c_h = 4: a finite sample of spacing 2 cannot witness a network finer than about
    8, so a unit at r = 5 recovers at once, singular a win ago or not."""
    net = _oct(S.PATCH, S.PATCH, thr=5.0, params=SOAMParams(inactivity_limit=0, T_age=1000,
                                                            eta_stable=0.01, recovery_wait=3,
                                                            r_min_local=0.0))
    net.st["sw"][0] = 0
    net.signal(net.pos(0) + [0.5, 0, 0], spacing=2.0)
    assert 25 - net.thr(0) == pytest.approx(20 * DIS, abs=1e-9)


def test_a_non_stable_winner_moves_its_neighbours_with_eta_n():
    # the paper's rule (eta_stable_on = "stable"): a DISK winner is not stable, so it moves
    # with η_b and its neighbours with η_n
    net = _oct(S.DISK, S.DISK, thr=5.0, params=P0.replace(eta_stable_on="stable"))
    st = net.st["state"][:6].copy()
    st[1] = S.CONNECTED  # the winner stays DISK
    net.set_states(st)
    x = net.pos(0) + [0.5, 0.0, 0.0]
    before = [net.pos(u) for u in range(6)]
    net.signal(x)
    assert S(net.state(0)) == S.DISK
    p = net.params
    fb = net.firing(0)
    np.testing.assert_allclose(net.pos(0), before[0] + p.eta_b * fb * (x - before[0]))
    for u in (1, 2, 3, 4):
        np.testing.assert_allclose(net.pos(u), before[u] + p.eta_n * net.firing(u)
                                   * (x - before[u]), rtol=1e-12)
    np.testing.assert_array_equal(net.pos(5), before[5])  # not a neighbour of 0


@pytest.mark.parametrize("winner", [S.DISK, S.CONNECTED])
def test_with_eta_stable_on_disk_a_disk_winner_keeps_its_place_as_a_stable_one(winner):
    """The default: a winner whose own link is a disk (DISK: a neighbour not yet regular)
    moves with η_stable · f_b and leaves its neighbours; any other non-stable winner moves
    as in the paper."""
    assert SOAMParams().eta_stable_on == "disk"
    edges = octahedron_edges()
    if winner == S.CONNECTED:  # the winner's link no longer a cycle: one of its edges gone
        edges = [e for e in edges if set(e) != {0, 2}]
    net = Net(octahedron_positions(), edges, params=P0, thr=5.0)
    st = np.full(6, S.DISK, dtype=np.int8)
    st[1] = S.CONNECTED  # a neighbour not regular: the winner cannot be PATCH
    net.set_states(st)
    x = net.pos(0) + [0.5, 0.0, 0.0]
    before = [net.pos(u) for u in range(6)]
    net.signal(x)
    p = net.params
    fb = net.firing(0)
    if winner == S.DISK:
        assert S(net.state(0)) == S.DISK
        np.testing.assert_allclose(net.pos(0), before[0] + p.eta_stable * fb * (x - before[0]))
        for u in range(1, 6):
            np.testing.assert_array_equal(net.pos(u), before[u])
    else:
        assert S(net.state(0)) not in (S.DISK, S.PATCH)
        np.testing.assert_allclose(net.pos(0), before[0] + p.eta_b * fb * (x - before[0]))
        assert any(not np.array_equal(net.pos(u), before[u]) for u in (1, 3, 4))


def test_on_a_curve_a_disk_winner_moves_as_in_the_paper():
    """A curve has no triangles to flip; keeping DISK winners still there left two of
    three helix runs of Fig. 1 with a break, so curves keep the paper's rule."""
    P = np.array([[0.0, 0, 0], [-5, 0, 0], [5, 0, 0], [-10, 0, 0], [10, 0, 0]])
    net = Net(P, [(3, 1), (1, 0), (0, 2), (2, 4)], params=P0.replace(dim=1), thr=5.0)
    net.set_states([S.DISK, S.CONNECTED, S.DISK, S.DISK, S.DISK])
    x = net.pos(0) + [0.0, 0.5, 0.0]
    before = [net.pos(u) for u in range(5)]
    net.signal(x)
    assert S(net.state(0)) == S.DISK
    fb = net.firing(0)
    np.testing.assert_allclose(net.pos(0), before[0] + net.params.eta_b * fb * (x - before[0]))
    assert not np.array_equal(net.pos(2), before[2])  # and drags its neighbours


def _half_disk_net(params, thr0=5.0):
    P, E = _star(4)
    net = Net(P, E + [(1, 2), (2, 3), (3, 4)], params=params, thr=thr0)  # a path: half-disk
    net.set_states([S.HALF_DISK] + [S.CONNECTED] * 4)  # neighbours not regular: stays
    return net


@pytest.mark.parametrize("recovery, adapt_half, expected", [
    ("regular", False, 25 - 20 * DIS),   # [P09]: every regular winner recovers
    ("disk", False, 5.0),                     # [JS]: only disk / patch
    ("regular", True, 0.5 + 4.5 * HAB),  # adapt_half_disk: habituates instead
    ("disk", True, 0.5 + 4.5 * HAB),
])
def test_threshold_recovery_and_adapt_half_disk_on_a_half_disk_winner(recovery, adapt_half,
                                                                     expected):
    p = SOAMParams(inactivity_limit=0, threshold_recovery=recovery, adapt_half_disk=adapt_half)
    net = _half_disk_net(p)
    net.signal([0, 0, 0])
    assert S(net.state(0)) == S.HALF_DISK
    assert net.thr(0) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("recovery", ["regular", "disk"])
def test_a_patch_winner_recovers_under_either_recovery_rule(recovery):
    net = _oct(S.PATCH, S.PATCH, thr=5.0,
               params=SOAMParams(inactivity_limit=0, threshold_recovery=recovery))
    net.signal(net.pos(0))
    assert net.thr(0) == pytest.approx(25 - 20 * DIS, abs=1e-9)


@pytest.mark.parametrize("adapt, expected", [(False, 25.0), (True, 0.5 + 24.5 * HAB)])
def test_adapt_connected(adapt, expected):
    P, E = _star(4)  # no edges among the neighbours: the link is NONE
    net = Net(P, E, params=SOAMParams(inactivity_limit=0, adapt_connected=adapt))
    net.set_states([S.CONNECTED] + [S.HABITUATED] * 4)
    net.signal([0, 0, 0])
    assert S(net.state(0)) == S.CONNECTED
    assert net.thr(0) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("c_loc, spacing, expected", [
    (0.0, 10.0, 0.5 + 1.5 * HAB),  # off: the plain decay
    (0.5, 10.0, 5.0),                    # floor c_loc · spacing
    (1.0, 100.0, 12.5),                  # the floor is capped at R / 2
    (0.5, 1.0, 0.5 + 1.5 * HAB),    # a floor below the value does nothing
])
def test_r_min_local_floors_the_threshold(c_loc, spacing, expected):
    net = _singular_net(SOAMParams(inactivity_limit=0, r_min_local=c_loc), thr0=2.0)
    net.signal([0, 0, 0], spacing=spacing)
    assert net.thr(0) == pytest.approx(expected, abs=1e-9)


@pytest.mark.parametrize("c_lfs, lfs, expected", [
    (0.0, 3.0, 25 - 5 * DIS),   # off
    (2.0, 3.0, 6.0),                 # capped at c_lfs · lfs
    (2.0, 0.1, 0.5),                 # but never below r_min
    (2.0, np.inf, 25 - 5 * DIS),
])
def test_lfs_factor_caps_the_threshold(c_lfs, lfs, expected):
    net = _oct(S.PATCH, S.PATCH, thr=20.0, params=SOAMParams(inactivity_limit=0,
                                                             lfs_factor=c_lfs))
    net.signal(net.pos(0), lfs=lfs)
    assert net.thr(0) == pytest.approx(expected, abs=1e-9)


# ------------------------------------------------------------------ step 10 and stable states
def test_convergence_hold_counts_signals_with_every_unit_stable():
    for hold in (0, 5):
        net = _oct(S.PATCH, S.PATCH, params=SOAMParams(inactivity_limit=0,
                                                       convergence_hold=hold))
        x = net.pos(0)
        net.signal(x)
        assert net.m.converged_ == (hold == 0)
        assert net.m.first_convergence_ == 1
        for k in range(2, 8):
            net.signal(x)
            assert net.m.converged_ == (k - 1 >= hold), (hold, k)
        # a run that stops on convergence stops once the hold is over
        net = _oct(S.PATCH, S.PATCH, params=SOAMParams(inactivity_limit=0,
                                                       convergence_hold=hold))
        net.m.partial_fit(np.tile(x, (50, 1)), stop_on_convergence=True)
        assert net.m.n_signals_ == hold + 1


def _hex_disk(params):
    """A hexagonal fan: centre 0 PATCH (its link a 6-cycle), rim units BOUNDARY."""
    a = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    P = np.vstack([[0.0, 0, 0], np.c_[10 * np.cos(a), 10 * np.sin(a), np.zeros(6)]])
    E = [(0, i) for i in range(1, 7)] + [(i, i % 6 + 1) for i in range(1, 7)]
    net = Net(P, E, params=params)
    net.set_states([S.PATCH] + [S.BOUNDARY] * 6)
    return net


@pytest.mark.parametrize("bstable", [False, True])
def test_boundary_stable_counts_for_convergence_and_verification(bstable):
    from soam_core.runner import finish
    from soam_core.sources import PointSetSource

    p = SOAMParams(inactivity_limit=0, boundary_stable=bstable, hole_loop=0, eta_stable=0.01)
    net = _hex_disk(p)
    net.signal([0, 0, 0])
    assert S(net.state(0)) == S.PATCH
    assert net.m.converged_ == bstable
    res = finish(net.m, PointSetSource(net.st["pos"][:7], normalise=False), p)
    assert res.verified == bstable and res.converged == bstable
    assert res.topology.euler == 1 and not res.topology.closed


@pytest.mark.parametrize("bstable", [False, True])
def test_boundary_stable_winner_keeps_its_neighbours_still(bstable):
    p = SOAMParams(inactivity_limit=0, boundary_stable=bstable, hole_loop=0, eta_stable=0.01)
    net = _hex_disk(p)
    x = net.pos(1) + [0.0, 0.5, 0]  # rim unit 1 wins: link 6-0-2, a path
    before = [net.pos(u) for u in range(7)]
    net.signal(x)
    assert S(net.state(1)) == S.BOUNDARY
    moved = [not np.array_equal(net.pos(u), before[u]) for u in (0, 2, 6)]
    assert moved == [not bstable] * 3
    eta = p.eta_stable if bstable else p.eta_b
    np.testing.assert_allclose(net.pos(1), before[1] + eta * net.firing(1) * (x - before[1]))


def test_finish_re_evaluates_every_link_from_scratch():
    """Stored states all PATCH and the network converged; then one edge of the
    octahedron is removed by hand, with no signal after it: only the from-scratch
    re-check sees that four links are no longer cycles."""
    from soam_core.runner import finish
    from soam_core.sources import PointSetSource

    net = _oct(S.PATCH, S.PATCH)
    st = net.st
    net.signal(net.pos(3))
    assert net.m.converged_
    K._remove_edge(st["nbr"], st["age"], st["deg"], 1, 2, st["lt"])
    res = finish(net.m, PointSetSource(st["pos"][:6], normalise=False), P0)
    assert not res.verified and not res.converged
    lt = res.link_types
    assert list(lt == K.LINK_SPHERE) == [False, False, False, True, True, False]


def test_all_stable_stored_states_are_checked_before_the_network_counts_as_converged():
    """An edge removed at units that have not won since (here by hand; in a run, aged
    at a neighbour or flipped): when every stored state says PATCH, the kernel checks
    every link from scratch and demotes the four whose links are no longer cycles,
    as their next win would, so the run goes on instead of stopping unverified."""
    net = _oct(S.PATCH, S.PATCH)
    st = net.st
    K._remove_edge(st["nbr"], st["age"], st["deg"], 1, 2, st["lt"])
    net.signal(net.pos(3))  # 3's link is still a cycle: it stays PATCH
    assert not net.m.converged_ and net.m.first_convergence_ == -1
    assert [S(net.state(u)) for u in range(6)] == [S.CONNECTED] * 3 + [S.PATCH] * 2 \
        + [S.CONNECTED]
    assert net.st["counts"][S.CONNECTED] == 4 and net.st["counts"][S.PATCH] == 2
    K._add_edge(st["nbr"], st["age"], st["deg"], 1, 2, st["lt"])  # mended: converges
    net.set_states(S.PATCH)
    net.signal(net.pos(3))
    assert net.m.converged_


# ------------------------------------------------------------------ edges a disk cannot hold
def _quad(half_bs, params, extra=True):
    """p = 2 and q = 3 at (±10, 0, 0) joined by the diagonal p-q; b = 0 and s = 1 at
    (0, ±half_bs, -3), each joined to p and q.  p and q have three more neighbours
    each, far off, so that dropping p-q leaves them with four."""
    P = [[0, half_bs, -3], [0, -half_bs, -3], [10, 0, 0], [-10, 0, 0]]
    E = [(2, 3), (0, 2), (0, 3), (1, 2), (1, 3)]
    if extra:
        for sign, u in ((1, 2), (-1, 3)):
            for k in range(3):
                P.append([sign * 40, 15 * (k - 1), 0])
                E.append((u, len(P) - 1))
    net = Net(P, E, params=params)
    net.set_states(S.CONNECTED)
    return net


@pytest.mark.parametrize("half_bs, flip, kept", [
    (9.0, "delaunay", (0, 1)),    # angles at p and q 2 x 81.5 deg: b-s is Delaunay
    (11.0, "delaunay", (2, 3)),   # 2 x 93.0 deg: p-q is, and b-s is not added
    (9.0, "off", None),           # the paper: both diagonals (a K4)
    (11.0, "off", None),
])
def test_a_quad_keeps_its_delaunay_diagonal(half_bs, flip, kept):
    net = _quad(half_bs, P0.replace(quad_flip=flip, bridge_guard="off"))
    x = [0, 0.01, -40]  # nearest b, then s (then p and q)
    net.signal(x)
    e = set(net.edges())
    assert {(0, 2), (0, 3), (1, 2), (1, 3)} <= e
    if kept is None:
        assert (0, 1) in e and (2, 3) in e
    else:
        assert kept in e and ({(0, 1), (2, 3)} - {kept}).isdisjoint(e)


def test_a_quad_flip_drops_a_witnessed_diagonal_that_is_not_delaunay():
    """Both diagonals already there (a K4) and b not stable: its witness of b-s
    settles the quad for p-q when p-q is the Delaunay one."""
    net = _quad(11.0, P0.replace(bridge_guard="off"))
    st = net.st
    K._add_edge(st["nbr"], st["age"], st["deg"], 0, 1, st["lt"])
    for u in (0, 1):  # b and s need a fifth neighbour to lose one
        for k in range(2):
            net.add_unit([15.0 * (k - 0.5), 60 * (1 - 2 * u), -3], edges_to=(u,))
    net.signal([0, 0.01, -40])
    e = set(net.edges())
    assert (2, 3) in e and (0, 1) not in e


def test_a_quad_flip_never_leaves_a_unit_with_three_neighbours():
    net = _quad(9.0, P0.replace(bridge_guard="off"), extra=False)  # p and q: 3 each
    net.signal([0, 0.01, -40])
    e = set(net.edges())
    assert (2, 3) in e and (0, 1) not in e  # neither diagonal given up


def _two_sheets(state_top):
    """Two hexagonal fans 3 apart: centre 0 over ring 1-6 (z = 0) and centre 7 over
    ring 8-13 (z = 3).  The centres are PATCH (their links 6-cycles); the top one is
    ``state_top``."""
    a = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    ring = np.c_[10 * np.cos(a), 10 * np.sin(a), np.zeros(6)]
    P = np.vstack([[0.0, 0, 0], ring, [0.0, 0, 3], ring + [0, 0, 3]])
    E = []
    for c in (0, 7):
        E += [(c, c + i) for i in range(1, 7)] + [(c + i, c + i % 6 + 1) for i in range(1, 7)]
    return P, E


@pytest.mark.parametrize("guard, top, added", [
    ("off", S.PATCH, True),
    ("one", S.PATCH, False),
    ("both", S.PATCH, False),
    ("one", S.SINGULAR, False),   # one end's link is a disk, the other is not new
    ("both", S.SINGULAR, True),
    ("one", S.HABITUATED, True),  # a new unit still finds its place
])
def test_a_bridge_between_two_sheets_is_not_added_at_a_disk(guard, top, added):
    P, E = _two_sheets(top)
    net = Net(P, E, params=P0.replace(bridge_guard=guard))
    st = np.full(14, S.BOUNDARY, dtype=np.int8)
    st[0] = S.PATCH
    st[7] = top
    net.set_states(st)
    net.signal([0, 0, 1.4])  # nearest 0 (1.4), then 7 (1.6): no neighbour in common
    assert ((0, 7) in net.edges()) == added
    assert st[0] == S.PATCH and net.state(7) == top  # the guard itself changes no state


def test_the_edge_rules_are_the_defaults_and_not_the_papers_and_old_networks_keep_theirs():
    from soam_core import SOAM
    from soam_core.params import preset

    assert (preset("default").quad_flip, preset("default").bridge_guard) == ("delaunay", "one")
    for name in ("paper", "jsoam"):
        assert (preset(name).quad_flip, preset(name).bridge_guard) == ("off", "off")
    rng = np.random.default_rng(0)
    X = rng.normal(size=(3000, 3))
    m = SOAM(preset("default"), random_state=0)
    m.partial_fit(50 * X / np.linalg.norm(X, axis=1, keepdims=True))
    state = m.state_dict()
    old = dict(state, meta=dict(state["meta"], params={
        k: v for k, v in state["meta"]["params"].items()
        if k not in ("quad_flip", "bridge_guard")}))
    p = SOAM().load_state_dict(old).params_
    assert (p.quad_flip, p.bridge_guard) == ("off", "off")  # saved before them: as it ran
    p = SOAM().load_state_dict(state).params_
    assert (p.quad_flip, p.bridge_guard) == ("delaunay", "one")


# ------------------------------------------------------------------ normal-aware competition
@pytest.mark.parametrize("c_n, winner", [(-1.0, 0), (-0.5, 1), (0.9, 1)])
def test_normal_min_cos_keeps_opposite_facing_units_out(c_n, winner):
    p = SOAMParams(inactivity_limit=0, normal_min_cos=c_n)
    net = Net([[0, 0, 0], [3, 0, 0], [6, 0, 0], [0, 0, 60]], [(0, 3), (1, 2)], params=p)
    st = net.st
    u1 = np.array([0, 0.3, np.sqrt(1 - 0.09)])  # cos 0.954 with the signal's normal
    st["unrm"][:4] = [[0, 0, -1], u1, [0, 0, 1], [0, 0, 1]]  # 0 faces the other way
    n = np.array([0.0, 0, 1])
    net.signal([0.5, 0, 0], normals=n)
    assert st["last_win"][winner] == 1 and st["last_win"][1 - winner] == 0
    if c_n > -1:  # the winner's normal follows its signals' (running mean, 0.2)
        np.testing.assert_allclose(st["unrm"][winner], u1 + 0.2 * (n - u1))
    else:
        np.testing.assert_allclose(st["unrm"][0], [0, 0, -1])  # off: not tracked
