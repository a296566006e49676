"""Tracking against restarting: signals to re-converge per frame vs a fresh run on that frame.

For each built-in morph, one network tracks the frames (``soam_core.tracking.track``,
``--spf`` signals per frame after the first), and a fresh network is run on each
frame from scratch (the same convergence test: :func:`track` on that frame alone).
The table gives, per frame, the signals the tracking network took to re-converge,
the fresh run's signals, their ratio, whether each was homeomorphic to the frame,
and the signals until the tracking network had also *settled* (re-converged, with
its units' median distance from the surface at most 0.1 R; the summary's last
column is against the fresh run's settling).  Target (issue 13): on the rigid motion by 0.5 R per frame, re-convergence
in at most 30 % of a fresh run's signals.

    nice -n 10 python benchmarks/tracking.py [--seeds 2] [--spf 300000] [--frames 5]
        [--morphs rigid:torus,rigid:sphere,torus-fill,spheres-merge] [--reaper units|fixed]
        [--follow 0.05] [--set NAME=VALUE ...]
"""

from __future__ import annotations

import argparse
import statistics
import time

from soam_core import load_input, preset
from soam_core.bench import BenchUsageError, parse_one_set
from soam_core.tracking import FOLLOW, TrackSource, make_morph, track


def morph(spec: str, frames: int, step: float, turn: float):
    if spec.startswith("rigid:"):
        return make_morph("rigid", load_input(spec[6:]), frames=frames, step=step, turn=turn)
    return make_morph(spec, frames=frames)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--spf", type=lambda s: int(float(s)), default=300_000)
    ap.add_argument("--frames", type=int, default=5)
    ap.add_argument("--step", type=float, default=12.5)
    ap.add_argument("--turn", type=float, default=0.0)
    ap.add_argument("--morphs", default="rigid:torus,rigid:sphere,torus-fill,spheres-merge")
    ap.add_argument("--reaper", choices=("units", "fixed"), default="units")
    ap.add_argument("--follow", type=float, default=FOLLOW,
                    help="η_stable while tracking (0: the parameter's own, no following)")
    ap.add_argument("--no-fresh", action="store_true", help="skip the fresh runs")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a parameter for both the tracking and the fresh runs (repeatable)")
    a = ap.parse_args(argv)
    try:
        changes = parse_one_set(a.set, preset("default"))
    except BenchUsageError as e:
        ap.error(str(e))
    p = preset("default").replace(**dict(changes))
    print(f"signals per frame {a.spf:,}, {a.frames} frames, reaper {a.reaper}, "
          f"rigid step {a.step} (R = {p.R}), turn {a.turn}°, follow {a.follow}"
          + "".join(f", {k}={v}" for k, v in changes))
    print(f"{'morph':<18} {'seed':>4} {'frame':>5} {'ref χ/c':>7} {'tracked':>9} {'fresh':>9} "
          f"{'ratio':>6} {'settled':>9} {'homeo t/f':>9} {'cleared':>8} {'reaped':>6} {'lag':>5}")
    summary = {}
    t0 = time.perf_counter()
    for spec in a.morphs.split(","):
        ratios, sratios, done, total, homeo = [], [], 0, 0, 0
        for seed in range(1, a.seeds + 1):
            src = morph(spec, a.frames, a.step, a.turn)
            res = track(src, p, seed=seed, signals_per_frame=a.spf, reaper=a.reaper,
                        follow=a.follow)
            for r in res.frames:
                fresh = None
                if not a.no_fresh:
                    one = TrackSource([src.frames[r.frame]], name=r.name)
                    fr = track(one, p, seed=1000 * seed + r.frame, signals_per_frame=a.spf).frames[0]
                    fresh = fr
                ratio = (r.reconverged / fresh.reconverged
                         if fresh and fresh.reconverged and r.reconverged is not None else None)
                if r.frame > 0:
                    total += 1
                    done += r.reconverged is not None
                    homeo += bool(r.homeomorphic)
                    if ratio is not None:
                        ratios.append(ratio)
                    if fresh and fresh.settled and r.settled is not None:
                        sratios.append(r.settled / fresh.settled)
                ref = f"{r.reference['euler']}/{r.reference['components']}"
                tr = "-" if r.reconverged is None else f"{r.reconverged:,}"
                fs = "-" if not fresh or fresh.reconverged is None else f"{fresh.reconverged:,}"
                hf = "-" if not fresh else "y" if fresh.homeomorphic else "n"
                print(f"{spec:<18} {seed:>4} {r.frame:>5} {ref:>7} {tr:>9} {fs:>9} "
                      f"{'-' if ratio is None else f'{100 * ratio:.0f}%':>6} "
                      f"{'-' if r.settled is None else f'{r.settled:,}':>9} "
                      f"{('y' if r.homeomorphic else 'n') + '/' + hf:>9} "
                      f"{'-' if r.cleared is None else f'{r.cleared:,}':>8} {r.reaped:>6} "
                      f"{r.lag_median:>5.1f}", flush=True)
        summary[spec] = (done, total, homeo, ratios, sratios)
    print()
    print(f"{'morph':<18} {'re-converged':>12} {'homeomorphic':>12} {'median ratio':>12} "
          f"{'max ratio':>9} {'settled ratio':>13}   (frames after the first)")
    for spec, (done, total, homeo, ratios, sratios) in summary.items():
        med = f"{100 * statistics.median(ratios):.0f}%" if ratios else "-"
        mx = f"{100 * max(ratios):.0f}%" if ratios else "-"
        sm = f"{100 * statistics.median(sratios):.0f}%" if sratios else "-"
        print(f"{spec:<18} {f'{done}/{total}':>12} {f'{homeo}/{total}':>12} {med:>12} {mx:>9} "
              f"{sm:>13}")
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
