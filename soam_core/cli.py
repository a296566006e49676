"""The ``soam`` command line: headless runs, the built-in shapes, batch benchmarks.

    soam run INPUT [--dim 1|2] [--preset NAME] [--seed N] [--noise SIGMA] [--max-signals N]
                   [--sampling vertices|surface|cloud] [--open] [--out FILE] [--report FILE.json]
    soam track INPUT... | --morph NAME [--signals-per-frame N] [--out DIR]
    soam shapes
    soam bench INPUTS... (see ``soam bench --help``)

Exit status of ``run``: 0 converged, 1 the signal budget ran out first,
2 bad input or bad usage, 130 interrupted (SIGINT/SIGTERM: the network so far
is still evaluated and written, and checkpointed with ``--checkpoint``).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time
from pathlib import Path

from .export import ExportError, atomic_write_text
from .io import SAMPLINGS, InputError, check_dim, load_input
from .params import PRESETS, ParameterError, SOAMParams, preset
from .sources import SHAPES
from .states import STATE_NAMES
from .tracking import FOLLOW

EXIT_CONVERGED, EXIT_BUDGET, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
DEFAULT_MAX_SIGNALS = 5_000_000
DEFAULT_CHECKPOINT_EVERY = 10_000_000


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line and status 2, as for bad input
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _build_params(args, dim_hint: int) -> SOAMParams:
    from .bench import BenchUsageError, parse_one_set

    base = SOAMParams.from_json(args.params) if args.params else preset(args.preset)
    try:
        changes = dict(parse_one_set(args.set, base,
                                     where="for a run (sweeps are for soam bench)"))
    except BenchUsageError as e:
        raise ParameterError(str(e)) from None
    changes.setdefault("dim", args.dim or dim_hint)
    return base.replace(**changes)


class _Progress:
    """A one-line progress display on a terminal (nothing when not a TTY)."""

    SHORT = ("act", "hab", "con", "half", "disk", "bnd", "patch", "sing")

    def __init__(self, stream=sys.stderr, every: float = 0.25):
        self.stream = stream
        self.tty = stream.isatty()
        self.every = every
        self.last = 0.0

    def _due(self) -> bool:
        """On a terminal, and at least ``every`` seconds since the last line."""
        if not self.tty:
            return False
        now = time.perf_counter()
        if now - self.last < self.every:
            return False
        self.last = now
        return True

    def _line(self, model) -> str:
        c = model.counts_
        states = " ".join(f"{n}:{int(c[i])}" for i, n in enumerate(self.SHORT) if c[i])
        return f"{model.n_signals_:>11,} signals  {model.n_units_:>6} units  {states}"

    def __call__(self, model, elapsed):
        if not self._due():
            return
        rate = model.n_signals_ / elapsed if elapsed > 0 else 0
        self.stream.write(f"\r\033[K{self._line(model)}  {rate / 1000:,.0f}k signals/s")
        self.stream.flush()

    def close(self):
        if self.tty and self.last:
            self.stream.write("\r\033[K")
            self.stream.flush()


class _Interrupts:
    """SIGINT and SIGTERM during a run: the first asks the run to stop after its batch
    (it then saves what it has); later ones are noted and deferred, so no write is cut."""

    def __init__(self, stream=None, *, process: bool = False):
        self.stream = stream or sys.stderr
        self.count = 0
        self._old = {}
        #: the whole process is this command (``soam ...``): once interrupted it is about
        #: to exit, and a signal after the save must not kill it with a traceback or
        #: without its exit status, so the deferring handlers stay until it exits
        self.process = process

    def __call__(self) -> bool:  # the run's stop() test
        return self.count > 0

    def _handle(self, signum, frame):
        self.count += 1
        clear = "\r\033[K" if self.stream.isatty() else ""
        if self.count == 1:
            self.stream.write(f"{clear}soam: interrupted: stopping after this batch and "
                              "saving the result\n")
        elif self.count == 2:
            self.stream.write(f"{clear}soam: still saving the result; it stops when done\n")
        self.stream.flush()

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        if not (self.process and self.count):
            for sig, old in self._old.items():
                signal.signal(sig, old)
        self._old = {}
        return False


def _resume(args):
    """The run state a ``--resume`` checkpoint holds, with the command line's additions."""
    from .checkpoint import load_checkpoint

    state, header = load_checkpoint(args.resume, input_override=args.input)
    ident = header["input"]
    fixed = []
    if args.params or args.set or args.preset != "default":
        fixed.append("--preset/--params/--set")
    if args.seed is not None and args.seed != state.seed:  # given, and not the run's own
        fixed.append(f"--seed (the checkpoint's run has seed {state.seed})")
    if args.sampling not in ("vertices", ident.get("sampling")):
        fixed.append("--sampling")
    if args.dim not in (None, state.params.dim):
        fixed.append("--dim")
    if fixed:
        raise ParameterError(f"{args.resume}: {', '.join(fixed)} cannot change a checkpointed "
                             "run (--resume takes its settings from the checkpoint)")
    if args.input and ident.get("kind") == "file":
        ident = dict(ident, path=str(Path(args.input).resolve()))
    if args.max_signals is not None:
        state.max_signals = args.max_signals
    extra = header.get("extra", {})
    args.out = args.out or extra.get("out")
    args.report = args.report or extra.get("report")
    args.checkpoint = args.checkpoint or str(args.resume)
    args.checkpoint_every = args.checkpoint_every or extra.get("checkpoint_every")
    return state, ident


