"""The ``noise`` parameter ([P09] §V.D): Gaussian noise on the signals.

At 0 a run is bit-identical to one that never heard of it (the generator is
not touched); above 0 it is reproducible from the seed, and it does move the
signals by about σ.
"""

import numpy as np
import pytest

from soam_core import SOAMParams, make_shape, run
from soam_core.bench import BenchUsageError, parse_sets
from soam_core.cli import main as cli_main
from soam_core.runner import feed, make_model


def _signals(params, seed=3, n=2000):
    """The signals feed() hands the model, captured at partial_fit."""
    src = make_shape("torus")
    m = make_model(src, params, seed=seed)
    got = {}
    orig = m.partial_fit

    def spy(X, **kw):
        got["X"] = np.array(X)
        return orig(X, **kw)

    m.partial_fit = spy
    rng = np.random.default_rng(seed)
    feed(m, src, n, rng)
    return got["X"], rng.random()


def test_noise_zero_draws_exactly_the_signals_of_a_run_without_it():
    src = make_shape("torus")
    X0, after0 = _signals(SOAMParams())
    # the same draws, made by hand from the source with the same generator
    rng = np.random.default_rng(3)
    Xs, _, _, _ = src.sample_full(2000, rng, jitter=1.0, weighted=True)
    np.testing.assert_array_equal(X0, Xs)
    assert after0 == rng.random()  # and the generator is left where it was


def test_noise_moves_each_signal_by_a_gaussian_of_sigma():
    X0, _ = _signals(SOAMParams())
    Xn, _ = _signals(SOAMParams(noise=2.0))
    d = Xn - X0  # the first draws are the same; noise is drawn after them
    assert d.std() == pytest.approx(2.0, rel=0.05)
    assert abs(d.mean()) < 0.1


def test_noisy_runs_are_reproducible_and_differ_from_clean_ones():
    src = make_shape("sphere")
    a = run(src, SOAMParams(noise=1.5), seed=4, max_signals=60_000)
    b = run(src, SOAMParams(noise=1.5), seed=4, max_signals=60_000)
    c = run(src, SOAMParams(), seed=4, max_signals=60_000)
    np.testing.assert_array_equal(a.snapshot.positions, b.snapshot.positions)
    np.testing.assert_array_equal(a.snapshot.edges, b.snapshot.edges)
    assert a.snapshot.positions.shape != c.snapshot.positions.shape or \
        not np.array_equal(a.snapshot.positions, c.snapshot.positions)


def test_noise_must_be_a_non_negative_number():
    with pytest.raises(ValueError, match="noise"):
        SOAMParams(noise=-1.0)
    assert [dict(c)["noise"] for c in parse_sets(["noise=0,1,2.5"], SOAMParams())] == \
        [0.0, 1.0, 2.5]
    with pytest.raises(BenchUsageError, match="noise"):
        parse_sets(["noise=x"], SOAMParams())


def test_run_noise_option_reaches_the_report(tmp_path, capsys):
    rep = tmp_path / "r.json"
    code = cli_main(["run", "sphere", "--noise", "0.75", "--max-signals", "20000",
                     "--report", str(rep)])
    assert code in (0, 1)
    import json
    assert json.loads(rep.read_text())["params"]["noise"] == 0.75
    assert cli_main(["run", "sphere", "--noise", "-2", "--max-signals", "100"]) == 2
    assert "noise" in capsys.readouterr().err
