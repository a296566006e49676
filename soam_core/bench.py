"""soam bench: the paper's test-set experiment in batch, on all cores or a Dask cluster.

Every (input, parameter set, seed) is one *job*, and a job is a pure function
of those three (:func:`run_job`): it loads the input, runs
:func:`soam_core.runner.run` and returns a plain row, the per-batch state
counts and the final network as PLY bytes.  Jobs run

* in a local :class:`concurrent.futures.ProcessPoolExecutor` ("spawn"
  processes, one job per worker at a time, all cores by default), or
* with ``--scheduler ADDRESS`` on an existing Dask distributed cluster, through
  Dask's own ``Client.submit`` / ``as_completed`` (the workers must be able to
  import this version of ``soam_core`` and read the input files).

Both give the same rows for the same seeds.  Only the parent process writes
files, all of them atomically, as each job finishes; so a Ctrl-C keeps every
finished job's chart, mesh and row.

Exit status of :func:`main`:

* 0 – every job ran to its end (a run that did not converge, or converged to a
  structure that is not homeomorphic to its input, is a *result*, not an error;
  with ``--strict`` it makes the status 1);
* 1 – some job failed (unreadable input, exception, out of memory, worker died);
* 2 – bad usage: unknown input, bad ``--set``, unwritable ``--out``, no
  scheduler at ``--scheduler``;
* 130 – interrupted with Ctrl-C, after writing what had finished.
"""

from __future__ import annotations

import argparse
import csv
import io
import itertools
import json
import os
import re
import shlex
import statistics
import sys
import tempfile
import time
import traceback
from collections import deque
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, Iterable

from .export import ExportError, atomic_open, atomic_write_text
from .io import INPUT_EXTENSIONS, SAMPLINGS, InputError, load_input
from .params import PRESETS, ParameterError, SOAMParams, preset
from .sources import SHAPES

