"""Where a bare cloud's gap to its mesh lies: runs with the cloud's estimates swapped for the mesh's.

A mesh's vertices as a bare cloud (``--sampling cloud``) converge less often than the same
vertices with the mesh (``--sampling vertices``; README, development table).  The cloud
estimates three things the mesh knows:

* ``normals``: the points' normals (principal directions and signs by mirror agreement);
  ``worst``, the estimates with the mesh's signs, and the mesh's normal only where the
  estimate's direction is more than 25° off (a few per cent of the points, at narrow gaps
  and thin parts): whether the gap lies in a few bad normals or in all of them;
* ``weights``: the area each point stands for (the square of its local spacing, against a
  third of the mesh's one-ring area), lifted as the mesh's are;
* ``cells``:   where a drawn point's signal goes (``vertex_jitter``): a random point of its
  osculating disk, against a random point of its dual cell on the mesh's own triangles
  (with the cloud's own normals blended there).

Each variant runs the cloud with the defaults and the named ingredients taken from the
mesh (``none``: the cloud as it is; ``mesh``: the mesh's vertices, as ``--sampling
vertices``).  A variant that converges where ``none`` does not locates the gap.  Printed per
(mesh, variant, seed): homeomorphic to the mesh or not, χ, units and signals; then per
variant the runs homeomorphic.

    python benchmarks/cloud_ablation.py [--meshes ../shared/meshes] [--only a,b]
        [--variants none,normals,worst,weights,cells,normals+weights,mesh] [--seeds 1]
        [--max-signals 10000000] [--workers 2]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from cloud_normals import mesh_names  # noqa: E402

INGREDIENTS = ("normals", "worst", "weights", "cells")

#: ``worst``: an estimated normal this far from the mesh's (direction only) is replaced
WORST_DEGREES = 25.0
DEFAULT_VARIANTS = "none,normals,worst,weights,cells,normals+weights,mesh"


def parse_variant(text: str) -> tuple[str, ...]:
    """``"normals+cells"`` -> ("normals", "cells"); ``"none"`` -> (); ``"mesh"`` -> ("mesh",)."""
    text = text.strip()
    if text in ("none", "mesh"):
        return () if text == "none" else ("mesh",)
    parts = tuple(p for p in text.split("+") if p)
    bad = [p for p in parts if p not in INGREDIENTS]
    if bad or not parts:
        raise SystemExit(f"cloud_ablation: variant {text!r}: not none, mesh or a '+' list of "
                         f"{', '.join(INGREDIENTS)}")
    return parts


def worst_replaced(est: np.ndarray, ref: np.ndarray,
                   degrees: float = WORST_DEGREES) -> np.ndarray:
    """``est`` with the signs of ``ref`` and, where its direction is more than ``degrees``
    from ``ref``'s (sign aside), ``ref`` itself."""
    dot = (est * ref).sum(1)
    out = est * np.where(dot < 0, -1.0, 1.0)[:, None]
    off = np.abs(dot) < np.cos(np.radians(degrees))
    out[off] = ref[off]
    return np.ascontiguousarray(out)


def hybrid_source(path: str, take: tuple[str, ...]):
    """The mesh at ``path`` as a bare cloud, with the ingredients in ``take`` its mesh's."""
    from soam_core import load_input

    mesh = load_input(path)
    if take == ("mesh",):
        return mesh
    cloud = load_input(path, sampling="cloud")
    if not np.allclose(cloud.points, mesh.points):
        raise SystemExit(f"cloud_ablation: {path}: the cloud's points are not the mesh's")
    if "normals" in take and "worst" in take:
        raise SystemExit("cloud_ablation: normals and worst are two ways of taking the normals; "
                         "name one")
    if "normals" in take:  # before the run smooths them (normal_scale), as the mesh's are
        cloud.normals = mesh.normals.copy()
    if "worst" in take:
        cloud.normals = worst_replaced(cloud.normals, mesh.normals)
    if "weights" in take:
        def point_areas(lift=None):
            mesh._prepare(*cloud._view)  # the mesh's normals and lift, as a mesh run has them
            return mesh.point_areas(lift)
        cloud.point_areas = point_areas
        cloud._forget_areas()
    if "cells" in take:
        def jitter(idx, X, S, N, rng, c):
            own = mesh.normals
            mesh.normals = cloud.normals  # the mesh's triangles, the cloud's normals
            try:
                return mesh._jitter_dual(idx, rng, c)
            finally:
                mesh.normals = own
        cloud._jitter_osculating = jitter
    return cloud


def run_one(path: str, variant: str, seed: int, max_signals: int) -> dict:
    from soam_core import SOAMParams
    from soam_core.runner import advance, finish_run, start_run

    t = time.perf_counter()
    src = hybrid_source(path, parse_variant(variant))
    st = start_run(src, SOAMParams(), seed=seed, max_signals=max_signals)
    advance(st)
    res = finish_run(st)
    rep = res.report()
    return {"mesh": Path(path).stem, "variant": variant, "seed": seed,
            "homeomorphic": bool(res.homeomorphic), "euler": rep.get("euler"),
            "units": int(st.model.n_units_), "signals": int(st.model.n_signals_),
            "seconds": time.perf_counter() - t}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--meshes", default=str(ROOT.parent / "shared" / "meshes"),
                    help="a folder of .ply meshes with a catalogue.json (default ../shared/meshes)")
    ap.add_argument("--only", default=None, help="comma-separated mesh names")
    ap.add_argument("--variants", default=DEFAULT_VARIANTS,
                    help=f"comma-separated: none, mesh, or '+' lists of {', '.join(INGREDIENTS)} "
                         f"(default {DEFAULT_VARIANTS})")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--max-signals", type=float, default=10e6)
    ap.add_argument("--workers", type=int, default=max(1, min(2, os.cpu_count() or 1)))
    args = ap.parse_args(argv)
    folder = Path(args.meshes)
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    for v in variants:
        parse_variant(v)
    names = mesh_names(folder, args.only)
    missing = [n for n in names if not (folder / f"{n}.ply").exists()]
    if missing or not names:
        print(f"cloud_ablation: {folder}: no .ply for {', '.join(missing) or 'any mesh'}")
        return 1
    jobs = [(str(folder / f"{n}.ply"), v, s, int(args.max_signals))
            for n in names for v in variants for s in range(args.seeds)]
    print(f"# {len(names)} meshes x {len(variants)} variants x {args.seeds} seeds, "
          f"{int(args.max_signals):,} signals at most ({folder})")
    print(f"{'mesh':16} {'variant':22} {'seed':>4} {'homeo':>6} {'χ':>6} {'units':>6} "
          f"{'signals':>11} {'s':>6}", flush=True)
    rows = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futs = [pool.submit(run_one, *j) for j in jobs]
        for f in as_completed(futs):
            r = f.result()
            rows.append(r)
            print(f"{r['mesh']:16} {r['variant']:22} {r['seed']:4} {str(r['homeomorphic']):>6} "
                  f"{r['euler'] if r['euler'] is not None else '–':>6} {r['units']:6,} "
                  f"{r['signals']:11,} {r['seconds']:6.1f}", flush=True)
    print("# homeomorphic runs per variant:")
    for v in variants:
        mine = [r for r in rows if r["variant"] == v]
        print(f"#   {v:22} {sum(r['homeomorphic'] for r in mine)}/{len(mine)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
