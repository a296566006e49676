"""Running the core off the GUI thread.

:class:`RunWorker` is a ``QThread`` that owns one network and drives
:func:`soam_core.stream.run_stream` in bounded batches.  It never touches a
widget or VTK: it publishes immutable :class:`Frame` objects into a one-slot
mailbox ("latest only") and the GUI pulls the newest one on its own timer, so
a slow renderer never builds a backlog.  Commands (play, pause, step, new
parameters, quit) are plain flags under a condition variable; they return at
once and take effect at the next batch.

:class:`RunController` is the GUI-side owner: it loads inputs (in a loader
thread, since meshes may take seconds to prepare), starts a fresh worker on
reset, and forwards the worker's signals.
"""

from __future__ import annotations

import functools
import threading
import time
import traceback
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from qtpy import QtCore

import soam_core as sc
from soam_core.runner import RunResult, finish, make_model
from soam_core.snapshot import Snapshot
from soam_core.stream import run_stream
from soam_core.topology import Topology, analyse
from soam_core.tracking import (TrackSource, follow_rate, frame_converged, frame_params,
                                load_sequence, make_morph, unit_positions)

__all__ = ["Frame", "RunWorker", "RunController", "MAX_SPEED", "SPEEDS"]

#: "speed" value meaning: run flat out, show the newest snapshot ~30 times a second.
MAX_SPEED = 0
#: Speeds offered in the UI (signals per frame; MAX_SPEED = as fast as possible).
SPEEDS = (100, 200, 500, 1000, 2000, 5000, 10000, MAX_SPEED)
#: Batch used when running flat out: one partial_fit call, ~30-100 ms of kernel time
#: (the kernel releases the GIL; the Python around it competes with the GUI thread,
#: so fewer, longer batches).  A fixed count, so a flat-out run is reproducible.
FLAT_OUT_BATCH = 10_000
#: After convergence, a resumed run is stopped again after this many signals if the
#: network stays converged (e.g. Play pressed with nothing changed).
RESUME_GRACE = 50_000
#: tracking: signals per frame when the frames play (as soam track's default)
DEFAULT_SIGNALS_PER_FRAME = 300_000


@dataclass(frozen=True)
class Frame:
    """What the GUI draws: a snapshot and what the worker knows about it."""

    snapshot: Snapshot
    run_id: int
    serial: int
    signals_per_s: float
    topology: Topology | None = None
    link_types: np.ndarray | None = None
    result: RunResult | None = None
    emitted_at: float = field(default_factory=time.perf_counter)
    #: tracking (a TrackSource): the frame the signals come from, the signals at
    #: which it began, and every frame change so far as (signals, frame)
    track_frame: int = -1
    frame_start: int = 0
    frame_marks: tuple = ()


def _fitted(model) -> bool:
    try:
        model.n_signals_
    except sc.NotFittedError:
        return False
    return True


