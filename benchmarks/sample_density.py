"""Convergence across sample densities: one surface given as 1,000 to 40,000 points.

Vertex subsets of a mesh (default ``tests/data/kitten.ply``, genus 1) are
given to SOAM as bare point clouds (no faces, no normals), with the default
parameters, once with the tangent-plane jitter (``sample_jitter`` = 1, the
default) and once with the samples themselves (``sample_jitter`` = 0, the
paper's protocol).  For each density and setting it prints how many seeds
reached all-stable with the mesh's own χ and orientability, and the median
signals, units and seconds of those that did.  This measures quality, not
speed; the runs use a process pool of ``--jobs`` workers.

    python benchmarks/sample_density.py [--mesh PATH] [--sizes 1000,3000,10000,40000]
                                        [--seeds 3] [--max-signals 6000000] [--jobs 2]
"""

from __future__ import annotations

import argparse
import statistics
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def one(job):
    mesh_path, n, jitter, seed, budget = job
    import trimesh

    from soam_core import load_input, run
    from soam_core.params import preset
    from soam_core.sources import PointSetSource

    full = load_input(str(mesh_path))
    V = np.asarray(trimesh.load(mesh_path).vertices)
    idx = np.random.default_rng(0).choice(len(V), min(n, len(V)), replace=False)
    src = PointSetSource(V[idx], name=f"{Path(mesh_path).stem}-{n}", reference=full.reference)
    r = run(src, preset("default").replace(sample_jitter=jitter), seed=seed, max_signals=budget)
    return n, jitter, seed, bool(r.homeomorphic), r.snapshot.signals, r.snapshot.n_units, r.seconds


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mesh", default=str(ROOT / "tests" / "data" / "kitten.ply"))
    ap.add_argument("--sizes", default="1000,3000,10000,40000")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--max-signals", type=int, default=6_000_000)
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args(argv)
    sizes = [int(s) for s in a.sizes.split(",")]
    jobs = [(a.mesh, n, j, s, a.max_signals) for n in sizes for j in (1.0, 0.0)
            for s in range(1, a.seeds + 1)]
    with ProcessPoolExecutor(a.jobs) as ex:
        res = list(ex.map(one, jobs))
    print(f"{Path(a.mesh).name}: vertex subsets as point clouds, default parameters, "
          f"{a.seeds} seeds, budget {a.max_signals:,} signals")
    print(f"{'points':>7} {'sample_jitter':>13} {'homeomorphic':>12} {'median signals':>15} "
          f"{'median units':>12} {'median s':>8}")
    for n in sizes:
        for j in (1.0, 0.0):
            rows = [r for r in res if r[0] == n and r[1] == j]
            ok = [r for r in rows if r[3]]
            med = (lambda k: statistics.median(r[k] for r in ok)) if ok else None
            print(f"{n:>7} {j:>13g} {len(ok):>7}/{len(rows):<4} "
                  + (f"{med(4):>15,.0f} {med(5):>12.0f} {med(6):>8.1f}" if ok else
                     f"{'-':>15} {'-':>12} {'-':>8}"))


if __name__ == "__main__":
    main()
