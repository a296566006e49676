"""Viewer benchmark: frames drawn per second, snapshot latency, and what the
viewer costs the core.

Run under Xvfb with software rendering (Mesa llvmpipe)::

    xvfb-run -a -s "-screen 0 1280x1024x24" .venv/bin/python benchmarks/viewer_bench.py

Part 1 (render): the real MainWindow (1280x860) is fed synthetic snapshots of
about 500, 5,000 and 20,000 units (a torus grid: ~3n edges, ~2n triangles,
random states) by a producer thread at 60 Hz through the same "latest only"
mailbox the worker uses; the window's own frame timer (uncapped here) pulls
and draws them.  fps = frames drawn per second; latency = snapshot published
-> drawn (render finished), median and 90th percentile.

Part 2 (core cost): the core's signals/s on the same input and seed, (a) alone
in a plain ``feed`` loop in this process (batch 50,000, as ``soam run``), and
(b) running in the viewer's worker thread flat out with the window drawing
under its flat-out pacing (``ViewSettings.flat_out_cpu_share``).  Runs
alternate; medians; ratio = viewer / baseline.  Each run also prints the CPU
each thread group used (cores: 1.0 = one core all the time): gui, worker,
llvmpipe (Mesa's rasterizer threads; 0 with LP_NUM_THREADS=0), other.  Other
jobs on the machine change the figures: check the load average printed with
each run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import threading
import time

os.environ.setdefault("QT_API", "pyqt5")

import numpy as np  # noqa: E402


def synthetic_frame(n_target: int, serial: int, rng, params):
    from soam_core.snapshot import Snapshot
    from soam_core.states import count_states
    from soam_viewer.controller import Frame

    a = int(round(np.sqrt(n_target / 2.0)))
    nu, nv = 2 * a, a
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, nu, endpoint=False),
                       np.linspace(0, 2 * np.pi, nv, endpoint=False), indexing="ij")
    Rr, r = 90.0, 36.0
    P = np.stack([(Rr + r * np.cos(v)) * np.cos(u), (Rr + r * np.cos(v)) * np.sin(u),
                  r * np.sin(v)], axis=-1).reshape(-1, 3) + 128.0
    P += rng.normal(scale=0.6, size=P.shape)  # a new, moving network each frame
    n = len(P)
    idx = np.arange(n).reshape(nu, nv)
    i0 = idx
    i1 = np.roll(idx, -1, axis=0)
    i2 = np.roll(idx, -1, axis=1)
    i3 = np.roll(i1, -1, axis=1)
    tris = np.concatenate([np.stack([i0, i1, i3], -1).reshape(-1, 3),
                           np.stack([i0, i3, i2], -1).reshape(-1, 3)]).astype(np.int32)
    e = np.concatenate([np.stack([i0, i1], -1).reshape(-1, 2), np.stack([i0, i2], -1).reshape(
        -1, 2), np.stack([i0, i3], -1).reshape(-1, 2)])
    edges = np.sort(e, axis=1).astype(np.int32)
    states = rng.integers(0, 8, n).astype(np.int8)
    snap = Snapshot.build(
        signals=serial * 1000, positions=P, edges=edges, triangles=tris, states=states,
        firing=np.ones(n), thresholds=np.full(n, 10.0), last_win=np.zeros(n, np.int64),
        counts=count_states(states), converged=False, first_convergence=-1, params=params,
        scale=1.0, offset=np.zeros(3), stats={})
    return Frame(snap, run_id=1, serial=serial, signals_per_s=0.0)


def bench_render(app, window_cls, sizes, seconds, spheres=True):
    import soam_core as sc
    from soam_viewer.style import ViewSettings

    params = sc.preset("default")
    out = []
    for n in sizes:
        w = window_cls("torus", autoplay=False,
                       settings=ViewSettings(max_fps=1000.0, points_as_spheres=spheres))
        w.resize(1280, 860)
        w.show()
        t_end = time.perf_counter() + 30
        while w.controller.loading and time.perf_counter() < t_end:
            app.processEvents()
            time.sleep(0.01)
        w.controller.pause()
        # pre-build a ring of frames so the producer costs little
        rng = np.random.default_rng(0)
        ring = [synthetic_frame(n, k, rng, params) for k in range(6)]
        n_units = ring[0].snapshot.n_units
        lock = threading.Lock()
        box = {"f": None}
        stop = threading.Event()

        def producer():
            k = 0
            from soam_viewer.controller import Frame
            while not stop.is_set():
                base = ring[k % len(ring)]
                f = Frame(base.snapshot, 1, k + 1, 0.0, emitted_at=time.perf_counter())
                with lock:
                    box["f"] = f
                k += 1
                stop.wait(1 / 60)

        def take():
            with lock:
                return box["f"]

        w.controller.take_latest = take
        w.controller.drain_samples = lambda: []
        w.scene.set_source(sc.load_input("torus"))
        lat = []
        drawn_t = []

        def on_drawn(serial, dt):
            f = w.scene.frame
            drawn_t.append(time.perf_counter())
            lat.append(drawn_t[-1] - f.emitted_at)

        w.scene.frame_drawn.connect(on_drawn)
        th = threading.Thread(target=producer, daemon=True)
        th.start()
        t0 = time.perf_counter()
        warm = 1.0
        while time.perf_counter() - t0 < seconds + warm:
            app.processEvents()
        stop.set()
        th.join()
        ts = np.array(drawn_t)
        keep = ts > t0 + warm
        fps = keep.sum() / seconds
        L = np.array(lat)[keep] * 1000
        out.append((n_units, fps, float(np.median(L)), float(np.percentile(L, 90))))
        print(f"  {n_units:>6} units  {fps:5.1f} fps   latency median {np.median(L):6.1f} ms"
              f"   p90 {np.percentile(L, 90):6.1f} ms", flush=True)
        w.close()
        app.processEvents()
    return out


def thread_cpu() -> dict[str, float]:
    """CPU seconds used so far by this process's threads, grouped: gui (the main
    thread), worker (the core's RunWorker), llvmpipe (Mesa's rasterizer threads),
    other.  Linux only (/proc); empty elsewhere."""
    out = {"gui": 0.0, "worker": 0.0, "llvmpipe": 0.0, "other": 0.0}
    tick = os.sysconf("SC_CLK_TCK")
    pid = os.getpid()
    try:
        tids = os.listdir("/proc/self/task")
    except OSError:
        return {}
    for tid in tids:
        try:
            with open(f"/proc/self/task/{tid}/stat") as fh:
                raw = fh.read()
        except OSError:
            continue
        comm = raw[raw.index("(") + 1:raw.rindex(")")]
        fields = raw[raw.rindex(")") + 2:].split()
        cpu = (int(fields[11]) + int(fields[12])) / tick
        key = ("gui" if int(tid) == pid else "worker" if comm.startswith("RunWorker")
               else "llvmpipe" if comm.startswith("llvmpipe") else "other")
        out[key] += cpu
    return out


def baseline_rate(source, params, signals, batch, seed=0):
    from soam_core.runner import feed, make_model

    m = make_model(source, params, seed=seed)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    done = 0
    while done < signals:  # the worker's own feeding (normals, spacing for meshes)
        feed(m, source, min(batch, signals - done), rng, stop_on_convergence=True)
        done = m.n_signals_
        if m.converged_:
            break
    dt = time.perf_counter() - t0
    return done / dt, m.n_units_


def viewer_rate(app, window_cls, spec, params, signals, share=None):
    from soam_viewer.controller import MAX_SPEED
    from soam_viewer.style import ViewSettings

    w = window_cls(spec, params=params, speed=MAX_SPEED, budget=signals, autoplay=False,
                   settings=ViewSettings() if share is None else
                   ViewSettings(flat_out_cpu_share=share))
    w.resize(1280, 860)
    w.show()
    while w.controller.loading or w.controller.worker is None:
        app.processEvents()
        time.sleep(0.005)
    for _ in range(20):
        app.processEvents()
        time.sleep(0.01)
    from qtpy import QtCore

    loop = QtCore.QEventLoop()  # the real event loop (no polling that would hold the GIL)
    w.controller.run_finished.connect(lambda r: loop.quit())
    w.controller.run_failed.connect(lambda *a: loop.quit())
    cpu0 = thread_cpu()
    t0 = time.perf_counter()
    w.controller.play()
    loop.exec_()
    wall = time.perf_counter() - t0
    cpu1 = thread_cpu()
    worker = w.controller.worker
    # the end-of-run check (finish(): link types, orientation, topology) is not streaming
    dt = wall - worker.finish_seconds
    res = w.controller.result
    frames = w.scene.frames_drawn
    # CPU share of each thread group over the run (1.0 = one core busy all the time);
    # the worker's includes finish(), so it is reported over the whole wall time
    cpu = {k: (cpu1.get(k, 0.0) - cpu0.get(k, 0.0)) / wall for k in cpu1}
    w.close()
    app.processEvents()
    _KEEP.append(w)  # never delete a closed window mid-benchmark (see _KEEP)
    return res.snapshot.signals / dt, res.snapshot.n_units, frames / dt, cpu


#: Closed windows are kept alive until the process ends: deleting a QtInteractor's
#: window while another one renders has crashed in pyvistaqt's context-destroyed
#: slot (a dangling functools.partial) on the 3rd window of a run.
_KEEP: list = []


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="500,5000,20000")
    ap.add_argument("--seconds", type=float, default=4.0, help="render time per size")
    ap.add_argument("--signals", type=int, default=400_000, help="signals per core run")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-render", action="store_true")
    ap.add_argument("--share", type=float, default=None,
                    help="ViewSettings.flat_out_cpu_share (default: the viewer's own)")
    ap.add_argument("--square-points", action="store_true",
                    help="draw units as square points instead of sphere impostors")
    ap.add_argument("--skip-core", action="store_true")
    ap.add_argument("--input", default="sphere",
                    help="core input: a built-in shape (numpy sampling) or a mesh such as "
                         "assets/torus.ply (vertex sampling: cheap indexing)")
    ap.add_argument("--R", type=float, default=8.0, help="the core's R (network density)")
    ap.add_argument("--baseline-batch", type=int, default=50_000,
                    help="signals per partial_fit in the core-alone loop (50,000 = soam run)")
    args = ap.parse_args(argv)

    import pyvista as pv

    pv.global_theme.multi_samples = 0
    import soam_core as sc
    from soam_core.model import warm_up
    from soam_viewer.app import make_app
    from soam_viewer.controller import FLAT_OUT_BATCH
    from soam_viewer.main_window import MainWindow
    from soam_viewer.style import ViewSettings

    app = make_app()
    print(f"# viewer benchmark  (python {sys.version.split()[0]}, pyvista {pv.__version__}, "
          f"cpus {os.cpu_count()}, load {os.getloadavg()[0]:.2f})", flush=True)
    try:
        from vtkmodules.vtkRenderingOpenGL2 import vtkOpenGLRenderWindow  # noqa: F401
    except ImportError:
        pass
    if not args.skip_render:
        kind = "square points" if args.square_points else "spheres"
        print("## render: frames drawn per second and snapshot latency "
              f"(real window 1280x860, MSAA off, units as {kind} + edges + opaque triangles; "
              f"the default level of detail: flat points, 1 px edges and a plain background "
              f"above {ViewSettings.fast_draw_units:,} units)")
        bench_render(app, MainWindow, [int(s) for s in args.sizes.split(",")], args.seconds,
                     spheres=not args.square_points)
    if not args.skip_core:
        warm_up()
        src = sc.load_input(args.input)
        p = sc.preset("default").replace(R=args.R)
        print(f"## core: signals/s on {args.input}, R = {p.R}, {args.signals:,} signals, "
              f"seed 0, GUI CPU share <= {args.share or ViewSettings.flat_out_cpu_share}, "
              f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', '(Mesa default)')}; "
              f"baseline = feed/partial_fit loop "
              f"(batch {args.baseline_batch:,}), viewer = worker thread flat out (batch "
              f"{FLAT_OUT_BATCH:,}) + window drawing; load {os.getloadavg()[0]:.2f}")
        base, view, fps = [], [], []
        for k in range(args.repeats):
            b, nb = baseline_rate(src, p, args.signals, args.baseline_batch)
            v, nv, f, cpu = viewer_rate(app, MainWindow, args.input, p, args.signals,
                                        args.share)
            base.append(b)
            view.append(v)
            fps.append(f)
            share = "  ".join(f"{k2} {v2:.2f}" for k2, v2 in cpu.items())
            print(f"  run {k + 1}: baseline {b:,.0f} signals/s ({nb} units)   with viewer "
                  f"{v:,.0f} signals/s ({nv} units, {f:.1f} fps drawn)   ratio {v / b:.3f}"
                  f"   [cpu cores: {share}; load {os.getloadavg()[0]:.2f}]", flush=True)
        mb, mv = statistics.median(base), statistics.median(view)
        ratios = [v / b for v, b in zip(view, base)]
        print(f"  median: baseline {mb:,.0f} signals/s, with viewer {mv:,.0f} signals/s, "
              f"ratio {statistics.median(ratios):.3f} (viewer cost "
              f"{100 * (1 - statistics.median(ratios)):.1f} %)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