__all__ = ["add_arguments", "main", "Job", "run_job", "expand_inputs", "parse_sets",
           "parse_one_set",
           "parse_seeds", "make_jobs", "run_local", "run_dask", "BenchUsageError",
           "CSV_COLUMNS", "DETERMINISTIC_COLUMNS"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT = 15.0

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


class BenchUsageError(ValueError):
    """Bad command-line usage or input list (exit status 2)."""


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


# ============================================================================ parsing
def parse_seeds(text: str) -> list[int]:
    """``"3"`` → seeds 0, 1, 2; ``"4,9,11"`` → those seeds."""
    text = str(text).strip()
    try:
        if "," in text:
            seeds = [int(s) for s in text.split(",") if s.strip()]
            if not seeds or any(s < 0 for s in seeds):
                raise ValueError
        else:
            n = int(text)
    except ValueError:
        raise BenchUsageError(f"--seeds {text}: give a count (3) or a list of seeds "
                              "(0,4,7) of non-negative integers") from None
    if "," in text:
        # outside the try: BenchUsageError is a ValueError and would be swallowed there
        if len(set(seeds)) != len(seeds):
            raise BenchUsageError(f"--seeds {text}: a seed is repeated")
        return seeds
    if n < 1:
        raise BenchUsageError(f"--seeds {text}: need at least one seed")
    return list(range(n))


_TRUE = {"true", "yes", "on", "1"}
_FALSE = {"false", "no", "off", "0"}


def _parse_value(name: str, text: str, md) -> Any:
    t = text.strip()
    if "choices" in md:
        choices = md["choices"]
        if any(c is True for c in choices):
            if t.lower() in _TRUE:
                return True
            if t.lower() in _FALSE:
                return False
        for c in choices:
            if str(c) == t:
                return c
        raise BenchUsageError(f"--set {name}: {t!r} is not one of "
                              f"{', '.join(str(c).lower() if isinstance(c, bool) else str(c) for c in choices)}")
    try:
        v = float(t)
    except ValueError:
        raise BenchUsageError(f"--set {name}: {t!r} is not a number") from None
    if md.get("integer"):
        if not v.is_integer():
            raise BenchUsageError(f"--set {name}: {t!r} must be an integer")
        return int(v)
    return v


def parse_sets(items: Iterable[str] | None, base: SOAMParams) -> list[tuple]:
    """The parameter sets of a sweep: the cartesian product of every ``NAME=V1,V2``.

    Returns a list of ``((name, value), ...)`` tuples (one empty tuple without
    ``--set``), each validated against ``base``.
    """
    info = SOAMParams.field_info()
    axes: list[list[tuple[str, Any]]] = []
    seen: set[str] = set()
    for item in items or ():
        name, eq, values = str(item).partition("=")
        name = name.strip()
        if not eq or not name or not values.strip():
            raise BenchUsageError(f"--set {item!r}: expected NAME=VALUE or NAME=V1,V2,...")
        if name not in info:
            raise BenchUsageError(f"--set {name}: unknown parameter; the parameters are "
                                  f"{', '.join(info)}")
        if name in seen:
            raise BenchUsageError(f"--set {name}: given twice; list all values in one --set")
        seen.add(name)
        vals = [_parse_value(name, v, info[name]) for v in values.split(",") if v.strip()]
        if len(set(map(repr, vals))) != len(vals):
            raise BenchUsageError(f"--set {name}: a value is repeated")
        axes.append([(name, v) for v in vals])
    combos = [tuple(c) for c in itertools.product(*axes)]
    for c in combos:
        try:
            base.replace(**dict(c))
        except ParameterError as e:
            label = ", ".join(f"{k}={v}" for k, v in c)
            raise BenchUsageError(f"--set {label}: {e}") from None
    return combos


def parse_one_set(items: Iterable[str] | None, base: SOAMParams) -> tuple:
    """:func:`parse_sets` for a single parameter set (one value per parameter), as the
    benchmarks that compare one setting against the defaults take it."""
    combos = parse_sets(items, base)
    if len(combos) != 1:
        raise BenchUsageError("--set takes one value per parameter here")
    return combos[0]


def expand_inputs(specs: Iterable[str]) -> list[str]:
    """Files as given, folders as their supported files (sorted), shape names as they are."""
    out: list[str] = []
    seen: set[str] = set()

    def add(s: str) -> None:
        key = os.path.realpath(s) if os.path.exists(s) else s
        if key not in seen:
            seen.add(key)
            out.append(s)

    for spec in specs:
        spec = str(spec)
        p = Path(spec)
        if p.is_dir():
            files = sorted(f for f in p.iterdir() if f.is_file() and not f.name.startswith(".")
                           and f.suffix.lower() in INPUT_EXTENSIONS)
            if not files:
                raise BenchUsageError(f"{spec}: the folder holds no input file "
                                      f"({' '.join(INPUT_EXTENSIONS)})")
            for f in files:
                add(str(f))
        elif p.exists():
            if p.suffix.lower() not in INPUT_EXTENSIONS:
                raise BenchUsageError(f"{spec}: unknown format {p.suffix or '(no extension)'!r}; "
                                      f"use one of {' '.join(INPUT_EXTENSIONS)}")
            add(spec)
        elif spec in SHAPES:
            add(spec)
        else:
            raise BenchUsageError(f"{spec}: no such file or folder, and not a built-in shape "
                                  f"({', '.join(SHAPES)})")
    if not out:
        raise BenchUsageError("no inputs")
    return out


def make_jobs(inputs: list[str], seeds: list[int], psets: list[tuple], *, preset_name: str,
              max_signals: int, sampling: str = "vertices",
              open_surface: bool = False) -> list[Job]:
    combos = [(i, k, s) for i in inputs for k in range(len(psets)) for s in seeds]
    width = max(3, len(str(len(combos))))
    return [Job(index=n, id=f"{n + 1:0{width}d}", input=i,
                label=Path(i).name if i not in SHAPES or os.path.exists(i) else i,
                seed=s, preset=preset_name, overrides=psets[k], pset=k,
                max_signals=max_signals, sampling=sampling, open=open_surface)
            for n, (i, k, s) in enumerate(combos)]


# ============================================================================ executors
def _init_worker() -> None:
    # Ctrl-C is the parent's business: it stops the pool and keeps what finished.
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _dead_worker_reason(pool) -> str:
    codes = []
    try:
        for p in list(getattr(pool, "_processes", {}).values()):
            if p.exitcode not in (None, 0):
                codes.append(p.exitcode)
    except Exception:
        pass
    how = ""
    if codes:
        c = codes[0]
        how = f" (killed by signal {-c}{', likely the out-of-memory killer' if c == -9 else ''})" \
            if c < 0 else f" (exit status {c})"
    return f"the worker process running this job died{how}"


def _kill_pool(pool) -> None:
    try:
        for p in list(getattr(pool, "_processes", {}).values()):
            p.terminate()
    except Exception:
        pass
    pool.shutdown(wait=False, cancel_futures=True)


def run_local(jobs: list[Job], *, workers: int, on_result: Callable[[dict], None],
              on_tick: Callable[[int], None] | None = None,
              fn: Callable[[Job], dict] = run_job) -> None:
    """Run ``jobs`` on a local process pool; ``on_result`` gets every job's result.

    At most ``workers`` jobs are in flight, so those are the running ones.  If a
    worker dies (``BrokenProcessPool``), the pool is replaced: a job that was
    alone in flight is the culprit and fails; the jobs of a round with several
    in flight are run again one at a time, so only the culprit fails.
    """
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = mp.get_context("spawn")
    pending = deque(jobs)
    suspects: deque[Job] = deque()  # run alone, after a crash with several in flight
    inflight: dict = {}  # future -> Job
    pool = None
    try:
        while pending or suspects or inflight:
            if pool is None:
                pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                           initializer=_init_worker)
            if suspects:
                if not inflight:
                    job = suspects.popleft()
                    inflight[pool.submit(fn, job)] = job
            else:
                while pending and len(inflight) < workers:
                    job = pending.popleft()
                    inflight[pool.submit(fn, job)] = job
            done, _ = wait(list(inflight), timeout=0.5, return_when=FIRST_COMPLETED)
            crashed: list[Job] = []
            for f in done:
                job = inflight.pop(f)
                if on_tick is not None:
                    on_tick(len(inflight))
                try:
                    res = f.result()
                except BrokenProcessPool:
                    crashed.append(job)
                    continue
                except Exception as e:  # e.g. the job or its result could not be pickled
                    res = failed_result(job, f"{type(e).__name__}: {e}")
                on_result(res)
            if crashed:
                reason = _dead_worker_reason(pool)
                for f, job in list(inflight.items()):
                    try:
                        on_result(f.result())
                    except Exception:
                        crashed.append(job)
                inflight.clear()
                _kill_pool(pool)
                pool = None
                if len(crashed) == 1:
                    on_result(failed_result(crashed[0], reason))
                else:
                    suspects.extend(sorted(crashed, key=lambda j: j.index))
            if on_tick is not None:
                on_tick(len(inflight))
    except BaseException:
        if pool is not None:
            _kill_pool(pool)
            pool = None
        raise
    finally:
        if pool is not None:
            pool.shutdown(wait=True)


