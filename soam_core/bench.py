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
import os
import shlex
import sys
import time
from pathlib import Path

from .export import ExportError
from .io import SAMPLINGS
from .params import PRESETS, ParameterError, preset
from .sources import SHAPES

# the parts, each a module of its own; their public names are this module's
from ._bench_args import (BenchUsageError, expand_inputs, make_jobs, parse_one_set,  # noqa: F401
                          parse_seeds, parse_sets)
from ._bench_jobs import (CSV_COLUMNS, DETERMINISTIC_COLUMNS, Job, failed_result,  # noqa: F401
                          run_job)
from ._bench_pool import CONNECT_TIMEOUT, run_dask, run_local  # noqa: F401
from ._bench_report import Outputs, Progress, _hms

__all__ = ["add_arguments", "main", "Job", "run_job", "expand_inputs", "parse_sets",
           "parse_one_set",
           "parse_seeds", "make_jobs", "run_local", "run_dask", "BenchUsageError",
           "CSV_COLUMNS", "DETERMINISTIC_COLUMNS"]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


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
            run_dask(jobs, args.scheduler, on_result=on_result, on_tick=progress.tick,
                     connect_timeout=CONNECT_TIMEOUT)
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
    from soam_core import bench as _bench  # the package's module, not __main__

    sys.exit(_bench._cli())
