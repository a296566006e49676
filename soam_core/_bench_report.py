"""soam bench's progress line and its outputs: results.csv, the runs' charts and meshes,
summary.md.  Split from :mod:`soam_core.bench`, which re-exports these names.
"""

from __future__ import annotations

import csv
import io
import json
import re
import statistics
import sys
import time
from pathlib import Path

from .export import atomic_open, atomic_write_text, json_default
from ._bench_jobs import CSV_COLUMNS, Job, _fmt_value, failed_result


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
                          json.dumps(doc, indent=1, default=json_default, ensure_ascii=False)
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
