"""Scan-like clouds: fresh random points on each development mesh, bare, with the defaults.

The development benchmark's ``cloud`` mode (``benchmarks/dev_meshes.py``) gives SOAM a mesh's
own vertices with the faces and normals taken away.  A modeller puts those vertices where the
detail is (a thin part gets its few vertices along its edges, the heptoroid's lie on rings 6 to
7 times further apart than their spacing along a ring), which a scanner does not do.  This
benchmark gives each mesh of the catalogue as a cloud drawn the way a scan samples a surface:
``--density`` times as many points as the mesh has vertices, uniform by area on its triangles
(seeded: the same seed gives the same cloud and the same run), bare (no faces, no normals; the
defaults estimate the normals from the points), judged by the mesh's own χ and orientability.
``--noise F`` moves every point by Gaussian noise (isotropic, of standard deviation F times the
clean cloud's median spacing to its nearest other point), as a scanner's depth noise does,
drawn from the cloud's generator after the points.  Printed: a progress line, the table per mesh
and the rates (runs homeomorphic, false certificates, and apart for the meshes at most 30 % of
whose points are not a 1-sample, column ``ε ≥ 1``: the share of the cloud's points whose local
spacing exceeds the mesh's local feature size at the nearest vertex, as the development table
measures the vertices). ``--out`` gets ``results.json`` and ``table.md``, rewritten as runs
finish.

    python benchmarks/scan_clouds.py [--meshes ../shared/meshes] [--density 3] [--noise 0]
                                     [--seeds 3|S1,..] [--max-signals 10000000] [--workers 2]
                                     [--only a,b] [--set NAME=VALUE ...] [--out scan_clouds_out]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from dev_meshes import add_run_arguments, load_catalogue, table  # noqa: E402
from soam_core.bench import BenchUsageError, parse_one_set, parse_seeds  # noqa: E402
from soam_core.export import atomic_write_text  # noqa: E402
from soam_core.params import preset  # noqa: E402


def scan_points(mesh, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) points uniform by area on the triangles of ``mesh`` (a
    :class:`~soam_core.sources.MeshSource`), in its working coordinates."""
    from soam_core.sources import _blend, _triangle_weights

    area = mesh.triangle_areas(0.0)
    f = np.minimum(np.searchsorted(np.cumsum(area) / area.sum(), rng.random(n), side="right"),
                   len(area) - 1)
    F = mesh.faces[f]
    return _blend(mesh.points, _triangle_weights(rng, n), F[:, 0], F[:, 1], F[:, 2])


def noisy(P: np.ndarray, noise: float, rng: np.random.Generator) -> np.ndarray:
    """``P`` moved by isotropic Gaussian noise of standard deviation ``noise`` times its
    median nearest-other-point spacing (``P`` itself when ``noise`` is 0)."""
    if not noise > 0:
        return P
    from scipy.spatial import cKDTree

    d = cKDTree(P).query(P, k=2, workers=-1)[0][:, 1]
    return P + rng.normal(0.0, noise * float(np.median(d)), P.shape)


def scan_cloud(mesh, seed: int, density: float = 3.0, noise: float = 0.0, name: str = "scan"):
    """``(P, cloud)``: the scan-like cloud of ``mesh`` for ``seed``, ``density`` points per
    vertex moved by ``noise`` (:func:`noisy`), drawn from the cloud's own generator (the
    run's seed stays the run's, ``start_run``): its points in the mesh's frame, and the bare
    :class:`~soam_core.sources.PointSetSource` of them, normals estimated."""
    from soam_core.sources import PointSetSource

    n = max(10, int(round(density * mesh.n_points)))
    rng = np.random.default_rng([seed, 7])
    P = noisy(scan_points(mesh, n, rng), noise, rng)
    return P, PointSetSource(P, name=name, dim_hint=2, reference=mesh.reference,
                             estimate_normals=True)


def mode_name(density: float, noise: float) -> str:
    return f"scan ×{density:g}" + (f", noise {noise:g}" if noise > 0 else "")


