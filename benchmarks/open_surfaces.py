"""Open surfaces: how often a run ends with the input's χ, orientability and boundary loops.

Writes development meshes from ``tests/data`` cut by a plane (the faces wholly
above the median height, trimmed to one surface with boundary; the cut
mesh's own χ and loops are its reference) to ``OUT/cut/``, then runs
``soam bench`` on them and on the open built-in shapes (hemisphere,
cylinder, annulus, moebius) with the default parameters (``boundary_stable``
"auto" resolves to true on all of them).  The bench's ``summary.md`` lists
per input how many seeds converged homeomorphic, and the runs that converged
to another surface (with their χ and loops against the input's).

    python benchmarks/open_surfaces.py [--out /tmp/open15] [--seeds 3]
                                       [--max-signals 10000000] [--workers 1]
                                       [--sampling vertices|surface] [--set NAME=VALUE ...]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "core"))

#: (mesh in tests/data, normal of the cutting plane)
CUTS = (("torus", (0, 0, 1)), ("spot", (0, 0, 1)), ("eight", (0, 0, 1)),
        ("genus3", (0, 0, 1)))
SHAPES = ("hemisphere", "cylinder", "annulus", "moebius")


def write_cuts(folder: Path) -> list[str]:
    import trimesh
    from open_meshes import cut_mesh

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, normal in CUTS:
        m = trimesh.load(ROOT / "tests" / "data" / f"{name}.ply", process=False)
        V, F = cut_mesh(np.asarray(m.vertices), np.asarray(m.faces), normal)
        path = folder / f"{name}_cut.ply"
        tmp = path.with_suffix(".tmp.ply")
        trimesh.Trimesh(V, F, process=False).export(tmp)
        os.replace(tmp, path)
        paths.append(str(path))
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/open15")
    ap.add_argument("--seeds", default="3")
    ap.add_argument("--max-signals", default="10000000")
    ap.add_argument("--workers", default="1")
    ap.add_argument("--sampling", default="vertices", choices=("vertices", "surface"),
                    help="the cut meshes' signals (the shapes are always sampled afresh)")
    ap.add_argument("--set", action="append", default=[])
    a = ap.parse_args(argv)
    from soam_core.cli import main as soam

    out = Path(a.out)
    inputs = write_cuts(out / "cut") + list(SHAPES)
    args = ["bench", *inputs, "--seeds", a.seeds, "--max-signals", a.max_signals,
            "--workers", a.workers, "--sampling", a.sampling, "--out", str(out / "bench")]
    for s in a.set:
        args += ["--set", s]
    return soam(args)


if __name__ == "__main__":
    sys.exit(main())