def cmd_run(args) -> int:
    from .checkpoint import input_identity, save_checkpoint
    from .runner import advance, finish_run, start_run

    if args.noise is not None:  # --noise S is --set noise=S
        args.set = [*(args.set or []), f"noise={args.noise!r}"]
    if args.resume:
        state, ident = _resume(args)
    else:
        if not args.input:
            raise ParameterError("run: give INPUT (a file or a built-in shape), or --resume "
                                 "CHECKPOINT")
        # the local feature size estimate is costly on big meshes: only when asked for
        want_lfs = _build_params(args, 2).lfs_factor > 0
        source = load_input(args.input, sampling=args.sampling, dim=args.dim, lfs=want_lfs)
        params = _build_params(args, source.dim_hint)
        check_dim(source, params.dim, args.input)
        ident = None
        if args.checkpoint:
            ident = input_identity(args.input, sampling=args.sampling, dim=args.dim,
                                   lfs=want_lfs)
        max_signals = DEFAULT_MAX_SIGNALS if args.max_signals is None else args.max_signals
        state = start_run(source, params, seed=0 if args.seed is None else args.seed,
                          max_signals=max_signals,
                          has_boundary=True if args.open else None)
    every = args.checkpoint_every or DEFAULT_CHECKPOINT_EVERY
    if every < 1:
        raise ParameterError(f"--checkpoint-every: must be at least 1, got {every}")
    extra = {"out": args.out and str(Path(args.out).resolve()),
             "report": args.report and str(Path(args.report).resolve()),
             "checkpoint_every": every}
    if args.checkpoint and not Path(args.checkpoint).resolve().parent.is_dir():
        raise ExportError(f"{args.checkpoint}: folder {Path(args.checkpoint).parent} does not "
                          "exist")
    saved = [state.signals]  # signals at the last checkpoint written (or resumed from)
    failed = []  # a checkpoint that could not be written: the run goes on, and says so

    def checkpoint(st, force=False):
        if args.checkpoint and (force or st.signals >= (saved[0] // every + 1) * every) \
                and (st.signals != saved[0] or not Path(args.checkpoint).exists()):
            try:
                save_checkpoint(args.checkpoint, st, ident, extra)
            except ExportError as e:
                print(f"soam: warning: checkpoint not written: {e}", file=sys.stderr)
                failed.append(e)
                return
            failed.clear()
            saved[0] = st.signals

    progress = _Progress()
    with _Interrupts(process=getattr(args, "whole_process", False)) as interrupts:
        try:
            advance(state, progress=progress, stop=interrupts, after_batch=checkpoint)
        finally:
            progress.close()
        if state.signals == 0:  # stopped before the first batch: nothing to keep
            print("soam: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        checkpoint(state, force=True)  # at the end, and on an interrupt
        result = finish_run(state)
        report = result.report()
        if args.out:
            result.save_network(args.out)
            report["output"] = str(args.out)
        if args.checkpoint:
            report["checkpoint"] = str(args.checkpoint)
        if args.report:
            atomic_write_text(args.report, json.dumps(report, indent=2) + "\n")
        print(result.verdict())
        caps = report["input"].get("caps") or {}
        if caps.get("points"):
            n = caps["loops"]
            print(f"  filled: {n} flat face{'' if n == 1 else 's'} the cloud left unsampled "
                  f"({caps['points']:,} points; --open keeps a cloud's loops open)")
        crust = report["input"].get("crust") or {}
        if "none" in crust:
            print(f"  normals: as fitted; no crust of the cloud ({crust['none']})")
        elif crust:
            print(f"  normals: {crust['crust_normals']:,} of {crust['points']:,} "
                  f"from the cloud's Delaunay crust, the rest as fitted "
                  f"(--set cloud_normals=estimate: all as fitted)")
        if not result.converged and result.diagnosis:
            d = result.diagnosis
            print(f"  diagnosis: {d['explanation']} ({d['where']['units']} units, around "
                  f"{d['where']['centroid']})")
            if d.get("remedy"):
                print(f"  try: {d['remedy']}")
        if result.interrupted and args.checkpoint:
            print(f"  continue with: soam run --resume {args.checkpoint}")
        sys.stdout.flush()
    if failed:  # the last checkpoint failed: the result is written, the checkpoint is not
        raise failed[-1]
    if interrupts.count:
        return EXIT_INTERRUPTED
    return EXIT_CONVERGED if result.converged else EXIT_BUDGET


def _track_source(args):
    from .tracking import MORPHS, load_sequence, make_morph

    inputs = list(args.input or [])
    if args.morph is None:
        if not inputs:
            raise ParameterError("track: give INPUT... (a folder, a glob or files: the frames) "
                                 f"or --morph NAME ({', '.join(MORPHS)})")
        want_lfs = _build_params(args, 2).lfs_factor > 0
        return load_sequence(inputs, sampling=args.sampling, dim=args.dim, lfs=want_lfs)
    if args.morph not in MORPHS:
        raise ParameterError(f"--morph: unknown morph {args.morph!r}; use one of "
                             f"{', '.join(MORPHS)}")
    if MORPHS[args.morph].needs_input:
        if len(inputs) != 1:
            raise ParameterError(f"--morph {args.morph}: give exactly one INPUT to move "
                                 f"(got {len(inputs)})")
        want_lfs = _build_params(args, 2).lfs_factor > 0
        base = load_input(inputs[0], sampling=args.sampling, dim=args.dim, lfs=want_lfs)
        return make_morph(args.morph, base, frames=args.frames, step=args.step, turn=args.turn)
    if inputs:
        raise ParameterError(f"--morph {args.morph}: takes no INPUT (it makes its own frames)")
    return make_morph(args.morph, frames=args.frames)


class _TrackProgress(_Progress):
    def __init__(self, n_frames, stream=sys.stderr):
        super().__init__(stream)
        self.n_frames = n_frames

    def __call__(self, model, elapsed, frame, info):
        if not self._due():
            return
        done = "" if info["first"] is None else f"  re-converged after {info['first']:,}"
        self.stream.write(f"\r\033[Kframe {frame + 1}/{self.n_frames}{done}  "
                          f"{self._line(model)}")
        self.stream.flush()


TRACK_COLUMNS = ("frame", "name", "time", "start", "signals", "reconverged", "readout_at",
                 "stable", "units", "euler", "orientable", "components", "genus", "ref_euler",
                 "ref_orientable", "ref_components", "ref_genus", "homeomorphic",
                 "unvisited_at_change", "cleared", "reaped", "lag_median", "lag_max", "settled",
                 "gap", "followed")


def _table_csv(rows) -> str:
    import csv
    import io

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=TRACK_COLUMNS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: "" if r.get(k) is None else r[k] for k in TRACK_COLUMNS})
    return buf.getvalue()


#: what a soam track checkpoint keeps of the command line: the frames and the settings
_TRACK_KEPT = ("input", "morph", "frames", "step", "turn", "sampling", "dim",
               "signals_per_frame", "first_frame_signals", "reaper", "follow", "seed")


def _track_files(args) -> list[dict]:
    """The identity (path, size, SHA-256; a shape by name) of every input a track run
    reads, so that a resumed run can tell the frames changed."""
    from .checkpoint import input_identity
    from .tracking import _sequence_paths

    if args.morph is None:
        specs = [str(p) for p in _sequence_paths(list(args.input or []))]
    else:
        specs = list(args.input or [])
    return [input_identity(sp, sampling=args.sampling, dim=args.dim) for sp in specs]


def _resume_track(args):
    """(source, params, resume) from a ``soam track --resume`` checkpoint."""
    from .checkpoint import CheckpointError, read_checkpoint, restore_run
    from .tracking import FrameReadout

    path = args.resume
    header, arrays = read_checkpoint(path)
    t = header.get("extra", {}).get("track")
    if not isinstance(t, dict):
        raise CheckpointError(f"{path}: not a soam track checkpoint (one of soam run continues "
                              "with soam run --resume)")
    if args.input or args.morph or args.params or args.set or args.preset != "default":
        raise ParameterError(f"{path}: --resume takes the frames and the parameters from the "
                             "checkpoint (give no INPUT, --morph, --preset, --params or --set)")
    given_seed = args.seed
    try:
        for k in _TRACK_KEPT:
            setattr(args, k, t["args"][k])
        params = SOAMParams.from_dict(t["params"])
        rows = [FrameReadout(**r) for r in t["rows"]]
        next_frame, saved = int(t["next_frame"]), t["files"]
    except (KeyError, TypeError, ValueError) as e:
        raise CheckpointError(f"{path}: inconsistent track checkpoint ({e})") from None
    if given_seed is not None and given_seed != args.seed:
        raise ParameterError(f"{path}: --seed cannot change a checkpointed run (the "
                             f"checkpoint's run has seed {args.seed})")
    try:
        now = _track_files(args)
    except (OSError, InputError) as e:
        raise CheckpointError(f"{path}: the run's frames cannot be read: {e}") from None
    for a, b in zip(now, saved):
        if a.get("kind") == "file" and (a["size"], a["sha256"]) != (b.get("size"),
                                                                     b.get("sha256")):
            raise CheckpointError(f"{path}: the frame file {a['path']} changed since the "
                                  "checkpoint was written (SHA-256 differs); resume needs the "
                                  "same frames")
    if len(now) != len(saved):
        raise CheckpointError(f"{path}: the run had {len(saved)} frame files, there are now "
                              f"{len(now)}")
    source = _track_source(args)
    if len(source) < next_frame:
        raise CheckpointError(f"{path}: the run was at frame {next_frame + 1}, but there are "
                              f"{len(source)} frames")
    state = restore_run(path, header, arrays, source=source)
    args.out = args.out or t.get("out")
    args.checkpoint = args.checkpoint or str(path)
    return source, params, (state, rows, next_frame)


def cmd_track(args) -> int:
    from .checkpoint import save_checkpoint
    from .tracking import track

    if args.signals_per_frame < 1:
        raise ParameterError(f"--signals-per-frame: must be at least 1, got "
                             f"{args.signals_per_frame}")
    if not 0.0 <= args.follow <= 1.0:
        raise ParameterError(f"--follow: a learning rate in [0, 1], got {args.follow:g}")
    if args.first_frame_signals is not None and args.first_frame_signals < 1:
        raise ParameterError(f"--first-frame-signals: must be at least 1, got "
                             f"{args.first_frame_signals}")
    resume = None
    if args.resume:
        source, params, resume = _resume_track(args)
    out = Path(args.out) if args.out else None
    if out is not None:
        if out.exists() and not out.is_dir():
            raise ExportError(f"{out}: exists and is not a folder")
        if not out.parent.is_dir():
            raise ExportError(f"{out}: folder {out.parent} does not exist")
    if args.checkpoint and not Path(args.checkpoint).resolve().parent.is_dir():
        raise ExportError(f"{args.checkpoint}: folder {Path(args.checkpoint).parent} does not "
                          "exist")
    if resume is None:
        if args.seed is None:
            args.seed = 0
        source = _track_source(args)
        params = _build_params(args, source.dim_hint)
        check_dim(source, params.dim, source.name)
    files = _track_files(args) if args.checkpoint else []
    saved = [resume[2] if resume else 0]  # the frame a checkpoint would resume at

    def checkpoint(state, rows, next_frame):
        """Between two frames: the whole run, to be continued exactly (--resume)."""
        if not args.checkpoint:
            return
        extra = {"track": {"args": {k: getattr(args, k) for k in _TRACK_KEPT},
                           "files": files, "params": params.to_dict(),
                           "rows": [dict(r.__dict__) for r in rows], "next_frame": next_frame,
                           "out": str(out) if out is not None else None}}
        try:
            save_checkpoint(args.checkpoint, state, {"kind": "track", "spec": source.name},
                            extra)
            saved[0] = next_frame
        except (OSError, ExportError) as e:
            print(f"soam: warning: checkpoint not written: {e}", file=sys.stderr)

    progress = _TrackProgress(len(source))
    first = DEFAULT_MAX_SIGNALS if args.first_frame_signals is None else args.first_frame_signals
    with _Interrupts(process=getattr(args, "whole_process", False)) as interrupts:
        try:
            res = track(source, params, seed=args.seed, signals_per_frame=args.signals_per_frame,
                        first_frame_signals=first, reaper=args.reaper, follow=args.follow,
                        progress=progress, stop=interrupts, after_frame=checkpoint,
                        resume=resume)
        finally:
            progress.close()
        if not res.frames:
            print("soam: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        rows = res.table()
        print(f"{'frame':>5} {'ref χ':>5} {'ref comp':>8} {'re-converged':>12} {'units':>6} "
              f"{'χ':>4} {'comp':>4} {'orient':>6} {'lag':>5}  homeomorphic")
        for r in rows:
            rc = "-" if r["reconverged"] is None else f"{r['reconverged']:,}"
            h = {True: "yes", False: "NO", None: "n/a"}[r["homeomorphic"]]
            print(f"{r['frame']:>5} {str(r['ref_euler']):>5} {str(r['ref_components']):>8} "
                  f"{rc:>12} {r['units']:>6} {r['euler']:>4} {r['components']:>4} "
                  f"{'yes' if r['orientable'] else 'no':>6} {r['lag_median']:>5.1f}  {h}"
                  + ("" if r["stable"] else "  (not stable)"))
        n_ok = sum(r["reconverged"] is not None for r in rows)
        n_h = sum(bool(r["homeomorphic"]) for r in rows)
        if out is not None:
            try:
                out.mkdir(exist_ok=True)
            except OSError as e:
                raise ExportError(f"{out}: cannot create the folder ({e.strerror})") from None
            report = res.report()
            res.final.save_network(out / "network.ply")
            report["output"] = str(out / "network.ply")
            atomic_write_text(out / "frames.csv", _table_csv(rows))
            atomic_write_text(out / "frames.json", json.dumps(report, indent=2) + "\n")
        print(f"{source.name}: re-converged in {n_ok} of {len(source)} frames, homeomorphic to "
              f"the frame in {n_h}; {res.final.snapshot.signals:,} signals, "
              f"{res.final.snapshot.n_units} units at the end"
              + (f"; written to {out}" if out is not None else ""))
        sys.stdout.flush()
    if interrupts.count:
        if args.checkpoint and Path(args.checkpoint).exists():
            print(f"  continue with: soam track --resume {args.checkpoint} (from frame "
                  f"{saved[0] + 1}, the last frame that ran to its end being saved)")
        return EXIT_INTERRUPTED
    return EXIT_CONVERGED if res.all_reconverged else EXIT_BUDGET


def cmd_shapes(args) -> int:
    width = max(map(len, SHAPES))
    for name, spec in SHAPES.items():
        kind = "curve" if spec.dim == 1 else ("open surface" if any(
            len(x) > 2 and x[2] for x in spec.reference) else "surface")
        print(f"{name:<{width}}  {kind:<12}  R^{spec.ambient}  {spec.description}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="soam", description="Self-Organizing Adaptive Map: reconstruct curves "
                "and surfaces from point samples, and verify the result's topology.")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    r = sub.add_parser("run", help="grow a SOAM on one input until it converges",
                       description="Grow a SOAM on INPUT (a mesh, a point cloud, or a built-in "
                       "shape name) until every unit is stable, then compare its topology "
                       "with the input's.  Exit status 0 converged, 1 budget spent, "
                       "2 bad input, 130 interrupted (the result so far is still written).")
    r.add_argument("input", metavar="INPUT", nargs="?", help="mesh (.ply .obj .off .stl), "
                   "point cloud (.xyz .txt .csv .npy) or built-in shape (see 'soam shapes'); "
                   "with --resume, only to give the input's new place")
    r.add_argument("--dim", type=int, choices=(1, 2), help="manifold dimension: 1 curve, "
                   "2 surface (default: the input's, 2 for files)")
    r.add_argument("--preset", default="default", choices=tuple(PRESETS),
                   help="parameter preset (default: %(default)s)")
    r.add_argument("--params", metavar="FILE.json", help="parameters from a JSON file")
    r.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override one parameter (repeatable)")
    r.add_argument("--seed", type=int, default=None,
                   help="random seed (default: 0; with --resume, the checkpoint's)")
    r.add_argument("--noise", type=float, metavar="SIGMA", default=None,
                   help="add Gaussian noise of standard deviation SIGMA (working units of the "
                   "256 box) to every signal ([P09] §V.D); the same as --set noise=SIGMA")
    r.add_argument("--max-signals", type=lambda s: int(float(s)), default=None,
                   help=f"signal budget (default: {DEFAULT_MAX_SIGNALS}; with --resume, "
                   "the checkpoint's)")
    r.add_argument("--sampling", choices=SAMPLINGS, default="vertices",
                   help="meshes: draw the vertices (the paper's protocol), fresh points on "
                   "the triangles, or the vertices as a bare point cloud (no faces, no normals)")
    r.add_argument("--open", action="store_true",
                   help="the input is a surface with boundary: BOUNDARY units are a "
                   "legitimate end state (for point clouds; meshes with boundary edges and "
                   "the open built-in shapes are recognised without it)")
    r.add_argument("--out", metavar="FILE", help="write the network (.ply with states, .obj)")
    r.add_argument("--report", metavar="FILE.json", help="write the JSON report")
    r.add_argument("--checkpoint", metavar="FILE.npz", help="save the whole run there "
                   "(atomically) every --checkpoint-every signals, at the end and on Ctrl-C")
    r.add_argument("--checkpoint-every", type=lambda s: int(float(s)), metavar="N",
                   help=f"signals between checkpoints (default: {DEFAULT_CHECKPOINT_EVERY})")
    r.add_argument("--resume", metavar="FILE.npz", help="continue the run saved in this "
                   "checkpoint (its input, parameters and seed; --max-signals may raise "
                   "the budget); it goes on checkpointing to the same file")
    r.set_defaults(func=cmd_run)
    t = sub.add_parser("track", help="track a moving, deforming input (a frame sequence or "
                       "a built-in morph) with one network",
                       description="Feed one network, never reset, the frames of a sequence "
                       "(a folder or glob of meshes or point clouds in name order, or files in "
                       "the order given) or of a built-in morph, --signals-per-frame signals "
                       "each, and report per frame the signals it took to re-converge and the "
                       "topology it reached against the frame's own.  Exit status 0 "
                       "re-converged in every frame, 1 not in some, 2 bad input, 130 "
                       "interrupted.")
    t.add_argument("input", metavar="INPUT", nargs="*", help="frames (folder, glob or files), "
                   "or with --morph rigid the one input to move")
    t.add_argument("--morph", help="built-in morph: rigid (moves INPUT), torus-fill "
                   "(genus 1 -> 0), spheres-merge (2 components -> 1)")
    t.add_argument("--frames", type=int, help="frames of a morph (default 5)")
    t.add_argument("--step", type=float, default=12.5, help="rigid: shift per frame along x, "
                   "in working units of the sequence's 256 box (default %(default)s = R/2)")
    t.add_argument("--turn", type=float, default=0.0, help="rigid: turn per frame about z, "
                   "degrees (default %(default)s)")
    t.add_argument("--signals-per-frame", type=lambda s: int(float(s)), default=300_000,
                   metavar="N", help="signals per frame after the first (default %(default)s)")
    t.add_argument("--first-frame-signals", type=lambda s: int(float(s)), metavar="N",
                   help="budget of the first frame, which runs until it converges "
                   f"(default {DEFAULT_MAX_SIGNALS})")
    t.add_argument("--reaper", choices=("units", "fixed"), default="units",
                   help="units (default): from the second frame, units that have not won for "
                   "40 × the unit count signals are removed; fixed: the inactivity_limit "
                   "parameter")
    t.add_argument("--follow", type=float, default=FOLLOW, metavar="ETA",
                   help="from the second frame, stable units still move towards their "
                   "signals at this η_stable (if above the parameter's), so the network "
                   "follows the surface (default %(default)s; 0 = as the parameter)")
    t.add_argument("--dim", type=int, choices=(1, 2), help="manifold dimension")
    t.add_argument("--preset", default="default", choices=tuple(PRESETS))
    t.add_argument("--params", metavar="FILE.json", help="parameters from a JSON file")
    t.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override one parameter (repeatable)")
    t.add_argument("--sampling", choices=SAMPLINGS, default="vertices",
                   help="how mesh frames are sampled (as for soam run)")
    t.add_argument("--seed", type=int, default=None,
                   help="random seed (default: 0; with --resume, the checkpoint's)")
    t.add_argument("--out", metavar="DIR", help="write frames.csv, frames.json and the final "
                   "network.ply there")
    t.add_argument("--checkpoint", metavar="FILE.npz", help="save the whole run there "
                   "(atomically) after every frame, so that --resume continues it exactly")
    t.add_argument("--resume", metavar="FILE.npz", help="continue the run saved in this "
                   "checkpoint from the frame after the last one it saved (its frames, "
                   "parameters and settings); it goes on checkpointing to the same file")
    t.set_defaults(func=cmd_track)
    s = sub.add_parser("shapes", help="list the built-in shapes")
    s.set_defaults(func=cmd_shapes)
    try:
        from . import bench
    except ImportError:
        bench = None
    if bench is not None and hasattr(bench, "add_arguments"):
        b = sub.add_parser("bench", help="run many inputs × seeds × parameter sets in batch",
                           description=(bench.__doc__ or "").strip().splitlines()[0]
                           if bench.__doc__ else None)
        bench.add_arguments(b)
        b.set_defaults(func=bench.main)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.whole_process = argv is None  # the console command itself, not a caller's argv
    if not getattr(args, "command", None):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args))
    except (InputError, ParameterError, ExportError) as e:
        print(f"soam: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("soam: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