class RunWorker(QtCore.QThread):
    """One network, run in this thread.  Create a new worker to reset."""

    #: the run ended (converged or budget spent): RunResult
    run_finished = QtCore.Signal(object)
    #: an exception stopped the run: (message, traceback text)
    failed = QtCore.Signal(str, str)
    #: play/pause state changed: bool playing
    playing_changed = QtCore.Signal(bool)

    def __init__(self, source: sc.Source, params: sc.SOAMParams, *, seed: int = 0,
                 speed: int = 500, budget: int | None = None, run_id: int = 0,
                 frame_rate: float = 30.0, topology_overhead: float = 0.03, parent=None,
                 initial=None):
        super().__init__(parent)
        self._initial = initial  # a soam_core.runner.RunState to continue (soam_viewer.session)
        self._calls: list = []   # functions to run in this thread between batches (call())
        self.source = source
        self.seed = int(seed)
        self.run_id = run_id
        self._params = params
        self._cv = threading.Condition()
        self._playing = False
        self._steps = 0
        self._quit = False
        self._pending: sc.SOAMParams | None = None
        self._speed = int(speed)
        self._budget = budget
        self._frame_period = 1.0 / frame_rate
        self._topo_overhead = topology_overhead
        self._want_details = False
        # mailbox
        self._lock = threading.Lock()
        self._latest: Frame | None = None
        self._taken = True
        self._samples: list[tuple[int, np.ndarray]] = []
        self._last_sample = -1  # signals of the newest chart sample
        if initial is not None:  # the chart's history comes with a continued run
            self._samples = list(initial.history)
            if self._samples:
                self._last_sample = int(self._samples[-1][0])
        self._serial = 0
        self.result: RunResult | None = None
        self.error: str | None = None
        self.signals_fed = 0  # for benchmarks: read without the lock (int is atomic)
        # tracking a TrackSource: the frame changes between batches, in this thread
        self.tracking = isinstance(source, TrackSource)
        self._pending_frame: int | None = None
        self._frames_playing = False
        self._follow = 0.0  # stable units' learning rate on this frame (follow_rate)
        self.signals_per_frame = DEFAULT_SIGNALS_PER_FRAME
        self.frame_start = 0
        self.frame_marks: list[tuple[int, int]] = []
        self.topology_seconds = 0.0
        self.finish_seconds = 0.0

    # ------------------------------------------------------------ commands (any thread)
    def play(self) -> None:
        with self._cv:
            if not self._playing:
                self._playing = True
                self._cv.notify_all()
        self.playing_changed.emit(True)

    def pause(self) -> None:
        with self._cv:
            self._playing = False
            self._want_details = True
            self._cv.notify_all()
        self.playing_changed.emit(False)

    @property
    def playing(self) -> bool:
        return self._playing

    def step(self, n: int = 1) -> None:
        with self._cv:
            self._steps += n
            self._cv.notify_all()

    def set_params(self, params: sc.SOAMParams) -> None:
        with self._cv:
            self._pending = params
            self._cv.notify_all()

    def set_speed(self, speed: int) -> None:
        with self._cv:
            self._speed = int(speed)
            self._cv.notify_all()

    def set_track_frame(self, k: int) -> None:
        """Tracking: the signals come from frame ``k`` from the next batch on."""
        with self._cv:
            self._pending_frame = int(k)
            self._cv.notify_all()

    def set_frames_playing(self, on: bool, signals_per_frame: int | None = None) -> None:
        """Tracking: move on to the next frame every ``signals_per_frame`` signals."""
        with self._cv:
            self._frames_playing = bool(on)
            if signals_per_frame:
                self.signals_per_frame = int(signals_per_frame)
            self._cv.notify_all()

    @property
    def frames_playing(self) -> bool:
        return self._frames_playing

    def _track_step(self, model) -> None:
        """Between batches (this thread): change the frame if asked, or if the
        frames play and this one has had its signals."""
        if not self.tracking:
            return
        src = self.source
        n = int(model.n_signals_) if _fitted(model) else 0
        with self._cv:
            k, self._pending_frame = self._pending_frame, None
        if k is None and self._frames_playing and src.index < len(src) - 1 \
                and n - self.frame_start >= self.signals_per_frame \
                and (src.index > 0 or frame_converged(model)):  # as soam track: the
            k = src.index + 1                          # first frame until it converges
        if k is None or k == src.index or not 0 <= k < len(src):
            return
        old = src.frame
        src.set_frame(k)
        self.frame_start = n
        self.frame_marks.append((n, k))
        if _fitted(model):
            self._follow = follow_rate(unit_positions(model, src.ambient_dim), old, src.frame,
                                       self._params,
                                       np.random.default_rng((self.seed, n)))[1]
            self._apply_params(model)

    def _apply_params(self, model) -> None:
        """The parameters, with tracking's own on a frame after the first
        (soam_core.tracking.frame_params: the reaper's limit, η_stable)."""
        p = self._params
        if self.tracking and self.source.index > 0 and _fitted(model):
            p = frame_params(p, model.n_units_, follow=self._follow)
        model.set_params(params=p)

    def _track_info(self) -> dict:
        if not self.tracking:
            return {}
        return {"track_frame": self.source.index, "frame_start": self.frame_start,
                "frame_marks": tuple(self.frame_marks)}

    def set_budget(self, budget: int | None) -> None:
        with self._cv:
            self._budget = budget or None
            self._cv.notify_all()

    def request_details(self) -> None:
        """Ask for a frame with topology and link types (e.g. for the inspector)."""
        with self._cv:
            self._want_details = True
            self._cv.notify_all()

    def call(self, fn, timeout_s: float = 30.0):
        """Run ``fn(self)`` in this thread between two batches (the network is still);
        returns its result or raises its exception."""
        if not self.isRunning():
            raise TimeoutError("the run has stopped (after an error); reset it")
        done, out = threading.Event(), {}

        def task():
            try:
                out["value"] = fn(self)
            except BaseException as e:  # handed back to the caller
                out["error"] = e
            done.set()
        with self._cv:
            self._calls.append(task)
            self._cv.notify_all()
        if not done.wait(timeout_s) or (not out and not self.isRunning()):
            raise TimeoutError("the run did not answer (it may have stopped)")
        if "error" in out:
            raise out["error"]
        return out.get("value")

    def stop(self, timeout_ms: int = 10000) -> bool:
        """Ask the thread to end after the current batch and wait for it."""
        with self._cv:
            self._quit = True
            self._playing = False
            self._cv.notify_all()
        return self.wait(timeout_ms)

    # ------------------------------------------------------------ mailbox (GUI thread)
    def take_latest(self) -> Frame | None:
        """The newest frame (the GUI calls this on its timer); marks it taken."""
        with self._lock:
            f = self._latest
            fresh = not self._taken
            self._taken = True
        if fresh:
            with self._cv:
                self._cv.notify_all()
        return f

    def drain_samples(self) -> list[tuple[int, np.ndarray]]:
        with self._lock:
            s, self._samples = self._samples, []
        return s

    def _ready(self) -> bool:
        """Back-pressure for the flat-out stream: take a snapshot (and so come back
        to the command loop) once the GUI took the previous one, or at once when a
        command waits (pause, quit, parameters, a step, details), which must never
        wait for the GUI's next drawn frame."""
        return bool(self._taken or self._quit or not self._playing or self._steps
                    or self._pending is not None or self._want_details
                    or self._pending_frame is not None)

    def _ready_and_sample(self, model) -> bool:
        """Flat out, the stream asks this between batches (in this thread): the chart
        gets the counts of those batches too, not only of the snapshots the GUI drew
        (about one a second), so its curves keep a fine resolution."""
        try:
            n = int(model.n_signals_)
        except sc.NotFittedError:
            n = 0
        if n > self._last_sample:
            self._add_sample(n, np.array(model.counts_))
        self._track_step(model)
        return self._ready()

    def _add_sample(self, signals: int, counts) -> None:
        with self._lock:
            if signals > self._last_sample:
                self._samples.append((signals, counts))
                self._last_sample = signals

    def _publish(self, frame: Frame, sample: bool = True) -> None:
        with self._lock:
            self._latest = frame
            self._taken = False
        if sample:
            self._add_sample(frame.snapshot.signals, frame.snapshot.counts)

    # ------------------------------------------------------------ thread body
    def run(self) -> None:  # noqa: C901 - one loop, commented
        try:
            self._run()
        except Exception as e:  # never let an exception escape a QThread
            self.error = f"{type(e).__name__}: {e}"
            with self._cv:
                self._playing = False
            self.failed.emit(self.error, traceback.format_exc())
            self.playing_changed.emit(False)

    def _details(self, snap: Snapshot, model) -> tuple[Topology, np.ndarray]:
        topo = analyse(snap.n_units, snap.edges, snap.triangles, snap.params.dim)
        lt = model.link_types_()
        if len(lt) != snap.n_units:  # the model moved on (cannot happen between batches)
            lt = None
        return topo, lt

    def _run(self) -> None:
        if self._initial is not None:  # a saved run, continued
            model, rng, history = self._initial.model, self._initial.rng, self._initial.history
        else:
            model = make_model(self.source, self._params, seed=self.seed)
            rng = np.random.default_rng(self.seed)  # one signal sequence across streams
            history: list = []
        self.model, self.rng, self.history = model, rng, history
        gen = None                    # the current run_stream generator
        gen_key = None                # the settings it was made with
        gen_started = False           # suspended at a yield (so send() may be used)
        send_params = None            # parameters to hand to the stream
        t_run = 0.0                   # seconds spent playing/stepping
        rate_window: deque = deque()  # (time, signals) for signals/s
        next_topo = 0.0
        last_topo, topo_cost = 0.0, 0.0  # tracking's extra topologies
        stable_seen = False  # the topology of the network as stable now is taken
        done = False                  # finished (converged or budget); Play resumes
        resume_from = None            # signals at which a post-convergence resume began
        last_frame_t = 0.0
        while True:
            with self._cv:
                while not (self._quit or self._playing or self._steps or self._pending
                           or self._want_details or self._calls
                           or self._pending_frame is not None):
                    self._cv.wait()
                calls, self._calls = self._calls, []
            for task in calls:
                task()
            with self._cv:
                if self._quit:
                    break
                params, self._pending = self._pending, None
                stepping = not self._playing and self._steps > 0
                if stepping:
                    self._steps -= 1
                running = self._playing or stepping
                details = self._want_details or self._pending_frame is not None
                self._want_details = False
                speed, budget = self._speed, self._budget
            if params is not None:
                if params.dim != self._params.dim:
                    raise ValueError("dim cannot change on a running network; reset it")
                self._params = params
                send_params = params
            if send_params is not None and not (gen is not None and gen_started):
                self._apply_params(model)  # no stream suspended: apply directly
                send_params = None
            self._track_step(model)
            if not running:
                rate_window.clear()
                if details and _fitted(model):
                    snap = model.snapshot()
                    topo, lt = self._details(snap, model)
                    self._serial += 1
                    self._publish(Frame(snap, self.run_id, self._serial, 0.0, topo, lt,
                                        self.result, **self._track_info()), sample=False)
                continue
            if done:
                # resumed after the end: run on without stopping until the network changes
                done = False
                resume_from = model.n_signals_
                self.result = None
            flat_out = speed == MAX_SPEED and not stepping
            batch = FLAT_OUT_BATCH if speed == MAX_SPEED else speed
            stop_conv = resume_from is None and not self.tracking  # tracking goes on
            key = (batch, flat_out, budget, stop_conv)
            if gen is None or key != gen_key:
                if gen is not None:
                    gen.close()
                if send_params is not None:
                    self._apply_params(model)
                    send_params = None
                # flat out: a snapshot only once the GUI took the previous one
                gen = run_stream(model, self.source, seed=rng, batch=batch,
                                 # flat out, ready() asks after every batch (and
                                 # samples it for the chart); a snapshot is taken once
                                 # the GUI took the previous one, and at most 30 a
                                 # second and 5 % of the run time: without that bound
                                 # the snapshots cost the core 23 % at 5,800 units
                                 # (viewer_bench --skip-render), against 8 % with it
                                 min_interval_s=(1 / 30 if flat_out else 0.0),
                                 max_signals=budget, stop_on_convergence=stop_conv,
                                 max_overhead=0.05,
                                 ready=(functools.partial(self._ready_and_sample, model)
                                        if flat_out else None))
                gen_key, gen_started = key, False
            t0 = time.perf_counter()
            try:
                if send_params is not None:
                    if self.tracking and self.source.index > 0 and _fitted(model):
                        send_params = frame_params(send_params, model.n_units_,
                                                   follow=self._follow)
                    snap = gen.send(send_params)  # applied before the next batch
                    send_params = None
                else:
                    snap = next(gen)
            except StopIteration:
                gen = None
                continue
            gen_started = True
            now = time.perf_counter()
            t_run += now - t0
            self.signals_fed = snap.signals
            rate_window.append((now, snap.signals))  # wall clock while playing
            while len(rate_window) > 2 and rate_window[0][0] < now - 1.0:
                rate_window.popleft()
            (ta, sa), (tb, sb) = rate_window[0], rate_window[-1]
            rate = (sb - sa) / (tb - ta) if tb > ta else 0.0
            history.append((snap.signals, snap.counts))
            finished = False
            if resume_from is not None:
                if not snap.converged:
                    resume_from = None  # it changed: from now on, stop at convergence
                elif snap.signals - resume_from >= RESUME_GRACE:
                    finished = True  # nothing changed: it is still converged
            if stop_conv and snap.converged:
                finished = True
            if budget is not None and snap.signals >= budget:
                finished = True
            topo = lt = None
            result = None
            if not snap.converged:
                stable_seen = False
            if finished:
                c0 = time.perf_counter()
                result = finish(model, self.source, self._params, seed=self.seed,
                                seconds=t_run, history=history)
                self.finish_seconds = time.perf_counter() - c0
                topo, lt = result.topology, result.link_types
                self.result = result
                done = True
                resume_from = None
                gen.close()
                gen = None
                with self._cv:
                    self._playing = False
                    self._steps = 0
            elif details or stepping or now >= next_topo or (
                    # tracking: the banner compares χ as soon as the network is stable again
                    # (at the first batch the throttle allows, not only the batch it became
                    # stable in: else a frame that converges just after a topology shows the
                    # one before until the next, a second on)
                    self.tracking and snap.converged and not stable_seen
                    and now >= last_topo + max(0.2, 5 * topo_cost)):
                c0 = time.perf_counter()
                topo, lt = self._details(snap, model)
                topo_cost = time.perf_counter() - c0
                # topology about once a second, and at most topology_overhead of the time
                last_topo = time.perf_counter()
                next_topo = last_topo + max(1.0, topo_cost / self._topo_overhead)
                self.topology_seconds += topo_cost
                stable_seen = snap.converged
            self._serial += 1
            self._publish(Frame(snap, self.run_id, self._serial, rate, topo, lt, result,
                                **self._track_info()))
            if not flat_out:  # flat out, ready() changes frames after every batch
                self._track_step(model)
            if finished:
                self.playing_changed.emit(False)
                self.run_finished.emit(result)
                continue
            if not flat_out and not stepping:
                # paced: one batch of `speed` signals per drawn frame, at most frame_rate
                # frames a second, and never ahead of the GUI (so a movie frame is
                # always `speed` signals)
                wait = self._frame_period - (time.perf_counter() - last_frame_t)
                with self._cv:
                    if wait > 0:
                        self._cv.wait_for(lambda: self._quit or not self._playing
                                          or self._pending is not None, timeout=wait)
                    while not (self._taken or self._quit or not self._playing):
                        self._cv.wait(0.25)
                last_frame_t = time.perf_counter()
        if gen is not None:
            gen.close()