def run_dask(jobs: list[Job], address: str, *, on_result: Callable[[dict], None],
             on_tick: Callable[[int], None] | None = None,
             fn: Callable[[Job], dict] = run_job, connect_timeout: float | None = None) -> None:
    """Run ``jobs`` on the Dask distributed cluster whose scheduler is at ``address``."""
    try:
        import distributed
    except ImportError:
        raise BenchUsageError("--scheduler needs Dask distributed: pip install 'soam[cluster]'"
                              ) from None
    try:
        client = distributed.Client(address, timeout=f"{connect_timeout or CONNECT_TIMEOUT}s",
                                    set_as_default=False)
    except (OSError, TimeoutError, ValueError) as e:
        raise BenchUsageError(f"--scheduler {address}: cannot connect to a Dask scheduler "
                              f"({e})") from None
    futures: dict = {}
    try:
        try:
            client.wait_for_workers(1, timeout=60)
        except (TimeoutError, OSError):
            raise BenchUsageError(f"--scheduler {address}: the scheduler has no worker") from None
        threads = max(1, sum(client.nthreads().values()))
        token = os.urandom(4).hex()
        for job in jobs:
            f = client.submit(fn, job, key=f"soam-bench-{token}-{job.id}", pure=False,
                              retries=0)
            futures[f] = job
        left = len(futures)
        if on_tick is not None:
            on_tick(min(left, threads))
        for f in distributed.as_completed(list(futures), loop=client.loop):
            job = futures[f]
            if f.status == "finished":
                try:
                    res = f.result()
                except Exception as e:
                    res = failed_result(job, f"{type(e).__name__}: {e}")
            else:
                exc = f.exception() if f.status == "error" else None
                if exc is not None and type(exc).__name__ == "KilledWorker":
                    reason = ("the Dask workers running this job died (killed, e.g. out of "
                              f"memory): {exc}")
                elif exc is not None:
                    reason = f"{type(exc).__name__}: {exc}"
                else:
                    reason = f"Dask task {f.status}"
                res = failed_result(job, reason)
            f.release()
            left -= 1
            if on_tick is not None:
                on_tick(min(left, threads))
            on_result(res)
    except BaseException:
        try:
            client.cancel(list(futures), force=True)
        except Exception:
            pass
        raise
    finally:
        client.close()


