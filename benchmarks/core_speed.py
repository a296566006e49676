"""Core speed: signals per second at about 500, 2,000 and 10,000 units.

For each size a sphere network is grown to a steady state, then the same
further signals are fed twice from copies of that network: once with the
grid search (the default) and once with the brute-force linear scan, which
is the baseline; both runs give identical networks (tests check it).  The
figures are medians over repeats, and the ratio grid/brute is the number
to trust on a shared, noisy machine.  Also prints memory per unit, the
cost of the position-and-normal space on a mesh (same-process ratio), and the
start-up time of a second process (compiled kernels come from numba's cache).

    python benchmarks/core_speed.py [--repeats 5] [--signals 200000]
"""

from __future__ import annotations

import argparse
import copy
import statistics
import subprocess
import sys
import time

import numpy as np

from soam_core import load_input
from soam_core.params import preset
from soam_core.runner import feed, make_model

SIZES = {500: 20.0, 2000: 14.0, 10000: 4.5}  # target units -> R giving about that many


def grown(R: float, seed: int = 0):
    src = load_input("sphere")
    p = preset("default").replace(R=R, r_min=min(0.5, R / 4))
    m = make_model(src, p, seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(200):
        feed(m, src, 100_000, rng, stop_on_convergence=True)
        if m.converged_:
            break
    return src, m


def rate(model, src, signals: int, brute: bool, seed: int) -> float:
    m = copy.deepcopy(model)
    m.brute_force = brute
    X, L, S, N = src.sample_full(signals, np.random.default_rng(seed))
    t = time.perf_counter()
    m.partial_fit(X, lfs=L, spacing=S, normals=N)
    return signals / (time.perf_counter() - t)


def state_bytes(model) -> int:
    return sum(a.nbytes for a in model._st.values())


def startup_seconds() -> float:
    code = ("import time; t=time.perf_counter(); from soam_core.model import warm_up; "
            "warm_up(); print(time.perf_counter()-t)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def lift_cost(repeats: int, signals: int) -> None:
    """Signals/s of a mesh network with and without the position-and-normal
    space (normal_lift), each grown on the same mesh to about the same size."""
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "tests" / "data" / "kitten.ply"
    src = load_input(str(path), sampling="surface")
    print("mesh (kitten.ply, surface samples): normal_lift = 6 (default) against 0")
    print(f"{'R':>7} {'units 6 / 0':>15} {'lift signals/s':>15} {'no lift':>10} {'ratio':>7}")
    for R in (25.0, 8.0):
        rates = {}
        for lam in (6.0, 0.0):
            m = make_model(src, preset("default").replace(R=R, normal_lift=lam), seed=0)
            rng = np.random.default_rng(0)
            for _ in range(30):
                feed(m, src, 100_000, rng)
            rates[lam] = (m, [])
        for r in range(repeats):  # interleaved, so both see the same machine load
            for lam in (6.0, 0.0):
                rates[lam][1].append(rate(rates[lam][0], src, signals, False, r))
        ratio = statistics.median([x / y for x, y in zip(rates[6.0][1], rates[0.0][1])])
        units = f"{rates[6.0][0].n_units_:,} / {rates[0.0][0].n_units_:,}"
        print(f"{R:>7.0f} {units:>15} {statistics.median(rates[6.0][1]):>15,.0f} "
              f"{statistics.median(rates[0.0][1]):>10,.0f} {ratio:>7.2f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--signals", type=int, default=200_000)
    a = ap.parse_args(argv)
    rate_small = None
    print(f"{'units':>7} {'grid signals/s':>15} {'brute signals/s':>16} {'speed-up':>9} "
          f"{'bytes/unit':>11} {'converged':>9}")
    for target, R in SIZES.items():
        src, m = grown(R)
        rate(m, src, 5000, False, 99)  # warm
        g, b = [], []
        for r in range(a.repeats):
            g.append(rate(m, src, a.signals, False, r))
            b.append(rate(m, src, max(20_000, a.signals // (1 + m.n_units_ // 500)), True, r))
        gm, bm = statistics.median(g), statistics.median(b)
        ratio = statistics.median([x / y for x, y in zip(g, b)])
        print(f"{m.n_units_:>7} {gm:>15,.0f} {bm:>16,.0f} {ratio:>8.1f}x "
              f"{state_bytes(m) / m.n_units_:>11,.0f} {str(m.converged_):>9}")
        rate_small = rate_small or gm
    lift_cost(a.repeats, a.signals)
    print(f"second process start-up (import + cached kernels + tiny run): "
          f"{startup_seconds():.2f} s (first: {startup_seconds():.2f} s)")
    print("target: >= 500,000 signals/s at 10,000 units; start-up < 2 s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
