"""Same-process A/B of the per-signal kernel against another checkout's.

    python benchmarks/kernel_ab.py --baseline ../base [--repeats 7] [--signals 200000]

A sphere network is grown to about 500 and 2,000 units with this checkout's code.  Then the
same signals are fed, alternately, to copies of it through this checkout's ``run_signals``
and through the baseline checkout's (imported from ``BASELINE/soam_core/_kernels.py`` under
another name, so both are compiled in this process).  Arrays the baseline does not know are
left out of its call.  The figure to trust on a shared machine is the median ratio
new/baseline of signals per second.
"""

from __future__ import annotations

import argparse
import copy
import importlib.util
import inspect
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from soam_core import _kernels as K  # noqa: E402
from soam_core import load_input  # noqa: E402
from soam_core.params import preset  # noqa: E402
from soam_core.runner import feed, make_model  # noqa: E402

SIZES = {500: 20.0, 2000: 14.0}


def load_baseline(path: Path):
    spec = importlib.util.spec_from_file_location("baseline_kernels",
                                                  path / "soam_core" / "_kernels.py")
    mod = importlib.util.module_from_spec(spec)
    # registered before it runs, so that numba's cache of its functions names a module it
    # can find again: without it a second run loads the cache and fails ("No module named
    # '<dynamic>'")
    sys.modules["baseline_kernels"] = mod
    spec.loader.exec_module(mod)
    return mod


def grown(R):
    src = load_input("sphere")
    p = preset("default").replace(R=R, r_min=min(0.5, R / 4))
    m = make_model(src, p, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(100):
        feed(m, src, 100_000, rng, stop_on_convergence=True)
        if m.converged_:
            break
    return m, src


def timed(mod, m, X, L, S, N):
    st = copy.deepcopy(m._st)
    fp, ip = m._packed_params()
    names = list(inspect.signature(mod.run_signals.py_func).parameters)
    arrays = {"X": X, "L": L, "S": S, "NX": N, "start": 0, "stop": len(X)}
    # the baseline's packed parameters: the common prefix of the layouts
    arrays["fp"] = np.ascontiguousarray(fp[:mod.N_FP]) if len(fp) >= mod.N_FP else \
        np.concatenate([fp, np.zeros(mod.N_FP - len(fp))])
    arrays["ip"] = np.ascontiguousarray(ip[:mod.N_IP]) if len(ip) >= mod.N_IP else \
        np.concatenate([ip, np.zeros(mod.N_IP - len(ip), np.int64)])
    arrays["ip"][mod.I_STOP] = 0
    args = [arrays[n] if n in arrays else st[n] for n in names]
    t0 = time.perf_counter()
    k, status = mod.run_signals(*args)
    dt = time.perf_counter() - t0
    assert status == mod.STATUS_DONE and k == len(X), (status, k)
    return len(X) / dt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", required=True, type=Path)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--signals", type=int, default=200_000)
    a = ap.parse_args(argv)
    base = load_baseline(a.baseline)
    for target, R in SIZES.items():
        m, src = grown(R)
        m._regrid(force=True)
        X, L, S, N = src.sample_full(a.signals, np.random.default_rng(1))
        X = np.ascontiguousarray(X)
        timed(K, m, X[:1000], L[:1000], S[:1000], N[:1000])  # compile both first
        timed(base, m, X[:1000], L[:1000], S[:1000], N[:1000])
        new, old, ratio = [], [], []
        for _ in range(a.repeats):
            b = timed(base, m, X, L, S, N)
            n = timed(K, m, X, L, S, N)
            old.append(b)
            new.append(n)
            ratio.append(n / b)
        print(f"{m.n_units_:>6} units: this checkout {statistics.median(new):>10,.0f} signals/s, "
              f"baseline {statistics.median(old):>10,.0f}; median ratio "
              f"{statistics.median(ratio):.3f} (range {min(ratio):.3f}-{max(ratio):.3f}, "
              f"{a.repeats} repeats)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