# ============================================================================ progress
class Progress:
    """Jobs done / running / failed on stderr: a redrawn bar on a terminal,
    one line per finished job otherwise."""

    def __init__(self, total: int, stream=None, *, quiet: bool = False):
        self.total = total
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.quiet = quiet
        self.done = self.failed = self.running = 0
        self.t0 = time.monotonic()
        self._drawn = False

    def _bar(self) -> str:
        width = 28
        n = self.done
        full = int(width * n / max(1, self.total))
        el = _hms(time.monotonic() - self.t0)
        return (f"[{'#' * full}{'.' * (width - full)}] {n}/{self.total} done · "
                f"{self.running} running · {self.failed} failed · {el}")

    def _draw(self) -> None:
        if self.tty and not self.quiet:
            self.stream.write("\r\033[K" + self._bar())
            self.stream.flush()
            self._drawn = True

    def tick(self, running: int) -> None:
        self.running = running
        self._draw()

    def job_done(self, row: dict) -> None:
        self.done += 1
        if row["status"] != "ok":
            self.failed += 1
        if self.quiet:
            return
        line = f"[{self.done}/{self.total}] {self.running} running, {self.failed} failed | " \
               f"{row['job']} {row['input']} seed {row['seed']}"
        if len(str(row.get("params") or "")) and row.get("overrides"):
            line += f" ({row['params']})"
        line += ": " + _verdict(row)
        if self.tty:
            self.stream.write("\r\033[K" + line + "\n")
            self._draw()
        else:
            self.stream.write(line + "\n")
            self.stream.flush()

    def close(self) -> None:
        if self.tty and self._drawn:
            self.stream.write("\r\033[K" + self._bar() + "\n")
            self.stream.flush()


def _verdict(row: dict) -> str:
    if row["status"] != "ok":
        return f"{row['status'].upper()}: {row.get('reason')}"
    h = {True: "homeomorphic", False: "NOT homeomorphic", None: "no reference"}[
        row["homeomorphic"]]
    head = (f"converged after {row['first_convergence']:,} signals" if row["converged"]
            else f"NOT converged in {row['signals']:,} signals")
    loops = ""
    if row.get("boundary_loops") or row.get("ref_boundary_loops"):
        b = row.get("boundary_loops") or 0
        loops = f", {b} boundary loop{'' if b == 1 else 's'}"
    return (f"{head}, {row['units']} units, χ = {row['euler']}{loops}, {h} "
            f"({row['seconds']:.1f} s)")


def _hms(s: float) -> str:
    s = int(round(s))
    h, m = divmod(s, 3600)
    m, s = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


# ============================================================================ outputs
def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "input"


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _jsonable(o):
    import numpy as np

    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")


