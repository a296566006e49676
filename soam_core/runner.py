"""Running a SOAM on a source to the end, and what the end means.

:func:`run` feeds signals until every unit is stable (held for
``convergence_hold`` signals) or the budget is spent, then :func:`finish`
re-evaluates every unit's link from scratch, builds the oriented complex,
computes its topology and compares it with the input's own.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import _kernels as K
from .model import SOAM, floor_lift
from .params import SOAMParams
from .snapshot import Snapshot
from .sources import NOISY_SCATTER, Source, drawn_source
from .states import STATE_NAMES, UnitState
from .topology import Topology, analyse, homeomorphic, orient_triangles, short_boundary_loops

__all__ = ["make_model", "feed", "run", "finish", "RunResult", "RunState", "start_run", "advance",
           "finish_run", "topology_text"]


def make_model(source: Source, params: SOAMParams | None = None, *, seed=0,
               brute_force: bool = False, capacity: int = 1024,
               has_boundary: bool | None = None) -> SOAM:
    """A fresh SOAM for ``source`` (working coordinates, r_min derived if asked).

    ``has_boundary`` (None: the source's own :attr:`~Source.has_boundary`)
    resolves ``boundary_stable="auto"``; True for a point cloud of an open
    surface (``--open``)."""
    p = params or SOAMParams()
    m = SOAM(p, random_state=seed, brute_force=brute_force, capacity=capacity,
             frame=(source.scale, np.asarray(source.offset, dtype=np.float64)))
    m.has_boundary = bool(source.has_boundary if has_boundary is None else has_boundary)
    if p.r_min_spacing > 0 and source.spacing:
        m.r_min_override = min(p.r_min_spacing * source.spacing, 0.5 * p.R)
    m.lift_override = floor_lift(source, p)
    return m


@dataclass
class RunResult:
    """Everything a run produced.  ``report()`` is the JSON-ready summary."""

    source: Source
    params: SOAMParams
    seed: int
    snapshot: Snapshot
    triangles: np.ndarray  # oriented where orientable
    topology: Topology
    link_types: np.ndarray
    verified: bool
    converged: bool
    first_convergence: int
    seconds: float
    r_min_used: float
    history: list = field(default_factory=list)  # (signals, counts(8)) per batch
    diagnosis: dict | None = None
    interrupted: bool = False  # stopped by a signal (Ctrl-C) before the end
    #: the λ_n the network was lifted with (0: not lifted; see ``lift_per_floor``)
    normal_lift_used: float = 0.0

    @property
    def homeomorphic(self) -> bool | None:
        if self.source.reference is None:
            return None
        return bool(self.converged and homeomorphic(self.topology, self.source.reference))

    def report(self) -> dict:
        s = self.snapshot
        t = self.topology
        ref = self.source.reference
        return {
            "input": self.source.describe(),
            "dim": self.params.dim,
            "seed": self.seed,
            "converged": self.converged,
            "verified": self.verified,
            "signals": s.signals,
            "first_convergence": self.first_convergence if self.first_convergence >= 0 else None,
            "units": s.n_units,
            "edges": int(len(s.edges)),
            "triangles": int(len(self.triangles)),
            "euler": t.euler,
            "orientable": t.orientable,
            "components": t.n_components,
            "genus": t.genus,
            "closed": t.closed,
            "boundary_loops": t.boundary_loops,
            "surface": t.manifold,
            "classes": [list(c.key()) for c in t.components] if t.dim == 2 else None,
            "boundary_stable": self.snapshot.boundary_stable,
            "reference": None if ref is None else {
                "euler": ref.euler, "orientable": ref.orientable,
                "components": ref.n_components, "genus": ref.genus,
                "boundary_loops": ref.boundary_loops,
                "classes": [list(c.key()) for c in ref.components]},
            "homeomorphic": self.homeomorphic,
            "counts": s.counts_by_name(),
            "seconds": round(self.seconds, 3),
            "signals_per_second": round(s.signals / self.seconds) if self.seconds > 0 else None,
            "r_min_used": self.r_min_used,
            "normal_lift_used": self.normal_lift_used,
            "params": self.params.to_dict(),
            "diagnosis": self.diagnosis,
            "interrupted": self.interrupted,
        }

    def verdict(self) -> str:
        r = self.report()
        h = {True: "yes", False: "NO", None: "n/a (no reference)"}[r["homeomorphic"]]
        head = "converged" if r["converged"] else \
            "interrupted, NOT converged" if self.interrupted else "NOT converged"
        line = (f"{self.source.name}: {head} after {r['signals']:,} signals, {r['units']} units, "
                f"{topology_text(r)}, homeomorphic to the input: {h}")
        ref = r["reference"]
        if ref and r["homeomorphic"] is False and r["converged"]:
            line += f" (input {topology_text(ref)})"
        return line

    def save_network(self, path) -> None:
        from .export import save_network

        s = self.snapshot
        save_network(path, s.original_positions(), s.edges, self.triangles, s.states,
                     self.params.dim, firing=s.firing, thresholds=s.thresholds)


#: Growth of the unit count over the last quarter of a run above which a run
#: that did not converge is diagnosed as still refining rather than stuck.
REFINING_GROWTH = 0.05


def topology_text(r: dict) -> str:
    """"χ = 1, orientable, 1 boundary loop, genus 0" from a report (or its
    ``reference``); the loops only for surfaces that have some, or an
    open input."""
    g = "-" if r.get("genus") is None else r["genus"]
    text = f"χ = {r['euler']}, {'orientable' if r['orientable'] else 'non-orientable'}"
    ref = r.get("reference") or {}
    b = r.get("boundary_loops") or 0
    if b or ref.get("boundary_loops"):
        text += f", {b} boundary loop{'' if b == 1 else 's'}"
    return f"{text}, genus {g}"


#: A cloud's point whose 8 nearest samples lie further than this from a plane (least over
#: summed eigenvalue of their scatter, :meth:`~soam_core.sources.PointSetSource.fit_flatness`)
#: has an estimated normal that may be far off: at a narrow gap, a thin part or a sharp crease
#: its neighbours come from two sheets (README, Known limitations: the few normals more than
#: 25° off are what holds most clouds back, and they sit there)
UNRELIABLE_FIT = 0.03
#: the symptom's units blame the estimated normals when at least this share of them lie at
#: such points, and 1.5 times the share of all units
UNRELIABLE_SHARE = 0.5


def _unreliable_normals(snapshot: Snapshot, mask: np.ndarray, source) -> dict | None:
    """For a cloud with estimated normals: how many of the units in ``mask`` have one of
    their 3 nearest samples where the normal's fit is not flat (:data:`UNRELIABLE_FIT`),
    against the share of all units; None for any other input or when it is not telling."""
    if not getattr(source, "normals_estimated", False) or not mask.any() \
            or not callable(getattr(source, "fit_flatness", None)):
        return None  # not a cloud of its own points (a tracked sequence's frames change)
    d = source.ambient_dim
    k = min(3, source.n_points)
    nn = source.tree.query(snapshot.positions[:, :d], k=k)[1].reshape(len(mask), k)
    at = (source.fit_flatness() > UNRELIABLE_FIT)[nn].any(axis=1)
    share, base = float(at[mask].mean()), float(at.mean())
    if share < UNRELIABLE_SHARE or share < 1.5 * base:
        return None
    return {"units": int(at[mask].sum()), "of": int(mask.sum()), "share": round(share, 3),
            "all_units_share": round(base, 3)}


#: A cloud whose estimated normals are its only guide is too sparse for its thin parts when
#: more than this share of its points are not a 1-sample (spacing above the local feature
#: size, :meth:`~soam_core.sources.PointSetSource.undersampled`): over the development set's
#: 48 clouds (README, Known limitations) those above it converged in 5 of 42 runs, the
#: others in 93 of 102 (seeds 0-2; 5 and 95 at seeds 3-5)
UNDERSAMPLED_SHARE = 0.3


def _undersampled_cloud(source) -> dict | None:
    """For a cloud with estimated normals: the share of its points that are not a 1-sample,
    when above :data:`UNDERSAMPLED_SHARE`; None for any other input or below it."""
    if not getattr(source, "normals_estimated", False) \
            or not callable(getattr(source, "undersampled", None)):
        return None
    thin = source.undersampled()
    if thin is None or not len(thin):
        return None
    share = float(np.mean(thin))
    return {"share": round(share, 3)} if share > UNDERSAMPLED_SHARE else None


def _noisy_cloud(source) -> dict | None:
    """For a cloud with estimated normals: how far its points scatter about their surface
    (against their spacing), when above :data:`NOISY_SCATTER`; None otherwise."""
    if not getattr(source, "normals_estimated", False) \
            or not callable(getattr(source, "scatter", None)):
        return None
    r = source.scatter()
    return {"scatter": round(r, 3)} if r > NOISY_SCATTER else None


#: a surface run whose network has at least this many units, all on a curve (no
#: triangle, at most two neighbours each), through the last quarter of the run, is told
#: that its input may be a curve
CURVE_MIN_UNITS = 10


def _curve_network(snapshot: Snapshot, history: list) -> dict | None:
    """For a surface run: its unit and edge counts when the network is a curve (no
    triangle, no unit with more than two neighbours, at least :data:`CURVE_MIN_UNITS`
    units) and has been through the last quarter of the run; None otherwise.  A curve's
    sample run as a surface grows a cycle of CONNECTED units, whose symptom (holes) would
    otherwise blame the density."""
    if snapshot.params.dim != 2 or snapshot.n_units < CURVE_MIN_UNITS \
            or len(snapshot.triangles) or len(history) < 4:
        return None
    degree = np.bincount(np.asarray(snapshot.edges).ravel(), minlength=snapshot.n_units)
    if degree.max(initial=0) > 2:
        return None
    tail = history[-max(1, len(history) // 4):]
    if any(int(h[1][UnitState.PATCH]) or int(h[1][UnitState.DISK]) for h in tail):
        return None  # a disk somewhere in the last quarter: it has been a surface
    return {"units": snapshot.n_units, "edges": int(len(snapshot.edges))}


def diagnose(snapshot: Snapshot, history: list, source=None) -> dict:
    """Which of the paper's failure symptoms (§V.D) a run that did not converge shows;
    with the run's ``source``, also whether a cloud's estimated normals are to blame."""
    c = snapshot.counts
    n = max(1, snapshot.n_units)
    tail = history[-max(1, len(history) // 4):]
    def persistent(state):  # present through the last quarter of a run of some length
        return len(history) >= 4 and all(h[1][state] > 0 for h in tail)
    # on an open input BOUNDARY units are an end state (boundary_stable), not a hole's rim
    done = [UnitState.PATCH] + ([UnitState.BOUNDARY] if snapshot.boundary_stable else [])
    holes = [s for s in (UnitState.CONNECTED, UnitState.HALF_DISK, UnitState.BOUNDARY)
             if s not in done]
    pers = {STATE_NAMES[s]: int(c[s]) for s in list(UnitState) if persistent(s)
            and s not in done}
    sing = int(c[UnitState.SINGULAR])
    conn = int(sum(c[s] for s in holes))
    P = snapshot.original_positions()
    st = snapshot.states
    # units over the last quarter of the run: still growing means still refining
    growth = 0.0
    if len(history) >= 4:
        n_then = int(sum(history[-len(tail)][1]))
        n_now = int(sum(history[-1][1]))
        growth = (n_now - n_then) / max(1, n_then)
    if growth > REFINING_GROWTH:
        text = (f"still refining: the network grew from {n_then:,} to {n_now:,} units in the "
                "last quarter of the run, so the budget ran out before it reached the density "
                "the surface needs")
        if persistent(UnitState.SINGULAR) and sing:
            text += (f"; {sing} singular units persist: if they stay once it stops growing, "
                     "the input is noisy or not a manifold there")
        symptom = ("refining", text)
        where_mask = st != UnitState.PATCH
    elif persistent(UnitState.SINGULAR) and sing >= max(3, 0.01 * n):
        symptom = ("b", "persistent singular and connected units: noise, or the input is not "
                        "a manifold in this space")
        where_mask = st == UnitState.SINGULAR
    elif any(persistent(s) for s in holes):
        symptom = ("a", "persistent connected units (holes): the sample is too sparse for the "
                        "network's density, or r_min is too low")
        where_mask = np.isin(st, np.array(holes, dtype=np.int8))
    elif sing or conn:
        symptom = ("transient", "not yet stable: the budget ran out while the network was "
                                "still changing (edge flips or growth)")
        where_mask = ~np.isin(st, np.array(done, dtype=np.int8))
    else:
        symptom = ("none", "no unstable unit left")
        where_mask = np.zeros(len(st), bool)
    where = P[where_mask]
    thin = _undersampled_cloud(source) if symptom[0] in ("a", "b", "refining") else None
    if thin:
        cause = (f"{100 * thin['share']:.0f} % of the cloud's points are spaced wider than "
                 "the surface's local feature size there (thin parts or narrow gaps thinner "
                 "than the spacing: not a 1-sample), where the points alone do not tell one "
                 "side from the other")
        if symptom[0] == "refining":
            symptom = (symptom[0], f"{symptom[1]}; and {cause}")
        else:  # the likelier cause than the symptom's generic one (noise, sparseness)
            states, _, generic = symptom[1].partition(": ")
            symptom = (symptom[0], f"{states}: {cause} (likelier than the usual cause: "
                                   f"{generic})")
    noisy = _noisy_cloud(source) if symptom[0] in ("a", "b", "refining") else None
    if noisy:
        symptom = (symptom[0], symptom[1] + (
            f"; the cloud's points scatter about their surface by {noisy['scatter']:.2f} of "
            "their spacing, as a noisy scan's do"))
    curve = _curve_network(snapshot, history)
    if curve:
        symptom = (symptom[0], symptom[1] + (
            f"; but the network is a curve, not a surface: its {curve['units']} units make "
            f"{curve['edges']} edges, no triangle, and none has more than two neighbours, so "
            "the input may be a curve"))
    blame = _unreliable_normals(snapshot, where_mask, source) if symptom[0] in ("a", "b") \
        else None
    if blame:
        symptom = (symptom[0], symptom[1] + (
            f"; but {blame['units']} of these {blame['of']} units lie where the cloud's "
            "estimated normals are unreliable (the nearest samples are not on a plane: a "
            f"narrow gap, a thin part or a sharp crease), against {100 * blame['all_units_share']:.0f} % "
            "of all units: wrong normals there may be the cause"))
    return {
        "symptom": symptom[0],
        "explanation": symptom[1],
        "normals_unreliable": blame,
        "undersampled": thin,
        "noisy": noisy,
        "curve": curve,
        "persistent_states": pers,
        "unstable_units": int((~np.isin(st, np.array(done, dtype=np.int8))).sum()),
        "where": {
            "units": int(where_mask.sum()),
            "centroid": where.mean(axis=0).round(4).tolist() if len(where) else None,
            "bbox_min": where.min(axis=0).round(4).tolist() if len(where) else None,
            "bbox_max": where.max(axis=0).round(4).tolist() if len(where) else None,
            "sample": where[:20].round(4).tolist(),
        },
    }


def finish(model: SOAM, source: Source, params: SOAMParams, *, seed=0, seconds=0.0,
           history=None) -> RunResult:
    """Re-check every unit from scratch and compute the result's topology."""
    snap = model.snapshot()
    lt = model.link_types_()
    fresh = lt == K.LINK_SPHERE  # the link, computed now, is a disk's
    bstable = model.boundary_stable_
    stable = np.isin(snap.states, [UnitState.PATCH] +
                     ([UnitState.BOUNDARY] if bstable else []))
    if bstable:
        fresh = fresh | (lt == K.LINK_HALF_SPHERE)
    verified = bool(snap.n_units > 0 and fresh.all() and stable.all())
    if verified and bstable and params.hole_loop > 0 and params.dim == 2:
        # a short loop of boundary edges is a hole, not the border (see hole_loop)
        verified = not short_boundary_loops(snap.n_units, snap.edges, params.hole_loop).any()
    converged = bool(model.converged_ and verified)
    if params.dim == 2:
        tris, _ = orient_triangles(snap.triangles)
    else:
        tris = np.zeros((0, 3), dtype=np.int32)
    topo = analyse(snap.n_units, snap.edges, tris, params.dim)
    history = history or []
    res = RunResult(source=source, params=params, seed=seed, snapshot=snap, triangles=tris,
                    topology=topo, link_types=lt, verified=verified, converged=converged,
                    first_convergence=model.first_convergence_, seconds=seconds,
                    r_min_used=model.r_min_, history=history,
                    normal_lift_used=model.lift_ if model.lifted_ else 0.0)
    if not converged:
        res.diagnosis = diagnose(snap, history, source)
        remedy = remedy_for(res.diagnosis["symptom"], source, params)
        if res.diagnosis["normals_unreliable"] or res.diagnosis["undersampled"]:
            fix = ("give the points their own normals (a PLY cloud with nx, ny, nz, as "
                   "scanners and photogrammetry tools write them), or the mesh if there is one")
            if res.diagnosis["undersampled"]:
                fix += ", or scan its thin parts more densely (a spacing below their thickness)"
            remedy = f"{fix}; otherwise {remedy}" if remedy else fix
        if res.diagnosis["curve"]:
            fix = "if the input is a curve, run it as one: --dim 1"
            remedy = f"{fix}; otherwise {remedy}" if remedy else fix
        if res.diagnosis["noisy"] and not params.sign_repair:
            fix = ("turn the normals of its outliers, whose signs the orientation gets "
                   "wrong in so noisy a scan: --set sign_repair=true")
            remedy = f"{fix}; or {remedy}" if remedy else fix
        if res.diagnosis["symptom"] == "refining" and \
                res.diagnosis["persistent_states"].get("singular"):
            also = remedy_for("b", source, params)  # what to try if they stay
            if also:
                remedy += f"; if the singular units stay, {also}"
        if remedy:
            res.diagnosis["remedy"] = remedy
    return res


def _normals_off(source: Source, params: SOAMParams) -> bool:
    """Whether a cloud's normals, estimated or given with its points, are left out of the
    run (``cloud_normals = "none"``): then it gets no normals and the flat jitter, as a
    cloud without any."""
    return params.cloud_normals == "none" and (getattr(source, "normals_estimated", False)
                                               or getattr(source, "normals_given", False))


def remedy_for(symptom: str, source: Source, params: SOAMParams) -> str | None:
    """What to try next for a run that shows ``symptom``, given its input."""
    fresh = source.n_points is None or getattr(source, "sampling", "") == "surface"
    mesh = getattr(source, "faces", None) is not None
    if symptom == "refining":
        return "give it more signals, e.g. --max-signals four times this run's"
    if symptom == "b":
        if mesh and source.expect_manifold and params.normal_lift == 0:
            return ("if the mesh has narrow grooves or sharp concave creases, let units "
                    "compete by position and normal: --set normal_lift=6")
        return None
    if symptom != "a" or fresh:
        return None  # fresh samples: holes are not a matter of sample density
    if mesh:
        return ("the mesh has too few vertices for this density: draw fresh points on its "
                "triangles with --sampling surface")
    with_normals = (getattr(source, "normals", None) is not None
                    and not _normals_off(source, params))
    if with_normals and params.vertex_jitter == 0:  # jittered on osculating disks
        return "the point cloud is too sparse as it is: try --set vertex_jitter=0.5"
    if not with_normals and params.sample_jitter == 0:  # jittered on flat disks
        return "the point cloud is too sparse as it is: try --set sample_jitter=1"
    return ("the point cloud is too sparse for this density: a coarser network "
            "(--set R=40) or a floor on r (--set r_min_local=3) may help")


def feed(model: SOAM, source: Source, n: int, rng: np.random.Generator, *,
         stop_on_convergence: bool = False) -> SOAM:
    """Draw ``n`` signals from ``source`` with ``rng`` and feed them to ``model``,
    with everything the source knows about them (LFS, spacing, normals)."""
    p = model.params_
    bare = _normals_off(source, p)
    source = drawn_source(source, p, has_boundary=model.has_boundary, bare=bare)
    X, L, S, N = source.sample_full(n, rng, jitter=p.sample_jitter,
                                    weighted=p.sample_weights == "area",
                                    spread=p.normal_spread if p.normal_lift > 0 else 0.0,
                                    vertex_jitter=0.0 if bare else p.vertex_jitter,
                                    lift=0.0 if bare else model.lift_,
                                    normal_scale=0.0 if bare else p.normal_scale)
    if bare:
        N = np.zeros_like(N)
    if p.noise > 0:  # [P09] §V.D: a noisy sample; at 0 the generator is not touched
        X = X + rng.normal(0.0, p.noise, X.shape)
    return model.partial_fit(X, lfs=L, spacing=S, normals=N,
                             stop_on_convergence=stop_on_convergence)


@dataclass
class RunState:
    """A run in progress: everything :func:`advance` needs to continue it exactly.

    The signals are drawn in batches of ``batch`` with ``rng``; a run paused
    between two batches (an interrupt, a checkpoint) and continued from here
    feeds the same signals as one that never paused.  ``seconds`` is the run
    time so far, across sessions.  :mod:`soam_core.checkpoint` saves and
    restores it.
    """

    source: Source
    params: SOAMParams
    seed: int
    model: SOAM
    rng: np.random.Generator
    max_signals: int
    batch: int = 50_000
    history: list = field(default_factory=list)  # (signals, counts(8)) per batch
    seconds: float = 0.0
    interrupted: bool = False

    @property
    def signals(self) -> int:
        try:
            return self.model.n_signals_
        except Exception:  # not fitted: nothing fed yet
            return 0


def start_run(source: Source, params: SOAMParams | None = None, *, seed: int = 0,
              max_signals: int = 3_000_000, batch: int = 50_000,
              model: SOAM | None = None, has_boundary: bool | None = None) -> RunState:
    """A run of a fresh network (or ``model``) on ``source``, not yet started.
    ``has_boundary``: see :func:`make_model` (a given ``model`` without its own
    setting takes the source's)."""
    p = params or SOAMParams()
    m = model or make_model(source, p, seed=seed, has_boundary=has_boundary)
    if m.has_boundary is None:
        m.has_boundary = bool(source.has_boundary if has_boundary is None else has_boundary)
    return RunState(source=source, params=p, seed=seed, model=m,
                    rng=np.random.default_rng(seed), max_signals=int(max_signals), batch=batch)


def advance(state: RunState, *, progress: Callable[[SOAM, float], None] | None = None,
            stop: Callable[[], bool] | None = None,
            after_batch: Callable[[RunState], None] | None = None) -> RunState:
    """Feed ``state`` batches until all units are stable, its budget is spent, or
    ``stop()`` (asked before every batch) is true; then ``state.interrupted`` is set.

    ``progress(model, elapsed_seconds)`` and ``after_batch(state)`` are called
    after every batch.
    """
    m = state.model
    t0 = time.perf_counter()
    before = state.seconds
    done = state.signals
    while done < state.max_signals and not m.converged_:
        if stop is not None and stop():
            state.interrupted = True
            break
        n = min(state.batch, state.max_signals - done)
        feed(m, state.source, n, state.rng, stop_on_convergence=True)
        done = m.n_signals_
        state.history.append((done, m.counts_))
        state.seconds = before + time.perf_counter() - t0
        if progress is not None:
            progress(m, state.seconds)
        if after_batch is not None:
            after_batch(state)
    state.seconds = before + time.perf_counter() - t0
    return state


def finish_run(state: RunState) -> RunResult:
    """:func:`finish` for a run state (marks the result interrupted if the run was)."""
    res = finish(state.model, state.source, state.params, seed=state.seed,
                 seconds=state.seconds, history=state.history)
    res.interrupted = state.interrupted
    return res


def run(source: Source, params: SOAMParams | None = None, *, seed: int = 0,
        max_signals: int = 3_000_000, batch: int = 50_000,
        progress: Callable[[SOAM, float], None] | None = None,
        model: SOAM | None = None, stop: Callable[[], bool] | None = None,
        has_boundary: bool | None = None) -> RunResult:
    """Grow a SOAM on ``source`` until all units are stable or ``max_signals``
    (or until ``stop()``, asked before every batch, is true: an interrupted run).

    ``progress(model, elapsed_seconds)`` is called after every batch.
    ``has_boundary``: see :func:`make_model` (a given ``model`` without its
    own setting takes the source's).
    """
    st = start_run(source, params, seed=seed, max_signals=max_signals, batch=batch, model=model,
                   has_boundary=has_boundary)
    return finish_run(advance(st, progress=progress, stop=stop))
