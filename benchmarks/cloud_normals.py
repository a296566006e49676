"""How well a bare cloud's estimated normals match its mesh's own: signs and directions.

For each mesh of the development set (or the ones given), its vertices are taken as a
bare point cloud and their normals estimated as ``--sampling cloud`` does
(:meth:`soam_core.sources.PointSetSource.estimate_normals`).  Printed per mesh:

* flipped: the share of points whose estimated normal points the other way from the
  mesh's vertex normal, up to one global sign (only consistency matters to the lift);
* off 30°: the share whose direction, sign aside, is more than 30° from the mesh's;
* at gaps: of those off points, the share with a sample among their 16 nearest whose mesh
  normal faces the other way (n_p . n_q < -0.3: the far side of a narrow gap or a thin
  part, within reach of the fit), and after the slash the same share over all the points;
* the time of the estimate (PCA, the spanning-tree walk, the spectral step);
* the same flipped and off shares once the estimate is refined by the cloud's Delaunay
  crust, as ``cloud_normals = "crust"`` (the default) does before a run
  (:func:`soam_core.crust.crust_refined`; a closed cloud's caps are not added here), the
  share of points that took the crust's own normal, and the crust's time.

The mesh's vertex normals are a reference, not the truth: at a sharp CAD crease a vertex
normal is the bisector of the faces, and an estimate that takes one face's normal there
counts as off.

    python benchmarks/cloud_normals.py [--meshes ../shared/meshes] [--only a,b]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from soam_core import load_input
from soam_core.sources import PointSetSource

ROOT = Path(__file__).resolve().parents[1]


def measure(path: Path) -> dict:
    mesh = load_input(str(path))
    t = time.perf_counter()
    cloud = PointSetSource(mesh.points, name=path.stem, estimate_normals=True)
    dt = time.perf_counter() - t
    d = (cloud.normals * mesh.normals).sum(1)
    flipped = min(float(np.mean(d < 0)), float(np.mean(d > 0)))
    bad = np.abs(d) < np.cos(np.radians(30.0))
    gap = facing_neighbour(mesh.points, mesh.normals)
    t = time.perf_counter()
    crusted = cloud.crusted()
    dt_crust = time.perf_counter() - t
    dc = (crusted.normals * mesh.normals).sum(1)
    return {"mesh": path.stem, "points": cloud.n_points, "flipped": flipped,
            "off30": float(np.mean(bad)),
            "off_at_gaps": float(np.mean(gap[bad])) if bad.any() else 0.0,
            "at_gaps": float(np.mean(gap)), "seconds": dt,
            "crust_flipped": min(float(np.mean(dc < 0)), float(np.mean(dc > 0))),
            "crust_off30": float(np.mean(np.abs(dc) < np.cos(np.radians(30.0)))),
            "crust_share": (cloud.crust_info or {}).get("crust_normals", 0) / cloud.n_points,
            "crust_seconds": dt_crust}


def facing_neighbour(P: np.ndarray, N: np.ndarray, k: int = 16, cos: float = -0.3) -> np.ndarray:
    """Per point: whether one of its ``k`` nearest other points has a normal that faces
    the other way (``n_p . n_q < cos``)."""
    from scipy.spatial import cKDTree

    k = min(k + 1, len(P))
    nn = cKDTree(P).query(P, k=k)[1][:, 1:]
    return ((N[nn] * N[:, None, :]).sum(-1) < cos).any(1)


def mesh_names(folder: Path, only: str | None) -> list[str]:
    """The meshes to measure: ``only`` (comma-separated), else the folder's catalogue
    order, else every .ply in it."""
    cat = folder / "catalogue.json"
    if only:
        return [s.strip() for s in only.split(",") if s.strip()]
    if cat.exists():
        return [e["name"] for e in json.loads(cat.read_text(encoding="utf-8"))]
    return sorted(p.stem for p in folder.glob("*.ply"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--meshes", default=str(ROOT.parent / "shared" / "meshes"),
                    help="a folder of .ply meshes with a catalogue.json (default ../shared/meshes)")
    ap.add_argument("--only", default=None, help="comma-separated mesh names")
    args = ap.parse_args(argv)
    folder = Path(args.meshes)
    names = mesh_names(folder, args.only)
    if not names:
        print(f"{folder}: no meshes")
        return 1
    print(f"# estimated normals of bare clouds against their meshes' vertex normals ({folder})")
    print(f"{'mesh':16} {'points':>7} {'flipped':>8} {'off 30°':>8} {'at gaps':>11} {'seconds':>8}"
          f"   crust: {'flipped':>8} {'off 30°':>8} {'its own':>8} {'seconds':>8}")
    rows = []
    for name in names:
        path = folder / f"{name}.ply"
        if not path.exists():
            print(f"{name:16} missing: {path}")
            continue
        r = measure(path)
        rows.append(r)
        gaps = f"{100 * r['off_at_gaps']:.0f}/{100 * r['at_gaps']:.0f}%"
        print(f"{r['mesh']:16} {r['points']:7,} {100 * r['flipped']:7.2f}% {100 * r['off30']:7.2f}% "
              f"{gaps:>11} {r['seconds']:8.2f}          {100 * r['crust_flipped']:7.2f}% "
              f"{100 * r['crust_off30']:7.2f}% {100 * r['crust_share']:7.1f}% "
              f"{r['crust_seconds']:8.2f}", flush=True)
    if rows:
        fl = [r["flipped"] for r in rows]
        print(f"# {len(rows)} clouds: median flipped {100 * statistics.median(fl):.2f} %, "
              f"mean {100 * statistics.mean(fl):.2f} %; over 1 %: {sum(f > 0.01 for f in fl)}, "
              f"over 5 %: {sum(f > 0.05 for f in fl)}")
        for key, what in (("off30", "fitted"), ("crust_off30", "refined by the crust")):
            v = [r[key] for r in rows]
            print(f"# more than 30° off, {what}: median {100 * statistics.median(v):.2f} %, "
                  f"mean {100 * statistics.mean(v):.2f} %")
        fl = [r["crust_flipped"] for r in rows]
        print(f"# flipped, refined by the crust: median {100 * statistics.median(fl):.2f} %, "
              f"mean {100 * statistics.mean(fl):.2f} %")
        off = [r["off_at_gaps"] for r in rows if r["off30"] > 0]
        allg = [r["at_gaps"] for r in rows]
        if off:
            print(f"# points more than 30° off that sit at a gap (a facing sample among their "
                  f"16 nearest): median {100 * statistics.median(off):.0f} %, against "
                  f"{100 * statistics.median(allg):.0f} % of all points")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
