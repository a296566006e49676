"""Sampling speed: what drawing the signals costs beside the kernel that consumes them.

For a mesh from its vertices and for the same vertices as a cloud, times one batch of
signals drawn with ``vertex_jitter = 0`` (the baseline: a mesh's vertices as they are, a
cloud's points on the flat disk of ``sample_jitter``) and with the defaults' jitter (a mesh vertex moved within its dual cell, a cloud's point on its
osculating disk), and the kernel's time for the same batch on a grown network.  Every
figure is a median over repeats in this one process; the ratios are the numbers to
trust on a shared machine.  Also times the estimation of a cloud's normals (PCA, the
spanning-tree walk and the spectral orientation) and the smoothing of the normals at
``normal_scale``, which are paid once per input.

    python benchmarks/sampling_speed.py [--mesh tests/data/bunny.ply] [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

from soam_core import load_input
from soam_core.lfs import smooth_normals
from soam_core.params import preset
from soam_core.runner import feed, make_model

ROOT = Path(__file__).resolve().parents[1]


def _median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mesh", default=str(ROOT / "tests" / "data" / "bunny.ply"))
    ap.add_argument("--batch", type=int, default=50_000)
    ap.add_argument("--repeats", type=int, default=7)
    a = ap.parse_args(argv)
    p = preset("default")
    n = a.batch
    print(f"{Path(a.mesh).name}, batches of {n:,} signals, medians of {a.repeats}")
    for sampling in ("vertices", "cloud"):
        t = time.perf_counter()
        src = load_input(a.mesh, sampling=sampling, lfs=False)
        load = time.perf_counter() - t
        rng = np.random.default_rng(0)
        # what feed draws with: area weights of the lifted surface, smoothed normals
        kw = dict(weighted=True, jitter=p.sample_jitter, lift=p.normal_lift,
                  normal_scale=p.normal_scale)
        src.sample_full(1000, rng, vertex_jitter=p.vertex_jitter, **kw)  # fits and caches
        base = _median_time(lambda: src.sample_full(n, rng, vertex_jitter=0.0, **kw), a.repeats)
        jit = _median_time(lambda: src.sample_full(n, rng, vertex_jitter=p.vertex_jitter, **kw),
                           a.repeats)
        m = make_model(src, p, seed=0)
        grow = np.random.default_rng(1)
        feed(m, src, 300_000, grow)  # a network of some size, then the same batch size
        kern = _median_time(lambda: feed(m, src, n, grow), a.repeats) - jit
        print(f"  {sampling:8s}: vertex_jitter 0 {1e6 * base / n:.2f} µs/signal, "
              f"with the jitter {1e6 * jit / n:.2f} µs/signal ({jit / base:.2f} ×); "
              f"kernel about {1e6 * max(kern, 0.0) / n:.2f} µs/signal at {m.n_units_} units "
              f"(jittered draw / kernel {jit / max(kern, 1e-9):.2f})")
        given = src._given_normals if src._given_normals is not None else src.normals
        sm = _median_time(lambda: smooth_normals(src.points, given, src._flat_areas(),
                                                 p.normal_scale), max(1, a.repeats // 3))
        print(f"  {sampling:8s}: normals smoothed at scale {p.normal_scale:g} in {sm:.2f} s "
              f"for {src.n_points:,} points, once per input")
        if sampling == "cloud":
            est = _median_time(src.estimate_normals, max(1, a.repeats // 3))
            print(f"  cloud normals: {est:.2f} s for {src.n_points:,} points "
                  f"(load with them {load:.2f} s), once per input")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
