"""Same-process A/B of what one parameter value costs per signal against another.

    python benchmarks/param_cost.py --set eta_stable=0,0.002 [--inputs sphere,tests/data/bunny.ply]
        [--grow 400000] [--signals 200000] [--repeats 5]

For each input a network is grown with the defaults (convergence held off, so it keeps
running), then copies of it are fed the same further signals with each value in turn,
alternating within every repeat.  Printed per input: the units, each value's median seconds,
and the median ratio of each value's time to the first value's: the figure to trust on a
shared, noisy machine.  Speed only: the runs diverge once a value changes what they do.
"""

from __future__ import annotations

import argparse
import copy
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from soam_core import load_input, preset  # noqa: E402
from soam_core.bench import BenchUsageError, parse_sets  # noqa: E402
from soam_core.runner import advance, feed, start_run  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--set", required=True, metavar="NAME=V1,V2,...",
                    help="one parameter and the values to compare (the first is the baseline)")
    ap.add_argument("--inputs", default=f"sphere,{ROOT / 'tests' / 'data' / 'bunny.ply'}")
    ap.add_argument("--grow", type=lambda s: int(float(s)), default=400_000)
    ap.add_argument("--signals", type=lambda s: int(float(s)), default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args(argv)
    try:
        combos = parse_sets([a.set], preset("default"))
    except BenchUsageError as e:
        ap.error(str(e))
    if len(combos) < 2:
        ap.error("--set needs at least two values to compare")
    (name, _), = combos[0]
    values = [c[0][1] for c in combos]
    print(f"{name}: {', '.join(map(str, values))}; grown {a.grow:,} signals, then "
          f"{a.signals:,} a run, {a.repeats} repeats")
    for spec in [s for s in a.inputs.split(",") if s]:
        src = load_input(spec)
        st = start_run(src, preset("default").replace(convergence_hold=10**9), seed=0,
                       max_signals=a.grow)
        advance(st)
        base = st.model
        times = {v: [] for v in values}
        for rep in range(a.repeats):
            for v in values:
                m = copy.deepcopy(base)
                m.set_params(params=m.params_.replace(**{name: v}))
                rng = np.random.default_rng(1000 + rep)  # the same signals for every value
                t0 = time.perf_counter()
                feed(m, src, a.signals, rng)
                times[v].append(time.perf_counter() - t0)
        ref = times[values[0]]
        cols = []
        for v in values:
            ratio = statistics.median(t / r for t, r in zip(times[v], ref))
            cols.append(f"{name}={v}: {statistics.median(times[v]):.3f} s ({ratio:.3f} x)")
        print(f"{Path(spec).name:<12} {base.n_units_:>6,} units  " + "  ".join(cols), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
