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
  (with the cloud's own normals blended there);
  ``cocone``, the same on triangles made from the cloud alone: the cocone triangles of its
  3-D Delaunay triangulation (Amenta, Choi, Dey and Leekha 2002), with the normals the
  variant has as the cocones' axes: whether a triangulation of the points would do what the
  mesh's does.

Each variant runs the cloud with the defaults and the named ingredients taken from the
mesh (``none``: the cloud as it is; ``mesh``: the mesh's vertices, as ``--sampling
vertices``).  A variant that converges where ``none`` does not locates the gap.  Printed per
(mesh, variant, seed): homeomorphic to the mesh or not, χ, units and signals; then per
variant the runs homeomorphic.

    python benchmarks/cloud_ablation.py [--meshes ../shared/meshes] [--only a,b]
        [--variants none,normals,worst,signs,weights,cells,cocone,normals+weights,mesh] [--seeds 1]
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

INGREDIENTS = ("normals", "worst", "signs", "weights", "cells", "cocone")

#: ``worst``: an estimated normal this far from the mesh's (direction only) is replaced
WORST_DEGREES = 25.0
#: ``cocone``: a triangle is kept where its dual Voronoi edge meets every corner's cocone,
#: the points whose direction from the corner is within this angle of its tangent plane
COCONE_DEGREES = 22.5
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


def cocone_faces(P: np.ndarray, N: np.ndarray, degrees: float = COCONE_DEGREES) -> np.ndarray:
    """(f, 3) the cocone triangles of the points ``P`` with axes ``N`` (signs aside).

    A triangle of the Delaunay tetrahedralisation is kept if the Voronoi edge dual to it
    (the segment between its two tetrahedra's circumcentres; a ray outwards on the hull)
    meets the cocone of each of its corners p: the points x with (x - p) within
    ``degrees`` of the plane normal to p's axis.  Outside the cocone lie two opposite
    cones, each convex, so a segment misses the cocone only if both ends lie in the same
    one."""
    from scipy.spatial import Delaunay

    from soam_core.crust import circumspheres, face_normals_away

    D = Delaunay(P)
    T, NB = D.simplices, D.neighbors
    C, _, ok = circumspheres(P, T)  # a flat one's centre is never read: it is not kept
    s = np.sin(np.radians(degrees))

    def side(vec, n):  # +1 / -1: in the cone along +n / -n; 0: in the cocone
        c = (vec * n).sum(1) / np.maximum(np.linalg.norm(vec, axis=1), 1e-300)
        return np.where(c > s, 1, np.where(c < -s, -1, 0))

    out = []
    for i in range(4):
        t1 = np.arange(len(T))
        t2 = NB[:, i]
        once = (t2 < 0) | (t1 < t2)  # each inner triangle from one of its two tetrahedra
        t1, t2 = t1[once], t2[once]
        F = T[t1][:, [j for j in range(4) if j != i]]
        hull = t2 < 0
        t2c = np.maximum(t2, 0)
        # a hull triangle's Voronoi edge is a ray away from the tetrahedron's fourth corner
        fn = face_normals_away(P, F, P[T[t1, i]])[0]
        keep = ok[t1] & (hull | ok[t2c])
        for v in range(3):
            p, n = P[F[:, v]], N[F[:, v]]
            a = side(C[t1] - p, n)
            b = np.where(hull, side(fn, n), side(C[t2c] - p, n))
            keep &= (a == 0) | (b == 0) | (a * b < 0)
        out.append(F[keep])
    return np.vstack(out)


def _cells_of(cloud, mesh):
    """A jitter for ``cloud`` that draws on ``mesh``'s dual cells with the cloud's normals."""
    def jitter(idx, X, S, N, rng, c):
        own = mesh.normals
        mesh.normals = cloud.normals  # the mesh's triangles, the cloud's normals
        try:
            return mesh._jitter_dual(idx, rng, c)
        finally:
            mesh.normals = own
    return jitter


def hybrid_source(path: str, take: tuple[str, ...]):
    """The mesh at ``path`` as a bare cloud, with the ingredients in ``take`` its mesh's."""
    from soam_core import load_input

    mesh = load_input(path)
    if take == ("mesh",):
        return mesh
    cloud = load_input(path, sampling="cloud")
    if not np.allclose(cloud.points, mesh.points):
        raise SystemExit(f"cloud_ablation: {path}: the cloud's points are not the mesh's")
    ways = [t for t in ("normals", "worst", "signs") if t in take]
    if len(ways) > 1:
        raise SystemExit(f"cloud_ablation: {' and '.join(ways)} are ways of taking the "
                         "normals; name one")
    if "cells" in take and "cocone" in take:
        raise SystemExit("cloud_ablation: cells and cocone are two sets of triangles; name one")
    if "normals" in take:  # before the run smooths them (normal_scale), as the mesh's are
        cloud.normals = mesh.normals.copy()
    if "worst" in take:
        cloud.normals = worst_replaced(cloud.normals, mesh.normals)
    if "signs" in take:  # no direction is far enough off to be replaced: only the signs
        cloud.normals = worst_replaced(cloud.normals, mesh.normals, degrees=90.0)
    if "weights" in take:
        def point_areas(lift=None):
            mesh._prepare(*cloud._view)  # the mesh's normals and lift, as a mesh run has them
            return mesh.point_areas(lift)
        cloud.point_areas = point_areas
        cloud._forget_areas()
    if "cells" in take:
        cloud._jitter_osculating = _cells_of(cloud, mesh)
    if "cocone" in take:  # the axes: the normals the variant has, before smoothing
        from soam_core.sources import MeshSource

        soup = MeshSource(cloud.points, cocone_faces(cloud.points, cloud.normals), name="cocone")
        if not np.allclose(soup.points, cloud.points):
            raise SystemExit(f"cloud_ablation: {path}: the cocone's points are not the cloud's")
        cloud._jitter_osculating = _cells_of(cloud, soup)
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