class Outputs:
    """Everything written in ``--out``, kept current as jobs finish."""

    def __init__(self, out: Path, jobs: list[Job], psets: list[tuple], meta: dict):
        self.out = out
        self.runs = out / "runs"
        self.jobs = jobs
        self.psets = psets
        self.meta = meta
        self.rows: dict[int, dict] = {}
        self.swept = [k for k, _ in psets[0]] if psets and psets[0] else []
        self.t0 = time.monotonic()
        self._last_write = 0.0

    def file_stem(self, job: Job) -> str:
        stem = f"{job.id}-{_safe(job.label)}"
        if len(self.psets) > 1:
            stem += f"-p{job.pset + 1}"
        return stem + f"-s{job.seed}"

    def record(self, result: dict, job: Job) -> dict:
        row = result["row"]
        if row["status"] == "ok":
            stem = self.file_stem(job)
            try:
                self.runs.mkdir(exist_ok=True)
                if result.get("ply") is not None:
                    with atomic_open(self.runs / f"{stem}.ply", "wb") as fh:
                        fh.write(result["ply"])
                    row["mesh"] = f"runs/{stem}.ply"
                from ._bench_plot import write_units_chart

                title = (f"{job.label}, seed {job.seed}"
                         + (f", {job.params_label}" if job.overrides else "")
                         + (" — converged" if row["converged"] else " — not converged"))
                write_units_chart(self.runs / f"{stem}.png", result["history"], title=title,
                                  first_convergence=row["first_convergence"])
                row["chart"] = f"runs/{stem}.png"
            except Exception as e:  # a full disk or a plotting bug must not stop the bench
                row["reason"] = f"could not write the job's files: {type(e).__name__}: {e}"
        self.rows[job.index] = row
        self.write(final=False)
        return row

    # -------------------------------------------------------------- tables
    def sorted_rows(self) -> list[dict]:
        return [self.rows[i] for i in sorted(self.rows)]

    def write(self, *, final: bool, interrupted: bool = False) -> None:
        now = time.monotonic()
        if not final and now - self._last_write < 2.0:
            return
        self._last_write = now
        rows = self.sorted_rows()
        if final:
            for job in self.jobs:
                if job.index not in self.rows:
                    r = failed_result(job, "not finished: the bench was interrupted",
                                      status="cancelled")["row"]
                    rows.append(r)
            rows.sort(key=lambda r: r["job"])
        self.write_csv(rows)
        self.write_json(rows, final=final, interrupted=interrupted)
        atomic_write_text(self.out / "summary.md",
                          summary_markdown(rows, self.psets, self.meta,
                                           wall=now - self.t0, final=final,
                                           interrupted=interrupted))

    def write_csv(self, rows: list[dict]) -> None:
        cols = list(CSV_COLUMNS)
        at = cols.index("params") + 1
        cols[at:at] = self.swept
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            ov = r.get("overrides") or {}
            w.writerow([_cell(ov.get(c) if c in self.swept else r.get(c)) for c in cols])
        atomic_write_text(self.out / "results.csv", buf.getvalue())

    def write_json(self, rows: list[dict], *, final: bool, interrupted: bool) -> None:
        doc = dict(self.meta)
        doc.update(complete=final and not interrupted, interrupted=interrupted,
                   wall_seconds=round(time.monotonic() - self.t0, 3),
                   parameter_sets=[dict(p) for p in self.psets], jobs=rows)
        atomic_write_text(self.out / "results.json",
                          json.dumps(doc, indent=1, default=_jsonable, ensure_ascii=False)
                          + "\n")


def _median(vals) -> float | None:
    vals = [v for v in vals if v is not None]
    return statistics.median(vals) if vals else None


def _fmt_int(v) -> str:
    return "–" if v is None else f"{int(round(v)):,}"


