"""soam bench's jobs: one (input, parameter set, seed) run as a pure function, and its row.

Split from :mod:`soam_core.bench`, which re-exports these names.
"""

from __future__ import annotations

import os
import tempfile
import time
import traceback
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from .io import InputError, load_input
from .params import ParameterError, preset

#: The columns of ``results.csv`` (the swept parameters are inserted after ``params``).
CSV_COLUMNS = (
    "job", "input", "path", "seed", "params", "status", "vertices", "ref_euler",
    "ref_orientable", "ref_genus", "ref_components", "ref_boundary_loops", "dim", "converged",
    "homeomorphic", "first_convergence", "signals", "units", "edges", "triangles", "euler",
    "orientable", "genus", "components", "boundary_loops", "symptom", "seconds", "signals_per_second", "reason", "chart",
    "mesh",
)
#: Columns that depend only on (input, seed, parameters), not on the machine.
DETERMINISTIC_COLUMNS = tuple(c for c in CSV_COLUMNS
                              if c not in ("seconds", "signals_per_second"))


# ============================================================================ jobs
@dataclass(frozen=True)
class Job:
    """One run: everything :func:`run_job` needs, picklable and immutable."""

    index: int
    id: str            # "007": position in the job list, zero-padded
    input: str         # path or built-in shape name, as given to load_input
    label: str         # short name for tables (file name or shape name)
    seed: int
    preset: str
    overrides: tuple   # ((name, value), ...) of this parameter set
    pset: int          # index of the parameter set (0-based)
    max_signals: int
    sampling: str = "vertices"
    open: bool = False  # --open: the input has a boundary (point clouds)

    @property
    def params_label(self) -> str:
        return ", ".join(f"{k}={_fmt_value(v)}" for k, v in self.overrides) or self.preset


def _fmt_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def _base_row(job: Job) -> dict:
    row = {c: None for c in CSV_COLUMNS}
    row.update(job=job.id, input=job.label, path=job.input, seed=job.seed,
               params=job.params_label, status="failed", max_signals=job.max_signals,
               preset=job.preset, overrides=dict(job.overrides), pset=job.pset)
    return row


@lru_cache(maxsize=4)
def _cached_source(spec: str, sampling: str, dim, lfs: bool, stamp):
    return load_input(spec, sampling=sampling, dim=dim, lfs=lfs)


def _load(spec: str, sampling: str, dim, lfs: bool):
    try:
        st = os.stat(spec)
        stamp = (st.st_mtime_ns, st.st_size)
    except OSError:
        stamp = None
    return _cached_source(spec, sampling, dim, lfs, stamp)


def run_job(job: Job) -> dict:
    """Run one job; never raises for a problem of the job itself.

    Returns ``{"row": dict, "history": [(signals, [8 counts]), ...],
    "ply": bytes | None}``.  ``row["status"]`` is "ok" or "failed" (with
    ``row["reason"]``).  A pure function of ``job`` (the source is cached per
    process, keyed by path, modification time and size).
    """
    from . import runner

    row = _base_row(job)
    out = {"row": row, "history": [], "ply": None}
    t0 = time.perf_counter()
    try:
        over = dict(job.overrides)
        p = preset(job.preset).replace(**over)
        # the local feature size is costly to estimate and used only with lfs_factor > 0
        src = _load(job.input, job.sampling, over.get("dim"), p.lfs_factor > 0)
        ref = src.reference
        row.update(vertices=src.n_points, ref_euler=None if ref is None else ref.euler,
                   ref_orientable=None if ref is None else ref.orientable,
                   ref_genus=None if ref is None else ref.genus,
                   ref_components=None if ref is None else ref.n_components,
                   ref_boundary_loops=None if ref is None else ref.boundary_loops)
        if "dim" not in over:
            p = p.replace(dim=src.dim_hint)
        res = runner.run(src, p, seed=job.seed, max_signals=job.max_signals,
                         has_boundary=True if job.open else None)
        rep = res.report()
        row.update(
            dim=p.dim, converged=rep["converged"],
            homeomorphic=rep["homeomorphic"], first_convergence=rep["first_convergence"],
            signals=rep["signals"], units=rep["units"], edges=rep["edges"],
            triangles=rep["triangles"], euler=rep["euler"], orientable=rep["orientable"],
            genus=rep["genus"], components=rep["components"],
            boundary_loops=rep["boundary_loops"], boundary_stable=rep["boundary_stable"],
            symptom=(rep.get("diagnosis") or {}).get("symptom"),
            seconds=rep["seconds"], signals_per_second=rep["signals_per_second"],
            counts=rep["counts"], params_used=rep["params"], diagnosis=rep.get("diagnosis"),
            expect_manifold=bool(getattr(src, "expect_manifold", True)))
        out["history"] = [(int(s), [int(x) for x in c]) for s, c in res.history]
        with tempfile.TemporaryDirectory(prefix="soam-bench-") as d:
            path = Path(d) / "network.ply"
            res.save_network(path)
            out["ply"] = path.read_bytes()
        row["status"] = "ok"
    except (InputError, ParameterError) as e:
        row["reason"] = str(e)
    except MemoryError:
        row["reason"] = "out of memory (MemoryError)"
    except Exception as e:  # a bug or an unexpected input: report it as the row's reason
        row["reason"] = f"{type(e).__name__}: {e}".strip()
        row["traceback"] = traceback.format_exc(limit=-6)
    if row["status"] != "ok":
        row["status"] = "failed"
        row["seconds"] = round(time.perf_counter() - t0, 3)
    return out


def failed_result(job: Job, reason: str, status: str = "failed") -> dict:
    row = _base_row(job)
    row.update(status=status, reason=reason)
    return {"row": row, "history": [], "ply": None}
