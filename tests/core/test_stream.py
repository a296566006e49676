"""soam_core.stream.run_stream: a plain generator, no Qt."""

import time

import numpy as np
import pytest

import soam_core as sc
from soam_core.runner import make_model
from soam_core.snapshot import Snapshot
from soam_core.stream import run_stream


@pytest.fixture(scope="module")
def torus():
    return sc.load_input("torus")


def _params(src):
    return sc.preset("default").replace(dim=src.dim_hint)


def test_yields_immutable_snapshots_every_batch(torus):
    m = make_model(torus, _params(torus), seed=0)
    gen = run_stream(m, torus, seed=0, batch=500, min_interval_s=0, max_signals=5000)
    snaps = list(gen)
    assert all(isinstance(s, Snapshot) for s in snaps)
    sig = [s.signals for s in snaps]
    # the first two signals of a fresh network seed its two units, not counted as ticks
    assert sig == [498 + 500 * k for k in range(10)] + [5000]
    with pytest.raises(ValueError):
        snaps[-1].positions[0, 0] = 1.0  # read-only


def test_budget_is_total_signals(torus):
    m = make_model(torus, _params(torus), seed=0)
    snaps = list(run_stream(m, torus, seed=0, batch=300, min_interval_s=0, max_signals=1000))
    assert snaps[-1].signals == 1000
    # a second stream on the same model continues it and stops at once
    more = list(run_stream(m, torus, seed=1, batch=300, min_interval_s=0, max_signals=1000))
    assert len(more) == 1 and more[0].signals == 1000


def test_same_seed_same_run(torus):
    def last(seed):
        m = make_model(torus, _params(torus), seed=0)
        return list(run_stream(m, torus, seed=seed, batch=1000, min_interval_s=0,
                               max_signals=4000))[-1]
    a, b = last(3), last(3)
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.edges, b.edges)


def test_send_applies_params_from_next_batch(torus):
    p = _params(torus)
    m = make_model(torus, p, seed=0)
    gen = run_stream(m, torus, seed=0, batch=400, min_interval_s=0, max_signals=10_000)
    s1 = next(gen)
    assert s1.params == p
    new_R = p.R * 0.8
    s2 = gen.send(p.replace(R=new_R))
    assert s2.params.R == pytest.approx(new_R)
    assert s2.signals == s1.signals + 400
    s3 = next(gen)  # None sent: params stay
    assert s3.params.R == pytest.approx(new_R)
    gen.close()


def test_send_rejects_wrong_type(torus):
    m = make_model(torus, _params(torus), seed=0)
    gen = run_stream(m, torus, seed=0, batch=100, min_interval_s=0)
    next(gen)
    with pytest.raises(TypeError):
        gen.send({"R": 3})


def test_stops_after_convergence(torus):
    m = make_model(torus, _params(torus), seed=0)
    snaps = list(run_stream(m, torus, seed=0, batch=5000, min_interval_s=0.05,
                            max_signals=3_000_000))
    assert snaps[-1].converged
    assert not any(s.converged for s in snaps[:-1])
    topo = sc.analyse(snaps[-1].n_units, snaps[-1].edges, snaps[-1].triangles, 2)
    assert topo.euler == 0


def test_time_budget_coalesces(torus):
    """With a time budget, far fewer snapshots than batches are taken."""
    m = make_model(torus, _params(torus), seed=0)
    gen = run_stream(m, torus, seed=0, batch=200, min_interval_s=0.2, max_signals=None,
                     stop_on_convergence=False)
    t0 = time.perf_counter()
    s1 = next(gen)
    s2 = next(gen)
    dt = time.perf_counter() - t0
    gen.close()
    assert dt >= 0.35
    assert s2.signals - s1.signals > 200  # several batches between two yields


def test_bad_arguments(torus):
    m = make_model(torus, _params(torus), seed=0)
    with pytest.raises(ValueError):
        next(run_stream(m, torus, batch=0))
    with pytest.raises(ValueError):
        next(run_stream(m, torus, min_interval_s=-1))


def test_ready_gives_back_pressure(torus):
    """No snapshot is taken while the consumer is not ready (batches keep running)."""
    m = make_model(torus, _params(torus), seed=0)
    state = {"ready": False, "calls": 0}

    def ready():
        state["calls"] += 1
        if state["calls"] >= 5:
            state["ready"] = True
        return state["ready"]

    gen = run_stream(m, torus, seed=0, batch=100, min_interval_s=0, ready=ready,
                     stop_on_convergence=False)
    s = next(gen)
    gen.close()
    assert state["calls"] == 5
    assert s.signals == 5 * 100 - 2  # five batches ran before the first snapshot