def summary_markdown(rows: list[dict], psets: list[tuple], meta: dict, *, wall: float,
                     final: bool = True, interrupted: bool = False) -> str:
    """The paper-style report: one table per parameter set, a row per input."""
    L: list[str] = ["# SOAM bench", ""]
    seeds = meta.get("seeds", [])
    finished = [r for r in rows if r["status"] != "cancelled"]
    L.append(f"{meta.get('n_inputs', '?')} inputs × {len(psets)} parameter set"
             f"{'s' if len(psets) != 1 else ''} × {len(seeds)} seed{'s' if len(seeds) != 1 else ''} "
             f"({', '.join(map(str, seeds))}) = {meta.get('n_jobs', len(rows))} jobs; preset "
             f"`{meta.get('preset')}`, at most {meta.get('max_signals', 0):,} signals per run, "
             f"{meta.get('executor', '')}. Wall time {_hms(wall)}.")
    if interrupted:
        L += ["", f"**Interrupted:** {len(finished)} of {len(rows)} jobs finished; the others "
                  "are listed as cancelled."]
    elif not final:
        L += ["", f"*In progress: {len(finished)} of {meta.get('n_jobs', '?')} jobs finished.*"]
    L.append("")
    for k, ps in enumerate(psets):
        sub = [r for r in rows if r.get("pset", 0) == k]
        if len(psets) > 1:
            L += [f"## Parameter set p{k + 1}: "
                  f"{', '.join(f'{a} = {_fmt_value(b)}' for a, b in ps) or 'preset'}", ""]
        L += _input_table(sub)
        L.append("")
    # overall
    L += ["## Overall", ""]
    for k, ps in enumerate(psets):
        sub = [r for r in rows if r.get("pset", 0) == k and r["status"] != "cancelled"]
        with_ref = [r for r in sub if r["status"] != "ok" or r["homeomorphic"] is not None]
        h = sum(1 for r in with_ref if r["homeomorphic"])
        conv = sum(1 for r in sub if r["converged"])
        failed = sum(1 for r in sub if r["status"] == "failed")
        pre = (f"p{k + 1} ({', '.join(f'{a} = {_fmt_value(b)}' for a, b in ps)}): "
               if len(psets) > 1
               else "")
        rate = f"{100 * h / len(with_ref):.1f} %" if with_ref else "n/a"
        line = (f"- {pre}**homeomorphic in {h} of {len(with_ref)} runs ({rate})**; "
                f"converged in {conv} of {len(sub)}")
        if failed:
            line += f"; {failed} failed"
        if len(with_ref) != len(sub):
            line += f"; {len(sub) - len(with_ref)} runs have no reference topology"
        L.append(line)
    L += ["", "Homeomorphic: converged, every component a surface, and the same χ, "
              "orientability and number of boundary loops (loops) per component as the input "
              "([P09] §V). Median signals: to first convergence, over converged runs; "
              "median units: final, over converged runs. A failed run counts as not "
              "homeomorphic.", ""]
    bad = [r for r in rows if r["status"] == "failed"]
    if bad:
        L += ["## Failed jobs", "", "| job | input | seed | reason |", "|---|---|---:|---|"]
        for r in bad:
            reason = str(r.get("reason") or "").replace("|", "\\|").replace("\n", " ")
            L.append(f"| {r['job']} | {r['input']} | {r['seed']} | {reason} |")
        L.append("")
    wrong = [r for r in rows if r["status"] == "ok" and r["converged"]
             and r["homeomorphic"] is False]
    if wrong:
        L += ["## Converged but not homeomorphic", "", "| job | input | seed | χ | loops | "
              "orientable | input χ | input loops | input orientable |",
              "|---|---|---:|---:|---:|---|---:|---:|---|"]
        for r in wrong:
            L.append(f"| {r['job']} | {r['input']} | {r['seed']} | {r['euler']} | "
                     f"{r.get('boundary_loops')} | {_fmt_value(r['orientable'])} | "
                     f"{r['ref_euler']} | {r.get('ref_boundary_loops')} | "
                     f"{_fmt_value(r['ref_orientable'])} |")
        L.append("")
    nc = [r for r in rows if r["status"] == "ok" and not r["converged"]]
    if nc:
        L += ["## Runs that did not converge", "", "| job | input | seed | signals | units | "
              "symptom |", "|---|---|---:|---:|---:|---|"]
        for r in nc:
            expl = ((r.get("diagnosis") or {}).get("explanation") or "").replace("|", "\\|")
            L.append(f"| {r['job']} | {r['input']} | {r['seed']} | {_fmt_int(r['signals'])} | "
                     f"{r['units']} | {r.get('symptom') or ''}: {expl} |")
        L.append("")
    return "\n".join(L)


