"""The development benchmark: every mesh of a catalogue, in three modes, with the defaults.

    python benchmarks/dev_meshes.py [--meshes ../shared/meshes] [--modes vertices,surface,cloud]
                                    [--seeds 3|S1,S2,..] [--max-signals 10000000] [--workers N]
                                    [--only NAME,NAME] [--set NAME=VALUE ...] [--out DIR]

It reads the folder's ``catalogue.json`` (name, genus, χ, vertices, vertex_area_spread per mesh)
and runs each (mesh, mode, seed) as one ``soam bench`` job:

* ``vertices`` – the mesh's vertices are the finite sample (the default of ``soam run``);
* ``surface``  – fresh points on the triangles (``--sampling surface``);
* ``cloud``    – the same vertices as a bare point cloud: no faces, no normals, how a scan
  arrives (``--sampling cloud``; the defaults estimate normals from the points), judged by
  the mesh's own χ and orientability.

It prints a progress line, then a table per mesh and the overall rates per mode: runs
homeomorphic to the input, and *false certificates* (runs that report convergence with a χ or
an orientability other than the input's).  The table's column ``ε ≥ 1`` is the share of the
mesh's vertices that are not a 1-sample of its surface: whose local spacing (the radius of
their 6 nearest others, the spacing the resolution floor reads) exceeds the local feature size
there (the shrinking-ball medial radius, inside or out, from the mesh's normals).  There the
points alone do not tell which side of a thin part or a narrow gap a sample lies on, which the
mesh's faces and normals do; the rates are also given apart for the meshes with at most
:data:`SPARSE_SHARE` of such vertices and the rest.  ``--out`` gets ``results.csv``,
``results.json`` and ``table.md`` (the table the README quotes), rewritten as jobs finish.
"""

from __future__ import annotations

import argparse
import csv
import json
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from soam_core.bench import (BenchUsageError, Job, make_jobs, parse_one_set,  # noqa: E402
                             parse_seeds, run_local)
from soam_core.export import atomic_write_text  # noqa: E402
from soam_core.params import preset  # noqa: E402
from soam_core.runner import UNDERSAMPLED_SHARE  # noqa: E402

MODES = ("vertices", "surface", "cloud")
#: the rates are given apart for meshes with at most this share of vertices that are not a
#: 1-sample (``ε ≥ 1``) and for the rest: the share above which a failed cloud's diagnosis
#: names it
SPARSE_SHARE = UNDERSAMPLED_SHARE
COLUMNS = ("mesh", "mode", "seed", "status", "converged", "homeomorphic", "signals", "units",
           "euler", "orientable", "ref_euler", "ref_orientable", "symptom", "seconds", "reason")


def load_catalogue(folder: Path, only: list[str] | None) -> list[dict]:
    cat_path = folder / "catalogue.json"
    if cat_path.exists():
        cat = json.loads(cat_path.read_text())
    else:  # a folder without a catalogue: every .ply in it
        cat = [{"name": p.stem} for p in sorted(folder.glob("*.ply"))]
    if only:
        cat = [c for c in cat if c["name"] in only]
    missing = [c["name"] for c in cat if not (folder / f"{c['name']}.ply").exists()]
    if missing:
        raise SystemExit(f"dev_meshes: {folder}: no .ply for {', '.join(missing)}")
    return cat


def undersampled_share(path: str) -> float | None:
    """The share of a mesh's vertices whose local spacing exceeds the mesh's local feature
    size there (:meth:`~soam_core.sources.PointSetSource.undersampled`; None for an input
    with no faces or not in R^3, which has no LFS)."""
    from soam_core import load_input

    src = load_input(path)
    thin = src.undersampled() if getattr(src, "lfs", None) is not None else None
    return None if thin is None else float(thin.mean())