def _track_source(r: dict) -> TrackSource:
    """A tracking request's frames: ``track`` = ("morph", name[, base spec]) or
    ("sequence", [paths])."""
    kind, *args = r["track"]
    if kind == "sequence":
        return load_sequence(list(args[0]), sampling=r.get("sampling", "vertices"),
                             dim=r.get("dim"))
    name = args[0]
    base = sc.load_input(args[1], dim=r.get("dim")) if len(args) > 1 and args[1] else None
    return make_morph(name, base, frames=r.get("frames"))


class _Loader(QtCore.QThread):
    """Load an input off the GUI thread (meshes need their LFS computed)."""

    loaded = QtCore.Signal(object, object)  # (Source, request)
    failed = QtCore.Signal(str, object)      # (message, request)

    def __init__(self, request: dict, parent=None):
        super().__init__(parent)
        self.request = request

    def run(self) -> None:
        r = self.request
        try:
            if r.get("track") is not None:
                src = _track_source(r)
            else:
                src = sc.load_input(r["spec"], sampling=r.get("sampling", "vertices"),
                                    dim=r.get("dim"))
        except sc.InputError as e:
            self.failed.emit(str(e), r)
        except Exception as e:  # anything else a reader may raise
            self.failed.emit(f"{r['spec']}: cannot load ({type(e).__name__}: {e})", r)
        else:
            self.loaded.emit(src, r)