def _input_table(rows: list[dict]) -> list[str]:
    L = ["| input | vertices | genus | χ | loops | converged | homeomorphic | median signals | "
         "median units | median s |",
         "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    groups: dict[str, list[dict]] = {}
    for r in rows:
        groups.setdefault(r["path"], []).append(r)
    labels = [g[0]["input"] for g in groups.values()]
    for path, g in groups.items():
        name = g[0]["input"] if labels.count(g[0]["input"]) == 1 else path
        done = [r for r in g if r["status"] != "cancelled"]
        ok = [r for r in done if r["status"] == "ok"]
        conv = [r for r in ok if r["converged"]]
        ref = next((r for r in g if r["ref_euler"] is not None), None)
        vert = next((r["vertices"] for r in g if r["vertices"] is not None), None)
        genus = "–" if ref is None or ref["ref_genus"] is None else str(ref["ref_genus"])
        chi = "–" if ref is None else str(ref["ref_euler"])
        loops = "–" if ref is None or ref.get("ref_boundary_loops") is None else str(
            ref["ref_boundary_loops"])
        hs = [r for r in done if r["status"] != "ok" or r["homeomorphic"] is not None]
        h = f"{sum(1 for r in hs if r['homeomorphic'])}/{len(hs)}" if hs else "n/a"
        extra = []
        if any(r.get("expect_manifold") is False for r in g):
            extra.append("not a manifold in its space: not expected to converge")
        nfail = len(done) - len(ok)
        if nfail:
            extra.append(f"{nfail} failed")
        if len(done) < len(g):
            extra.append(f"{len(g) - len(done)} not run")
        med_s = _median(r["seconds"] for r in conv)
        L.append(f"| {name}{' (' + ', '.join(extra) + ')' if extra else ''} | "
                 f"{'sampled' if vert is None and ok else _fmt_int(vert)} | {genus} | {chi} | "
                 f"{loops} | "
                 f"{len(conv)}/{len(done)} | {h} | "
                 f"{_fmt_int(_median(r['first_convergence'] for r in conv))} | "
                 f"{_fmt_int(_median(r['units'] for r in conv))} | "
                 f"{'–' if med_s is None else f'{med_s:.1f}'} |")
    return L


# ============================================================================ CLI
def _cpu_count() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _count(text: str) -> int:
    """An integer, also written as 3e6 or 3_000_000."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not v.is_integer():
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number")
    return int(v)


def add_arguments(p: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Define ``soam bench``'s options on ``p`` (a subparser)."""
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="mesh or point-cloud files, folders of them (every file with a "
                        f"supported extension, sorted), or built-in shapes ({', '.join(SHAPES)})")
    p.add_argument("--seeds", default="3", metavar="N|S1,S2,...",
                   help="number of seeds (0 .. N-1) or an explicit list (default: 3)")
    p.add_argument("--preset", default="default", choices=list(PRESETS),
                   help="parameter preset the --set values change (default: default)")
    p.add_argument("--set", dest="sets", action="append", default=[],
                   metavar="NAME=V1[,V2...]",
                   help="set a parameter; several values sweep it, several --set options "
                        "sweep their cartesian product (dim defaults to each input's own)")
    p.add_argument("--noise", default=None, metavar="S1[,S2...]",
                   help="Gaussian noise on the signals, standard deviation in working units "
                        "of the 256 box ([P09] §V.D); several values sweep it (the same as "
                        "--set noise=S1,S2)")
    p.add_argument("--max-signals", type=_count, default=3_000_000, metavar="N",
                   help="signal budget per run (default: 3,000,000)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help=f"local worker processes (default: all cores, here {_cpu_count()})")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the jobs on the Dask distributed cluster at ADDRESS "
                        "(e.g. tcp://host:8786) instead of locally; its workers must have "
                        "soam installed and see the input files")
    p.add_argument("--out", default="bench_out", metavar="DIR",
                   help="output folder (created; default: bench_out)")
    p.add_argument("--sampling", default="vertices", choices=SAMPLINGS,
                   help="draw mesh vertices (the paper's protocol), points on the faces, or "
                        "the vertices as a bare point cloud (no faces, no normals)")
    p.add_argument("--open", action="store_true",
                   help="the inputs are surfaces with boundary: BOUNDARY units are a "
                        "legitimate end state (for point clouds; meshes with boundary edges "
                        "and the open built-in shapes are recognised without it)")
    p.add_argument("--strict", action="store_true",
                   help="exit with status 1 also if a run did not converge or is not "
                        "homeomorphic to its input")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def _err(msg: str) -> None:
    print(f"soam bench: error: {msg}", file=sys.stderr)