def undersampled_shares(folder: Path, cat: list[dict], workers: int) -> None:
    """``c["undersampled"]`` for each catalogue entry, measured in ``workers`` processes."""
    from concurrent.futures import ProcessPoolExecutor

    paths = [str(folder / f"{c['name']}.ply") for c in cat]
    with ProcessPoolExecutor(max_workers=max(1, workers)) as pool:
        for c, share in zip(cat, pool.map(undersampled_share, paths)):
            c["undersampled"] = share


def _share(v) -> str:
    return "–" if v is None else f"{100 * v:.0f} %"


def _median(v):
    v = [x for x in v if x is not None]
    return statistics.median(v) if v else None


def _fmt(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        v = int(round(v))
    return f"{v:,}"


def is_false_certificate(row: dict) -> bool:
    """Converged, yet its χ or orientability is not the input's."""
    return bool(row.get("converged")) and (row.get("euler") != row.get("ref_euler")
                                           or row.get("orientable") != row.get("ref_orientable"))


def table(rows: list[dict], cat: list[dict], modes: list[str], seeds: list[int],
          meta: dict, sample: str = "vertices") -> str:
    """The table per mesh and the rates; ``sample`` names what column ``ε ≥ 1`` counts."""
    by = {}
    for r in rows:
        by.setdefault((r["mesh"], r["mode"]), []).append(r)
    head = "| mesh | genus | χ | vertices | spread | ε ≥ 1 | " + " | ".join(
        f"{m}: homeo. | {m}: median signals" for m in modes) + " |"
    sep = "|---|---:|---:|---:|---:|---:|" + "---:|---:|" * len(modes)
    lines = [f"Settings: {meta['settings']}; seeds {', '.join(map(str, seeds))}; "
             f"budget {meta['max_signals']:,} signals; {meta['done']} of {meta['total']} "
             f"runs done; wall {meta['wall']:.0f} s.",
             "", head, sep]
    for c in cat:
        cells = [c["name"], str(c.get("genus", "")), str(c.get("euler", "")),
                 _fmt(c.get("vertices")), f"{c.get('vertex_area_spread', '')}",
                 _share(c.get("undersampled"))]
        for m in modes:
            rs = by.get((c["name"], m), [])
            ok = [r for r in rs if r.get("homeomorphic")]
            cells.append(f"{len(ok)}/{len(rs)}" if rs else "–")
            cells.append(_fmt(_median([r["signals"] for r in ok])))
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    for m in modes:
        rs = [r for r in rows if r["mode"] == m]
        if not rs:
            continue
        ok = sum(1 for r in rs if r.get("homeomorphic"))
        false = [r for r in rs if is_false_certificate(r)]
        failed = sum(1 for r in rs if r["status"] != "ok")
        lines.append(f"- **{m}**: {ok} of {len(rs)} runs homeomorphic ({100 * ok / len(rs):.1f} %)"
                     f"; false certificates: {len(false)}"
                     + (" (" + ", ".join(f"{r['mesh']} seed {r['seed']} χ {r['euler']}"
                                         for r in false) + ")" if false else "")
                     + (f"; {failed} job(s) failed" if failed else ""))
        share = {c["name"]: c.get("undersampled") for c in cat}
        parts = []
        for label, keep in ((f"ε ≥ 1 on at most {100 * SPARSE_SHARE:.0f} % of the {sample}",
                             lambda v: v is not None and v <= SPARSE_SHARE),
                            ("on more", lambda v: v is not None and v > SPARSE_SHARE)):
            sub = [r for r in rs if keep(share.get(r["mesh"]))]
            if sub:
                k = sum(1 for r in sub if r.get("homeomorphic"))
                n_m = len({r["mesh"] for r in sub})
                parts.append(f"{label} ({n_m} mesh{'es' if n_m != 1 else ''}): {k} of {len(sub)} "
                             f"({100 * k / len(sub):.1f} %)")
        if len(parts) == 2:
            lines.append("  - " + "; ".join(parts))
    return "\n".join(lines) + "\n"


def add_run_arguments(ap: argparse.ArgumentParser, out: str) -> None:
    """The options every benchmark over the catalogue takes: the folder, seeds, budget,
    workers, a subset, parameter overrides and the output folder (default ``out``)."""
    ap.add_argument("--meshes", default=str(ROOT.parent / "shared" / "meshes"))
    ap.add_argument("--seeds", default="3", metavar="N|S1,S2,...",
                    help="number of seeds (0 .. N-1) or an explicit list (default: 3)")
    ap.add_argument("--max-signals", type=lambda s: int(float(s)), default=10_000_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--only", default="", help="comma-separated mesh names")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    ap.add_argument("--out", default=out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--modes", default=",".join(MODES))
    add_run_arguments(ap, "dev_meshes_out")
    a = ap.parse_args(argv)
    folder = Path(a.meshes)
    modes = [m for m in a.modes.split(",") if m]
    bad = [m for m in modes if m not in MODES]
    if bad:
        ap.error(f"unknown mode {bad[0]!r}: use {', '.join(MODES)}")
    try:
        seeds = parse_seeds(a.seeds)
    except BenchUsageError as e:
        ap.error(str(e))
    cat = load_catalogue(folder, [s for s in a.only.split(",") if s] or None)
    t_eps = time.time()
    undersampled_shares(folder, cat, a.workers)
    print(f"sampling measured against the local feature size in {time.time() - t_eps:.0f} s",
          file=sys.stderr, flush=True)
    try:
        psets = [parse_one_set(a.set, preset("default"))]
    except BenchUsageError as e:
        ap.error(str(e))
    jobs: list[Job] = []
    for m in modes:
        js = make_jobs([str(folder / f"{c['name']}.ply") for c in cat], seeds,
                       psets, preset_name="default", max_signals=a.max_signals, sampling=m)
        jobs.extend(js)
    # interleave the modes and put big meshes first, so the wall time is balanced
    size = {str(folder / f"{c['name']}.ply"): c.get("vertices", 0) for c in cat}
    jobs.sort(key=lambda j: (-size.get(j.input, 0), j.input, j.sampling, j.seed))
    jobs = [Job(**{**j.__dict__, "index": n, "id": f"{n + 1:04d}"}) for n, j in enumerate(jobs)]
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    t0 = time.time()
    settings = ", ".join(f"{k}={v}" for k, v in psets[0]) or "defaults"
    meta = {"settings": settings, "max_signals": a.max_signals, "total": len(jobs)}

    def write():
        meta.update(done=len(rows), wall=time.time() - t0)
        text = table(rows, cat, modes, seeds, meta)
        atomic_write_text(out / "table.md", text)
        atomic_write_text(out / "results.json", json.dumps(rows, indent=1, default=str))
        with open(out / "results.csv.tmp", "w", newline="") as f:
            w = csv.DictWriter(f, COLUMNS, extrasaction="ignore")
            w.writeheader()
            w.writerows(rows)
        (out / "results.csv.tmp").replace(out / "results.csv")
        return text

    def on_result(res):
        r = res["row"]
        r["mesh"] = Path(r["path"]).stem
        r["mode"] = next(j.sampling for j in jobs if j.id == r["job"])
        r.pop("counts", None)
        r.pop("params_used", None)
        r.pop("diagnosis", None)
        r.pop("traceback", None)
        rows.append(r)
        ok = sum(1 for x in rows if x.get("homeomorphic"))
        el = time.time() - t0
        eta = el / len(rows) * (len(jobs) - len(rows))
        print(f"\r{len(rows)}/{len(jobs)} runs, {ok} homeomorphic, {el:.0f} s, "
              f"eta {eta:.0f} s   ", end="", file=sys.stderr, flush=True)
        write()

    run_local(jobs, workers=a.workers, on_result=on_result)
    print(file=sys.stderr)
    print(write())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