class RunController(QtCore.QObject):
    """GUI-side owner of the input, the parameters and the current worker."""

    #: an input was loaded: Source
    source_loaded = QtCore.Signal(object)
    #: loading failed: message
    load_failed = QtCore.Signal(str)
    #: a new network (run) started: run_id
    run_started = QtCore.Signal(int)
    run_finished = QtCore.Signal(object)
    run_failed = QtCore.Signal(str, str)
    playing_changed = QtCore.Signal(bool)
    loading_changed = QtCore.Signal(bool)

    def __init__(self, params: sc.SOAMParams | None = None, parent=None):
        super().__init__(parent)
        self.params = params or sc.preset("default")
        self.source: sc.Source | None = None
        self.spec: str | None = None
        self.sampling = "vertices"
        self.seed = 0
        self.speed = 500
        self.budget: int | None = 3_000_000
        self.worker: RunWorker | None = None
        self._run_id = 0
        self._loader: _Loader | None = None
        self._old_loaders: list = []
        self._autoplay = False

    # ------------------------------------------------------------ inputs
    @property
    def loading(self) -> bool:
        return self._loader is not None

    def load(self, spec: str, *, dim: int | None = None, sampling: str | None = None,
             autoplay: bool = True) -> None:
        """Load ``spec`` (file or shape name) in the background; on success reset and
        (if ``autoplay``) play.  The current run keeps going until then."""
        req = {"spec": str(spec), "dim": dim, "sampling": sampling or self.sampling,
               "autoplay": autoplay}
        self._start_loader(req)

    def load_track(self, track: tuple, *, spec: str, frames: int | None = None,
                   dim: int | None = None, autoplay: bool = True) -> None:
        """Load frames to track in the background (``track``: ("morph", name[, base])
        or ("sequence", [paths])); on success reset and (if ``autoplay``) play."""
        self._start_loader({"spec": spec, "dim": dim, "sampling": self.sampling,
                            "autoplay": autoplay, "track": tuple(track), "frames": frames})

    def _start_loader(self, req: dict) -> None:
        if self._loader is not None:  # a newer request supersedes: forget the older
            self._loader.loaded.disconnect()
            self._loader.failed.disconnect()
            self._old_loaders.append(self._loader)
        ld = _Loader(req)
        ld.loaded.connect(self._on_loader_loaded)
        ld.failed.connect(self._on_loader_failed)
        self._loader = ld
        self.loading_changed.emit(True)
        ld.start()

    def wait_loaded(self, timeout_ms: int = 30000) -> None:
        if self._loader is not None:
            self._loader.wait(timeout_ms)

    def _finish_loader(self):
        ld, self._loader = self._loader, None
        if ld is not None:
            ld.wait()
            ld.deleteLater()
        keep = []
        for x in self._old_loaders:
            if x.isFinished():
                x.deleteLater()
            else:
                keep.append(x)
        self._old_loaders = keep
        self.loading_changed.emit(False)

    def _on_loader_loaded(self, src, req) -> None:
        self._finish_loader()
        self.set_source(src, spec=req["spec"], sampling=req["sampling"], dim=req["dim"],
                        autoplay=req["autoplay"])

    def _on_loader_failed(self, msg, req) -> None:
        self._finish_loader()
        self.load_failed.emit(msg)

    def set_source(self, src: sc.Source, *, spec: str | None = None, sampling="vertices",
                   dim: int | None = None, autoplay: bool = False, initial=None) -> None:
        self.source = src
        self.spec = spec or src.name
        self.sampling = sampling
        d = dim or src.dim_hint
        if d >= src.ambient_dim:
            d = 1
        if d != self.params.dim:
            self.params = self.params.replace(dim=d)
        self.source_loaded.emit(src)
        self.reset(autoplay=autoplay, initial=initial)

    # ------------------------------------------------------------ runs
    def reset(self, *, autoplay: bool | None = None, initial=None) -> None:
        """A new network on the same input (same seed, current parameters)."""
        was_playing = self.worker.playing if self.worker else False
        self._stop_worker()
        if self.source is None:
            return
        if isinstance(self.source, TrackSource) and initial is None:
            self.source.set_frame(0)  # a new network tracks from the first frame
        self._run_id += 1
        w = RunWorker(self.source, self.params, seed=self.seed, speed=self.speed,
                      budget=self.budget, run_id=self._run_id, initial=initial)
        w.run_finished.connect(self.run_finished)
        w.failed.connect(self.run_failed)
        w.playing_changed.connect(self.playing_changed)
        self.worker = w
        w.start()
        self.run_started.emit(self._run_id)
        if autoplay if autoplay is not None else was_playing:
            w.play()
        else:
            self.playing_changed.emit(False)

    def _stop_worker(self) -> None:
        w, self.worker = self.worker, None
        if w is not None:
            for sig in (w.run_finished, w.failed, w.playing_changed):
                try:
                    sig.disconnect()
                except TypeError:
                    pass
            if w.stop():
                w.deleteLater()
            else:  # still inside a batch: deleting a running QThread aborts the process
                self._old_loaders.append(w)  # waited for in shutdown()

    def shutdown(self) -> None:
        """Stop everything (before the render window is closed)."""
        if self._loader is not None:
            self._loader.wait()
            self._loader = None
        self._stop_worker()
        for ld in self._old_loaders:  # superseded loaders, and a worker slow to stop
            ld.wait()
        self._old_loaders = []

    def play(self) -> None:
        if self.worker is not None:
            self.worker.play()

    def pause(self) -> None:
        if self.worker is not None:
            self.worker.pause()

    def toggle(self) -> None:
        if self.worker is not None:
            (self.worker.pause if self.worker.playing else self.worker.play)()

    @property
    def playing(self) -> bool:
        return bool(self.worker and self.worker.playing)

    def step(self) -> None:
        if self.worker is not None:
            if self.worker.playing:
                self.worker.pause()
            self.worker.step()

    def set_params(self, params: sc.SOAMParams) -> None:
        """New parameters: applied at the next batch, or by a reset if dim changed
        or the normal lift was switched on or off (both change the network's space)."""
        old = self.params
        self.params = params
        if self.worker is None:
            return
        if params.dim != old.dim or (params.normal_lift > 0) != (old.normal_lift > 0):
            self.reset()
        else:
            self.worker.set_params(params)

    def set_seed(self, seed: int) -> None:
        self.seed = int(seed)

    def set_speed(self, speed: int) -> None:
        self.speed = int(speed)
        if self.worker is not None:
            self.worker.set_speed(speed)

    def set_budget(self, budget: int | None) -> None:
        self.budget = budget or None
        if self.worker is not None:
            self.worker.set_budget(self.budget)

    def request_details(self) -> None:
        if self.worker is not None:
            self.worker.request_details()

    def take_latest(self) -> Frame | None:
        return self.worker.take_latest() if self.worker is not None else None

    def drain_samples(self):
        return self.worker.drain_samples() if self.worker is not None else []

    @property
    def result(self) -> RunResult | None:
        return self.worker.result if self.worker is not None else None