def main(args: argparse.Namespace) -> int:
    """Run the bench described by ``args`` (from :func:`add_arguments`); the exit status."""
    t_start = time.monotonic()
    try:
        if args.max_signals < 1:
            raise BenchUsageError("--max-signals must be at least 1")
        if args.workers is not None and args.workers < 1:
            raise BenchUsageError("--workers must be at least 1")
        if args.scheduler and args.workers is not None:
            raise BenchUsageError("--workers is for the local pool; a Dask cluster has its own")
        seeds = parse_seeds(args.seeds)
        base = preset(args.preset)
        sets = list(args.sets)
        if getattr(args, "noise", None) is not None:  # --noise S is --set noise=S
            sets.append(f"noise={args.noise}")
        psets = parse_sets(sets, base)
        inputs = expand_inputs(args.inputs)
        out = Path(args.out)
        try:
            out.mkdir(parents=True, exist_ok=True)
            (out / "runs").mkdir(exist_ok=True)
        except OSError as e:
            raise BenchUsageError(f"--out {out}: cannot create the folder ({e.strerror})"
                                  ) from None
        if not os.access(out, os.W_OK):
            raise BenchUsageError(f"--out {out}: not writable")
    except (BenchUsageError, ParameterError) as e:
        _err(str(e))
        return EXIT_USAGE

    jobs = make_jobs(inputs, seeds, psets, preset_name=args.preset,
                     max_signals=args.max_signals, sampling=args.sampling,
                     open_surface=bool(getattr(args, "open", False)))
    workers = min(args.workers or _cpu_count(), len(jobs))
    executor = (f"Dask cluster at {args.scheduler}" if args.scheduler
                else f"{workers} local worker process{'es' if workers != 1 else ''}")
    from . import __version__

    argv = getattr(args, "argv", None)
    command = (shlex.join(["soam", "bench", *map(str, argv)]) if argv is not None
               else shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]]))
    meta = {"soam_version": __version__, "command": command,
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "preset": args.preset,
            "max_signals": args.max_signals, "sampling": args.sampling, "seeds": seeds,
            "open": bool(getattr(args, "open", False)),
            "n_inputs": len(inputs), "n_jobs": len(jobs), "executor": executor}
    outputs = Outputs(out, jobs, psets, meta)
    by_index = {j.index: j for j in jobs}
    progress = Progress(len(jobs), quiet=getattr(args, "quiet", False))
    if not progress.quiet:
        print(f"soam bench: {len(jobs)} job{'s' if len(jobs) != 1 else ''} on {executor} → {out}",
              file=sys.stderr)

    def on_result(res: dict) -> None:
        job = by_index[_index_of(res["row"], jobs)]
        row = outputs.record(res, job)
        progress.job_done(row)

    interrupted = False
    try:
        if args.scheduler:
            run_dask(jobs, args.scheduler, on_result=on_result, on_tick=progress.tick)
        else:
            run_local(jobs, workers=workers, on_result=on_result, on_tick=progress.tick)
    except BenchUsageError as e:
        progress.close()
        _err(str(e))
        return EXIT_USAGE
    except KeyboardInterrupt:
        interrupted = True
    progress.close()
    try:
        outputs.write(final=True, interrupted=interrupted)
    except (OSError, ExportError) as e:
        _err(f"cannot write the results: {e}")
        return EXIT_FAILED
    rows = outputs.sorted_rows()
    failed = sum(1 for r in rows if r["status"] == "failed")
    conv = sum(1 for r in rows if r["status"] == "ok" and r["converged"])
    homeo = sum(1 for r in rows if r["homeomorphic"])
    msg = (f"{len(rows)} of {len(jobs)} jobs finished in {_hms(time.monotonic() - t_start)}: "
           f"{conv} converged, {homeo} homeomorphic, {failed} failed; see {out / 'summary.md'}")
    if interrupted:
        print(f"soam bench: interrupted; {msg}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(msg)
    if failed:
        return EXIT_FAILED
    if args.strict and any(r["status"] == "ok" and not (r["converged"] and
                                                         r["homeomorphic"] is not False)
                           for r in rows):
        return EXIT_FAILED
    return EXIT_OK


def _index_of(row: dict, jobs: list[Job]) -> int:
    return int(row["job"]) - 1


def _cli(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="soam bench", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    argv = sys.argv[1:] if argv is None else argv
    args = parser.parse_args(argv)
    args.argv = argv
    return main(args)


if __name__ == "__main__":
    from soam_core import bench as _bench  # so that workers unpickle soam_core.bench.run_job

    sys.exit(_bench._cli())
