"""The ``soam`` command line: headless runs, the built-in shapes, batch benchmarks.

    soam run INPUT [--dim 1|2] [--preset NAME] [--seed N] [--max-signals N]
                   [--sampling vertices|surface] [--open] [--out FILE] [--report FILE.json]
    soam shapes
    soam bench INPUTS... (see ``soam bench --help``)

Exit status of ``run``: 0 converged, 1 the signal budget ran out first,
2 bad input or bad usage.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from .export import ExportError, atomic_write_text
from .io import InputError, check_dim, load_input
from .params import PRESETS, ParameterError, SOAMParams, preset
from .sources import SHAPES
from .states import STATE_NAMES

EXIT_CONVERGED, EXIT_BUDGET, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line and status 2, as for bad input
        self.print_usage(sys.stderr)
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _build_params(args, dim_hint: int) -> SOAMParams:
    from .bench import BenchUsageError, parse_sets

    base = SOAMParams.from_json(args.params) if args.params else preset(args.preset)
    try:
        combos = parse_sets(args.set, base)
    except BenchUsageError as e:
        raise ParameterError(str(e)) from None
    if len(combos) != 1:
        raise ParameterError("--set: give one value per parameter for a run "
                             "(sweeps are for soam bench)")
    changes = dict(combos[0])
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

    def __call__(self, model, elapsed):
        if not self.tty:
            return
        now = time.perf_counter()
        if now - self.last < self.every:
            return
        self.last = now
        c = model.counts_
        states = " ".join(f"{n}:{int(c[i])}" for i, n in enumerate(self.SHORT) if c[i])
        rate = model.n_signals_ / elapsed if elapsed > 0 else 0
        self.stream.write(f"\r\033[K{model.n_signals_:>11,} signals  {model.n_units_:>6} units  "
                          f"{states}  {rate / 1000:,.0f}k signals/s")
        self.stream.flush()

    def close(self):
        if self.tty and self.last:
            self.stream.write("\r\033[K")
            self.stream.flush()


def cmd_run(args) -> int:
    from .runner import run

    # the local feature size estimate is costly on big meshes: only when asked for
    want_lfs = _build_params(args, 2).lfs_factor > 0
    source = load_input(args.input, sampling=args.sampling, dim=args.dim, lfs=want_lfs)
    params = _build_params(args, source.dim_hint)
    check_dim(source, params.dim, args.input)
    progress = _Progress()
    try:
        result = run(source, params, seed=args.seed, max_signals=args.max_signals,
                     progress=progress, has_boundary=True if args.open else None)
    finally:
        progress.close()
    report = result.report()
    if args.out:
        result.save_network(args.out)
        report["output"] = str(args.out)
    if args.report:
        atomic_write_text(args.report, json.dumps(report, indent=2) + "\n")
    print(result.verdict())
    if not result.converged and result.diagnosis:
        d = result.diagnosis
        print(f"  diagnosis: {d['explanation']} ({d['where']['units']} units, around "
              f"{d['where']['centroid']})")
        if d.get("remedy"):
            print(f"  try: {d['remedy']}")
    return EXIT_CONVERGED if result.converged else EXIT_BUDGET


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
                       "2 bad input.")
    r.add_argument("input", metavar="INPUT", help="mesh (.ply .obj .off .stl), point cloud "
                   "(.xyz .txt .csv .npy) or built-in shape (see 'soam shapes')")
    r.add_argument("--dim", type=int, choices=(1, 2), help="manifold dimension: 1 curve, "
                   "2 surface (default: the input's, 2 for files)")
    r.add_argument("--preset", default="default", choices=tuple(PRESETS),
                   help="parameter preset (default: %(default)s)")
    r.add_argument("--params", metavar="FILE.json", help="parameters from a JSON file")
    r.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override one parameter (repeatable)")
    r.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    r.add_argument("--max-signals", type=lambda s: int(float(s)), default=5_000_000,
                   help="signal budget (default: %(default)s)")
    r.add_argument("--sampling", choices=("vertices", "surface"), default="vertices",
                   help="meshes: draw the vertices (the paper's protocol) or fresh points on "
                   "the triangles")
    r.add_argument("--open", action="store_true",
                   help="the input is a surface with boundary: BOUNDARY units are a "
                   "legitimate end state (for point clouds; meshes with boundary edges and "
                   "the open built-in shapes are recognised without it)")
    r.add_argument("--out", metavar="FILE", help="write the network (.ply with states, .obj)")
    r.add_argument("--report", metavar="FILE.json", help="write the JSON report")
    r.set_defaults(func=cmd_run)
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
        return 130


if __name__ == "__main__":
    sys.exit(main())