def run_one(path: str, seed: int, density: float, max_signals: int, sets: dict,
            noise: float = 0.0) -> dict:
    """One run: the scan-like cloud of the mesh at ``path`` for ``seed`` (``noise``: see
    :func:`noisy`), with the defaults and ``sets``; the row the table reads."""
    from soam_core import SOAMParams, load_input
    from soam_core.runner import advance, finish_run, start_run

    t = time.perf_counter()
    mesh = load_input(path)  # with its local feature size, for the column ε ≥ 1
    P, cloud = scan_cloud(mesh, seed, density, noise, name=Path(path).name)
    # not a 1-sample: the cloud's local spacing (in the mesh's frame, which P is drawn in)
    # above the local feature size at the nearest vertex (LFS is 1-Lipschitz)
    near = mesh.tree.query(P, k=1, workers=-1)[1]
    thin = float(np.mean(cloud.local_spacing / cloud.scale > mesh.lfs[near]))
    st = start_run(cloud, SOAMParams(**sets), seed=seed, max_signals=max_signals)
    advance(st)
    res = finish_run(st)
    rep = res.report()
    ref = rep["reference"]
    return {"mesh": Path(path).stem, "mode": mode_name(density, noise), "seed": seed,
            "status": "ok", "points": cloud.n_points, "undersampled": thin, "converged": bool(res.converged),
            "homeomorphic": bool(res.homeomorphic), "signals": int(rep["signals"]),
            "units": int(rep["units"]), "euler": rep["euler"], "orientable": rep["orientable"],
            "ref_euler": ref["euler"], "ref_orientable": ref["orientable"],
            "symptom": (rep.get("diagnosis") or {}).get("symptom"),
            "seconds": round(time.perf_counter() - t, 1)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--density", type=float, default=3.0,
                    help="points per mesh vertex (default 3)")
    ap.add_argument("--noise", type=float, default=0.0,
                    help="Gaussian noise on the points, in units of their median spacing "
                         "(default 0)")
    add_run_arguments(ap, "scan_clouds_out")
    a = ap.parse_args(argv)
    if not a.density > 0:
        ap.error(f"--density {a.density:g}: must be above 0")
    if not 0 <= a.noise < 10:
        ap.error(f"--noise {a.noise:g}: must be at least 0 and below 10")
    try:
        seeds = parse_seeds(a.seeds)
        sets = dict(parse_one_set(a.set, preset("default")))
    except BenchUsageError as e:
        ap.error(str(e))
    folder = Path(a.meshes)
    cat = load_catalogue(folder, [s for s in a.only.split(",") if s] or None)
    mode = mode_name(a.density, a.noise)
    jobs = [(str(folder / f"{c['name']}.ply"), s) for c in
            sorted(cat, key=lambda c: -c.get("vertices", 0)) for s in seeds]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"settings": (", ".join(f"{k}={v}" for k, v in sets.items()) or "defaults")
            + f"; {a.density:g} points per vertex"
            + (f", noise {a.noise:g} of their spacing" if a.noise > 0 else ""),
            "max_signals": a.max_signals,
            "total": len(jobs)}
    rows: list[dict] = []
    t0 = time.time()

    def write() -> str:
        meta.update(done=len(rows), wall=time.time() - t0)
        for c in cat:  # the clouds' own share, the mean over their seeds
            v = [r["undersampled"] for r in rows if r["mesh"] == c["name"]]
            c["undersampled"] = float(np.mean(v)) if v else None
        text = table(rows, cat, [mode], seeds, meta, sample="points")
        atomic_write_text(out / "table.md", text)
        atomic_write_text(out / "results.json", json.dumps(rows, indent=1))
        return text

    with ProcessPoolExecutor(max_workers=max(1, a.workers)) as pool:
        futs = [pool.submit(run_one, p, s, a.density, a.max_signals, sets, a.noise) for p, s in jobs]
        for f in as_completed(futs):
            rows.append(f.result())
            ok = sum(1 for r in rows if r["homeomorphic"])
            el = time.time() - t0
            print(f"\r{len(rows)}/{len(jobs)} runs, {ok} homeomorphic, {el:.0f} s, "
                  f"eta {el / len(rows) * (len(jobs) - len(rows)):.0f} s   ", end="",
                  file=sys.stderr, flush=True)
            write()
    print(file=sys.stderr)
    print(write())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
