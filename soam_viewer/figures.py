"""``soam-figures``: the paper's figures and claims, regenerated from this implementation's runs.

    soam-figures [fig1 fig8 fig9 fig10 fig12 fig13 noise testset | all] [--out DIR]
    soam-figures doc [--out DIR] [--doc docs/PAPER.md]

Each figure is one or a few runs with fixed seeds (never drawn or hand-made data), rendered
off screen with pyvista (no window: EGL/OSMesa, or Xvfb) in the viewer's state palette, plus a
machine-readable entry in ``DIR/summary.json``.  ``fig9`` also writes Fig. 11 (the units-per-state
chart of the same run, in the paper's colours).  ``doc`` writes ``docs/PAPER.md`` from the summary,
so the numbers in it are the runs', not typed in.  Inputs: the built-in shapes and ``tests/data``
are always there; ``fig10`` and ``testset`` need the development meshes (``--meshes``, default
``../shared/meshes``) and are skipped with a message when they are missing.

Lives with the viewer because it renders with pyvista; the core stays free of it.
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

import soam_core as sc
from soam_core import _kernels as K
from soam_core.export import atomic_write_text, json_default
from soam_core.runner import advance, feed, finish_run, start_run
from soam_core.sources import TWO_PI, PointSetSource, _helix, make_shape
from soam_core.states import STATE_NAMES, UnitState

__all__ = ["main", "FIGURES", "render_network", "write_paper_doc"]

ROOT = Path(__file__).resolve().parents[1]
TEST_DATA = ROOT / "tests" / "data"
DEFAULT_MESHES = ROOT.parent / "shared" / "meshes"
FIGURES = ("fig1", "fig8", "fig9", "fig10", "fig12", "fig13", "noise", "testset")
ALIASES = {"fig11": "fig9"}
#: the size of one rendered panel (pixels)
PANEL = (640, 520)


# ============================================================================ rendering
def _pv():
    if not os.environ.get("DISPLAY"):  # straight to EGL, without VTK's X probe and its warning
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    pv.global_theme.multi_samples = 0  # no MSAA: software GL (every Plotter is off screen)
    return pv


def _plotter(cols: int = 1, rows: int = 1, panel=PANEL):
    pv = _pv()
    pl = pv.Plotter(off_screen=True, shape=(rows, cols), border=False,
                    window_size=(panel[0] * cols, panel[1] * rows))
    pl.set_background("white")
    return pl


def _state_colours(states) -> np.ndarray:
    from .style import STATE_RGB

    lut = np.array([STATE_RGB[s] for s in UnitState], dtype=np.uint8)
    return lut[np.asarray(states, dtype=np.int64)]


def render_network(pl, P3, edges, triangles, states, *, title: str = "", legend: bool = True,
                   point_size: float = 8.0, faces: bool = True, highlight=None,
                   face_opacity: float = 1.0, show_units: bool = True):
    """Draw one network into the current subplot of ``pl``: faces, edges, and the units
    in the viewer's state colours (unlit, so the colours are exact), plus a legend of
    the states present and a title.  ``highlight``: edges drawn thick in orange."""
    from ._polydata import edges_polydata, faces_polydata, points_polydata
    from .style import EDGE_COLOUR, FACE_COLOUR, HIGHLIGHT_COLOUR

    P3 = np.asarray(P3, dtype=np.float32)
    if faces and len(triangles):
        pl.add_mesh(faces_polydata(P3, triangles), color=FACE_COLOUR, opacity=face_opacity,
                    smooth_shading=False)
    if len(edges):
        pl.add_mesh(edges_polydata(P3, edges), color=EDGE_COLOUR, line_width=1.2)
    if highlight is not None and len(highlight):
        pl.add_mesh(edges_polydata(P3, np.asarray(highlight)), color=HIGHLIGHT_COLOUR,
                    line_width=6)
    if show_units and len(P3):
        pl.add_mesh(points_polydata(P3), scalars=_state_colours(states), rgb=True,
                    render_points_as_spheres=True, point_size=point_size, lighting=False)
    if legend:  # the viewer's own legend of the eight states, top right
        from .legend import StateLegend

        lg = StateLegend(pl.renderer, font_size=12)
        w, h = pl.window_size
        rows, cols = pl.shape
        lg.place(w // cols, h // rows)
    if title:
        _title(pl, title)


def _title(pl, text: str) -> None:
    """A title in the subplot's upper left, in DejaVu Sans (matplotlib's), which has χ."""
    from pathlib import Path as _P

    import matplotlib

    font = _P(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
    kw = {"font_file": str(font)} if font.exists() else {}
    pl.add_text(text, font_size=11, color="black", position="upper_left", **kw)


def _input_points(pl, P3, title=""):
    from ._polydata import points_polydata

    pl.add_mesh(points_polydata(np.asarray(P3, dtype=np.float32)), color="#4a5670",
                point_size=2, render_points_as_spheres=False)
    if title:
        _title(pl, title)


def _save(pl, path: Path) -> None:
    from .export import write_png

    img = pl.screenshot(return_img=True)
    pl.close()
    write_png(path, img)


def _net_facts(res) -> dict:
    """The numbers a figure quotes about one run."""
    r = res.report()
    deg = np.bincount(res.snapshot.edges.ravel(), minlength=res.snapshot.n_units) \
        if len(res.snapshot.edges) else np.zeros(res.snapshot.n_units, np.int64)
    return {"converged": r["converged"], "homeomorphic": r["homeomorphic"],
            "signals": r["signals"], "units": r["units"], "edges": r["edges"],
            "triangles": r["triangles"], "euler": r["euler"], "orientable": r["orientable"],
            "components": r["components"], "genus": r["genus"], "counts": r["counts"],
            "all_degree_2": bool(len(deg) and (deg == 2).all()),
            "seconds": r["seconds"],
            "symptom": (r.get("diagnosis") or {}).get("symptom")}


def _chart(w=7.0, h=4.2):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _save_chart(fig, path: Path) -> None:
    from soam_core.export import atomic_open

    fig.tight_layout()
    with atomic_open(path, "wb") as fh:
        fig.savefig(fh, format="png")


# ============================================================================ Fig. 1
def helix_sample(windings: int, n: int, seed: int) -> np.ndarray:
    """``n`` points of the helical curve winding ``windings`` times round the built-in
    torus (R = 1, r = 0.4), at parameters drawn uniformly (one finite sample)."""
    t = np.sort(np.random.default_rng(seed).uniform(0.0, TWO_PI, n))
    return _helix(t, windings=windings)


def fig1(ctx) -> dict:
    """One helix sample, reconstructed as a curve (dim 1) and as a surface (dim 2)."""
    W, n = ctx.args.helix_windings, ctx.args.helix_points
    runs, contrast = {}, {}
    P = helix_sample(W, n, ctx.args.seed)
    ref = {1: make_shape("helix").reference, 2: make_shape("torus").reference}
    res_by_dim = {}
    for dim in (1, 2):
        src = PointSetSource(P, name=f"helix W={W}", dim_hint=dim, reference=ref[dim])
        res = sc.run(src, sc.preset("default").replace(dim=dim), seed=ctx.args.seed,
                     max_signals=ctx.args.fig1_budget)
        res_by_dim[dim] = (src, res)
        runs[f"dim{dim}"] = _net_facts(res)
    def spacing_of(src, windings):
        """Between windings (along the torus' major circle, at its inner and outer
        equator) and between neighbours along the curve, in working units."""
        return {"windings_inner": round(TWO_PI * 0.6 / windings * src.scale, 2),
                "windings_outer": round(TWO_PI * 1.4 / windings * src.scale, 2),
                "along_curve_median": round(float(src.spacing), 3)}

    def contrast_runs(windings, points, budget):
        Pc = helix_sample(windings, points, ctx.args.seed)
        got = {"windings": windings, "points": points, "budget": budget}
        for dim in (1, 2):
            src = PointSetSource(Pc, name=f"helix W={windings}", dim_hint=dim,
                                 reference=ref[dim])
            res = sc.run(src, sc.preset("default").replace(dim=dim), seed=ctx.args.seed,
                         max_signals=budget)
            got[f"dim{dim}"] = _net_facts(res)
        got["spacing"] = spacing_of(src, windings)
        return got

    if not ctx.args.quick:
        # the built-in shape's 8 windings: too far apart for a surface
        contrast = contrast_runs(8, 5000, min(ctx.args.fig1_budget, 2_000_000))
        # windings close enough, but a sample too sparse for the curve to resolve them
        sparse = contrast_runs(80, 20000, min(ctx.args.fig1_budget, 4_000_000))
    else:
        sparse = None
    src1 = res_by_dim[1][0]
    spacing = spacing_of(src1, W)
    pl = _plotter(3)
    pl.subplot(0, 0)
    _input_points(pl, src1.points, f"input: {n:,} points, helix winding {W} times")
    for col, dim in ((1, 1), (2, 2)):
        src, res = res_by_dim[dim]
        f = runs[f"dim{dim}"]
        pl.subplot(0, col)
        what = "curve" if dim == 1 else "surface"
        render_network(pl, res.snapshot.positions, res.snapshot.edges,
                       res.triangles, res.snapshot.states, point_size=4 if dim == 1 else 7,
                       title=f"dim {dim} ({what}): {f['units']:,} units, χ = {f['euler']}"
                             + (", all degree 2" if f["all_degree_2"] else ""),
                       legend=(col == 2))
    pl.link_views()
    pl.view_isometric()
    pl.camera.zoom(1.35)
    _save(pl, ctx.out / "fig1.png")
    return {"image": "fig1.png", "seed": ctx.args.seed, "windings": W, "points": n,
            "budget": ctx.args.fig1_budget, "spacing": spacing, "runs": runs,
            "contrast_8_windings": contrast or None, "contrast_sparse": sparse}


# ============================================================================ Fig. 8
class _HandNet:
    """A few units inside a real SOAM, built with the kernels' own ``add_unit`` and
    ``_add_edge`` (as the kernel-step tests do), so that a signal on unit 0 runs the
    very update rule of a run (``run_signals``, step 8)."""

    def __init__(self, P, edges, states, thr, params):
        P = np.asarray(P, dtype=np.float64)
        self.m = sc.SOAM(params, scale_to=None, random_state=0)
        self.m.partial_fit(P[:2])  # the two initial units; no signal processed
        st = self.m._st
        for x in P[2:]:
            K.add_unit(x, params.R, st["pos"], st["firing"], st["thr"], st["state"],
                       st["last_win"], st["alive"], st["counts"], st["deg"], self.m._cell,
                       st["head"], st["nxt"], st["prv"], st["bucket"], st["free"], st["cnt"],
                       self.m._grid_d)
        for i, j in edges:
            K._add_edge(st["nbr"], st["age"], st["deg"], i, j, st["lt"])
        for u, s in enumerate(states):
            st["counts"][st["state"][u]] -= 1
            st["state"][u] = s
            st["counts"][s] += 1
        st["thr"][:len(P)] = thr
        self.x = P[0]

    def win(self):
        self.m.partial_fit(self.x[None, :])
        st = self.m._st
        return float(st["thr"][0]), int(st["state"][0])


def fig8(ctx) -> dict:
    """Unit 0's insertion threshold, win after win, through the kernel: singular (its link
    is a star: habituation towards r_min), then regular (an octahedron of PATCH units:
    dishabituation towards R)."""
    p = sc.preset("default").replace(T_age=100_000, inactivity_limit=0, r_min_local=0.0)
    n_hab, n_dis = ctx.args.fig8_wins
    a = np.linspace(0, TWO_PI, 4, endpoint=False)
    star = np.vstack([[0.0, 0, 0], np.c_[10 * np.cos(a), 10 * np.sin(a), np.zeros(4)]])
    S = UnitState
    net = _HandNet(star, [(0, i) for i in range(1, 5)] + [(1, 2), (1, 3), (1, 4)],
                   [S.SINGULAR] + [S.HABITUATED] * 4, p.R, p)
    r = [p.R]
    states = []
    for _ in range(n_hab):
        t, s = net.win()
        r.append(t)
        states.append(s)
    octa = np.array([(0, 0, 10), (10, 0, 0), (0, 10, 0), (-10, 0, 0), (0, -10, 0),
                     (0, 0, -10)], dtype=np.float64)
    eq = [1, 2, 3, 4]
    oe = [(eq[k], eq[(k + 1) % 4]) for k in range(4)] + [(0, v) for v in eq] + \
        [(5, v) for v in eq]
    net2 = _HandNet(octa, oe, [S.PATCH] * 6, r[-1], p)
    for _ in range(n_dis):
        t, s = net2.win()
        r.append(t)
        states.append(s)
    r = np.array(r)
    hab_factor = (r[2] - p.r_min) / (r[1] - p.r_min)
    k0 = n_hab + p.recovery_wait + 1  # after the wait: the first regular win that recovers
    dis_factor = (p.R - r[k0 + 1]) / (p.R - r[k0])
    fig = _chart(7.0, 3.8)
    ax = fig.add_subplot(1, 1, 1)
    from soam_core.states import STATE_RGB as PAPER_RGB

    w = np.arange(len(r))
    ax.plot(w[:n_hab + 1], r[:n_hab + 1], color=np.array(PAPER_RGB[S.SINGULAR]) / 255, lw=2,
            label=f"singular winner: habituation, τ_r,hab = {p.tau_r_hab:g}")
    ax.plot(w[n_hab:], r[n_hab:], color=np.array(PAPER_RGB[S.PATCH]) / 255, lw=2,
            label=f"regular (patch) winner: dishabituation, τ_r,dis = {p.tau_r_dis:g}")
    ax.axhline(p.R, color="0.5", ls=":", lw=1)
    ax.axhline(p.r_min, color="0.5", ls=":", lw=1)
    ax.text(len(r) * 0.99, p.R, "R", va="bottom", ha="right", fontsize=9)
    ax.text(len(r) * 0.99, p.r_min, "r_min", va="bottom", ha="right", fontsize=9)
    ax.set_xlabel("wins of the unit")
    ax.set_ylabel("insertion threshold r")
    ax.set_xlim(0, len(r) - 1)
    ax.set_ylim(0, p.R * 1.08)
    ax.legend(loc="center right", fontsize=8, frameon=False)
    ax.set_title("Fig. 8: the threshold, as the kernel updates it (soam_core run_signals)",
                 fontsize=10)
    _save_chart(fig, ctx.out / "fig8.png")
    return {"image": "fig8.png", "R": p.R, "r_min": p.r_min, "tau_r_hab": p.tau_r_hab,
            "tau_r_dis": p.tau_r_dis, "wins_singular": n_hab, "wins_regular": n_dis,
            "recovery_wait": p.recovery_wait,
            "r_after_wait": round(float(r[min(k0 - 1, len(r) - 1)]), 4),
            "stayed_singular": bool(all(s == S.SINGULAR for s in states[:n_hab])),
            "stayed_patch": bool(all(s == S.PATCH for s in states[n_hab:])),
            "r_after_singular": round(float(r[n_hab]), 4), "r_end": round(float(r[-1]), 4),
            "factor_per_singular_win": round(float(hab_factor), 6),
            "factor_per_regular_win": round(float(dis_factor), 6),
            "expected_factors": [round(1 - p.alpha_r / p.tau_r_hab, 6),
                                 round(1 - p.alpha_r / p.tau_r_dis, 6)]}


# ============================================================================ Figs. 9, 11
def fig9(ctx) -> dict:
    """The bunny converged (every unit stable), and its units-per-state chart (Fig. 11)."""
    from soam_core._bench_plot import write_units_chart

    path = TEST_DATA / "bunny.ply"
    src = sc.load_input(str(path))
    out = {"input": f"tests/data/{path.name}", "vertices": src.n_points, "runs": {}}
    for name in ("default", "paper"):
        st = start_run(src, sc.preset(name).replace(dim=2), seed=ctx.args.seed,
                       max_signals=ctx.args.fig9_budget, batch=ctx.args.fig9_batch)
        res = finish_run(advance(st))
        f = _net_facts(res)
        f["stable_fraction"] = round(res.snapshot.stable_fraction, 4)
        out["runs"][name] = f
        if name == "default":
            best = res
            write_units_chart(ctx.out / "fig11.png", res.history,
                              title=f"Fig. 11: bunny, units per state (seed {ctx.args.seed}, "
                                    f"batches of {ctx.args.fig9_batch:,} signals)",
                              first_convergence=res.first_convergence
                              if res.first_convergence >= 0 else None)
    f = out["runs"]["default"]
    pl = _plotter(1, panel=(760, 640))
    render_network(pl, best.snapshot.positions, best.snapshot.edges, best.triangles,
                   best.snapshot.states, point_size=7,
                   title=f"Fig. 9: bunny, {f['units']} units, "
                         f"{'all stable' if f['stable_fraction'] == 1 else 'not all stable'}, "
                         f"χ = {f['euler']}, after {f['signals']:,} signals")
    pl.camera_position = "xy"
    pl.camera.zoom(1.1)
    _save(pl, ctx.out / "fig9.png")
    out.update(image="fig9.png", chart="fig11.png", seed=ctx.args.seed,
               batch=ctx.args.fig9_batch, budget=ctx.args.fig9_budget)
    return out


# ============================================================================ Fig. 10
def fig10(ctx) -> dict:
    path = ctx.meshes / "heptoroid.ply"
    if not path.exists():
        return ctx.skip("fig10", f"{path}: not found (the development meshes are not on CI; "
                                 "give --meshes DIR)")
    src = sc.load_input(str(path), sampling=ctx.args.fig10_sampling)
    p = sc.preset("default").replace(dim=2, R=ctx.args.fig10_R)
    res = sc.run(src, p, seed=ctx.args.seed, max_signals=ctx.args.fig10_budget)
    f = _net_facts(res)
    pl = _plotter(1, panel=(900, 640))
    render_network(pl, res.snapshot.positions, res.snapshot.edges, res.triangles,
                   res.snapshot.states, point_size=4,
                   title=f"Fig. 10: heptoroid (genus 22), {f['units']:,} units, χ = {f['euler']}, "
                         f"{'homeomorphic' if f['homeomorphic'] else 'NOT homeomorphic'}, "
                         f"{f['signals']:,} signals")
    pl.view_isometric()
    pl.camera.zoom(1.15)
    _save(pl, ctx.out / "fig10.png")
    ref = src.reference
    return {"image": "fig10.png", "input": "heptoroid.ply", "vertices": src.n_points,
            "reference": {"euler": ref.euler, "genus": ref.genus},
            "settings": {"sampling": ctx.args.fig10_sampling, "R": ctx.args.fig10_R,
                         "preset": "default", "seed": ctx.args.seed,
                         "budget": ctx.args.fig10_budget},
            "run": f}


# ============================================================================ Fig. 12
def _tri_set(snap):
    return {tuple(sorted(map(int, t))) for t in snap.triangles}


def _find_flip(prev, cur):
    """An edge (a, b) of ``prev`` replaced in ``cur`` by (c, d), the other diagonal of its
    two triangles, the four units all stable in ``prev``; or None."""
    e0 = {tuple(map(int, e)) for e in prev.edges}
    e1 = {tuple(map(int, e)) for e in cur.edges}
    gone, new = e0 - e1, e1 - e0
    if not gone or not new:
        return None
    t0, t1 = _tri_set(prev), _tri_set(cur)
    for a, b in sorted(gone):
        for c, d in sorted(new):
            if len({a, b, c, d}) < 4:
                continue
            before = {tuple(sorted(x)) for x in ((a, b, c), (a, b, d))}
            after = {tuple(sorted(x)) for x in ((c, d, a), (c, d, b))}
            if before <= t0 and after <= t1 and \
                    all(prev.states[u] == UnitState.PATCH for u in (a, b, c, d)):
                return a, b, c, d
    return None


def catch_edge_flip(src, params, seed, *, step=1000, watch=3_000_000, warmup=20_000,
                    memory=40):
    """Feed a fresh network ``step`` signals at a time (at most ``watch`` signals, after
    ``warmup``) until one edge of the network has been replaced by the other diagonal of
    its two triangles, the four units all stable before: an edge flip (the paper's
    Fig. 12).  A flip takes a few thousand signals (the new edge makes the units singular,
    the old one ages out), so each look is compared with the last ``memory`` looks since
    a unit was last inserted or removed (which renumbers the snapshot).
    Returns (before, middle, after, info) or None; ``middle`` is the first look in
    between that has both diagonals (or None)."""
    from collections import deque

    st = start_run(src, params, seed=seed, max_signals=warmup)
    advance(st)
    m = st.model
    past = deque([m.snapshot()], maxlen=memory)
    fed = m.n_signals_
    while fed < watch:
        feed(m, src, step, st.rng)
        fed += step
        cur = m.snapshot()
        last = past[-1]
        if cur.stats["insertions"] != last.stats["insertions"] or \
                cur.stats["removals"] != last.stats["removals"]:
            past.clear()
            past.append(cur)
            continue
        for k, prev in enumerate(past):  # the oldest first: the whole flip, stable to stable
            q = _find_flip(prev, cur)
            if q is not None:
                a, b, c, d = q
                conv = m.first_convergence_
                between = [{"signals": snap.signals,
                            "states": [STATE_NAMES[snap.states[u]] for u in (a, c, b, d)],
                            "old_edge": bool(((snap.edges == (min(a, b), max(a, b)))
                                              .all(axis=1)).any()),
                            "new_edge": bool(((snap.edges == (min(c, d), max(c, d)))
                                              .all(axis=1)).any())}
                           for snap in list(past)[k + 1:]]
                mids = [snap for snap, x in zip(list(past)[k + 1:], between)
                        if x["old_edge"] and x["new_edge"]]
                return prev, (mids[0] if mids else None), cur, {"first_convergence": conv if conv >= 0 else None,
                                   "between": between,
                                   "signals_before": prev.signals,
                                   "signals_after": cur.signals, "gone": [a, b],
                                   "new": [c, d], "quad": [a, c, b, d],
                                   "states_before": [STATE_NAMES[prev.states[u]]
                                                     for u in (a, c, b, d)],
                                   "states_after": [STATE_NAMES[cur.states[u]]
                                                    for u in (a, c, b, d)]}
        past.append(cur)
    return None


def fig12(ctx) -> dict:
    path = TEST_DATA / "torus.ply"
    src = sc.load_input(str(path))
    p = sc.preset(ctx.args.fig12_preset).replace(dim=2)
    got = catch_edge_flip(src, p, ctx.args.seed, watch=ctx.args.fig12_watch)
    if got is None:
        return ctx.skip("fig12", f"no edge flip among stable units within "
                                 f"{ctx.args.fig12_watch:,} signals")
    before, mid, after, info = got
    a, c, b, d = info["quad"]
    quad = np.array([a, b, c, d])
    centre = before.positions[quad].mean(axis=0)
    n1 = np.cross(before.positions[b] - before.positions[a], before.positions[c] - before.positions[a])
    n1 /= np.linalg.norm(n1) + 1e-12
    # the neighbourhood: units within 2.5 edge lengths of the quad's centre
    L = np.linalg.norm(before.positions[a] - before.positions[b])
    looks = [(before, [(a, b)], "before")]
    if mid is not None:
        looks.append((mid, [(a, b), (c, d)], "both diagonals"))
    looks.append((after, [(c, d)], "after"))
    pl = _plotter(len(looks), panel=(520, 500))
    for col, (snap, flip, label) in enumerate(looks):
        near = np.linalg.norm(snap.positions - centre, axis=1) < 2.5 * L
        keep = np.flatnonzero(near)
        remap = -np.ones(snap.n_units, np.int64)
        remap[keep] = np.arange(len(keep))
        E = snap.edges[near[snap.edges].all(axis=1)]
        T = snap.triangles[near[snap.triangles].all(axis=1)] if len(snap.triangles) else \
            np.zeros((0, 3), np.int64)
        two = [t for t in T if any(set(map(int, t)) >= set(e) for e in flip)
               and set(map(int, t)) <= set(map(int, quad))]
        pl.subplot(0, col)
        render_network(pl, snap.positions[keep], remap[E], remap[np.array(two, dtype=np.int64)]
                       if two else np.zeros((0, 3), np.int64), snap.states[keep],
                       point_size=12, highlight=remap[np.array(flip)], face_opacity=0.6,
                       title=f"{label}: signal {snap.signals:,}",
                       legend=(col == len(looks) - 1))
        pl.camera.focal_point = centre
        pl.camera.position = centre + n1 * 6 * L
        pl.camera.up = tuple((before.positions[a] - before.positions[b]) / L)
    _save(pl, ctx.out / "fig12.png")
    info.update(image="fig12.png", input="tests/data/torus.ply", preset=ctx.args.fig12_preset,
                seed=ctx.args.seed, units=before.n_units)
    return info


# ============================================================================ Fig. 13
def _klein3d_intersection_distance(src, P):
    """Distance (working units) of each point from the self-intersection of the built-in
    figure-8 Klein bottle: the circle of radius a = 2 in the plane z = 0."""
    X = np.asarray(P) / src.scale + src.offset
    rho = np.hypot(X[:, 0], X[:, 1])
    return np.hypot(rho - 2.0, X[:, 2]) * src.scale


def fig13(ctx) -> dict:
    from ._polydata import make_projection

    s3 = make_shape("klein3d")
    r3 = sc.run(s3, sc.preset("default").replace(dim=2), seed=ctx.args.seed,
                max_signals=ctx.args.fig13_budget)
    f3 = _net_facts(r3)
    dist = _klein3d_intersection_distance(s3, r3.snapshot.positions)
    sing = r3.snapshot.states == UnitState.SINGULAR
    f3["singular"] = int(sing.sum())
    f3["singular_median_distance"] = round(float(np.median(dist[sing])), 2) if sing.any() else None
    f3["all_median_distance"] = round(float(np.median(dist)), 2)
    f3["singular_within_10"] = round(float((dist[sing] < 10.0).mean()), 3) if sing.any() else None
    f3["all_within_10"] = round(float((dist < 10.0).mean()), 3)
    s4 = make_shape("klein4d")
    r4 = sc.run(s4, sc.preset("default").replace(dim=2), seed=ctx.args.seed,
                max_signals=ctx.args.fig13_budget)
    f4 = _net_facts(r4)
    proj = make_projection("pca", 4, s4.display_points(20000, seed=0))
    pl = _plotter(2, panel=(640, 560))
    pl.subplot(0, 0)
    # the half y < 0 of the bottle, seen from the cut: the figure-8 sections and their
    # crossing point, where the self-intersection circle passes
    snap = r3.snapshot
    P = snap.positions
    yc = (0.0 - s3.offset[1]) * s3.scale
    keep = P[:, 1] < yc
    remap = -np.ones(len(P), np.int64)
    remap[keep] = np.arange(keep.sum())
    E = snap.edges[keep[snap.edges].all(axis=1)]
    T = r3.triangles[keep[r3.triangles].all(axis=1)]
    render_network(pl, P[keep], remap[E], remap[T], snap.states[keep], point_size=8,
                   title=f"Klein bottle in R^3 (half, cut open): {f3['singular']} singular of "
                         f"{f3['units']} units,\nmedian distance from the self-intersection "
                         f"{f3['singular_median_distance']} (all units "
                         f"{f3['all_median_distance']})", legend=False)
    pl.view_xz(negative=True)
    pl.camera.Elevation(25)
    pl.camera.zoom(1.15)
    pl.subplot(0, 1)
    render_network(pl, proj(r4.snapshot.positions), r4.snapshot.edges, r4.triangles,
                   r4.snapshot.states, point_size=7, face_opacity=0.55,
                   title=f"in R^4 (PCA projection): {f4['units']} units, χ = {f4['euler']}, "
                         f"{'orientable' if f4['orientable'] else 'non-orientable'}")
    pl.view_isometric()
    _save(pl, ctx.out / "fig13.png")
    fig = _chart(6.0, 3.2)
    ax = fig.add_subplot(1, 1, 1)
    from soam_core.states import STATE_RGB as PAPER_RGB

    bins = np.linspace(0, max(1.0, float(dist.max())), 40)
    ax.hist(dist[~sing], bins=bins, color="0.6", label="other units")
    ax.hist(dist[sing], bins=bins, color=np.array(PAPER_RGB[UnitState.SINGULAR]) / 255,
            alpha=0.85, label="singular units")
    ax.set_xlabel("distance from the self-intersection circle (working units, R = 25)")
    ax.set_ylabel("units")
    ax.legend(fontsize=8, frameon=False)
    ax.set_title(f"Fig. 13 (R^3): where the singular units are, after "
                 f"{f3['signals']:,} signals", fontsize=10)
    _save_chart(fig, ctx.out / "fig13_distance.png")
    return {"image": "fig13.png", "chart": "fig13_distance.png", "seed": ctx.args.seed, "budget": ctx.args.fig13_budget,
            "klein3d": f3, "klein4d": f4}


# ============================================================================ §V.D noise
def noise(ctx) -> dict:
    sigmas = ctx.args.noise_sigmas
    seeds = list(range(ctx.args.noise_seeds))
    rows = []
    for mesh in ctx.args.noise_meshes:
        src = sc.load_input(str(TEST_DATA / f"{mesh}.ply"))
        for s in sigmas:
            for seed in seeds:
                res = sc.run(src, sc.preset("default").replace(dim=2, noise=s), seed=seed,
                             max_signals=ctx.args.noise_budget)
                f = _net_facts(res)
                rows.append({"mesh": mesh, "sigma": s, "seed": seed,
                             "homeomorphic": bool(f["homeomorphic"]),
                             "converged": f["converged"], "signals": f["signals"],
                             "units": f["units"], "singular": f["counts"]["singular"],
                             "euler": f["euler"], "symptom": f["symptom"]})
                ctx.log(f"  noise {mesh} σ={s:g} seed {seed}: "
                        f"{'homeomorphic' if f['homeomorphic'] else f['symptom']}, "
                        f"{f['signals']:,} signals, {f['units']} units")
    table = []
    for mesh in ctx.args.noise_meshes:
        for s in sigmas:
            rs = [r for r in rows if r["mesh"] == mesh and r["sigma"] == s]
            ok = [r for r in rs if r["homeomorphic"]]
            table.append({"mesh": mesh, "sigma": s, "homeomorphic": len(ok), "runs": len(rs),
                          "median_signals": int(np.median([r["signals"] for r in ok])) if ok
                          else None,
                          "median_units": int(np.median([r["units"] for r in rs])),
                          "median_singular": int(np.median([r["singular"] for r in rs]))})
    fig = _chart(9.0, 3.6)
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    styles = [("o", "-", 8), ("s", "--", 6), ("^", ":", 5), ("D", "-.", 4)]
    for k, mesh in enumerate(ctx.args.noise_meshes):
        t = [x for x in table if x["mesh"] == mesh]
        mk, ls, ms = styles[k % len(styles)]
        ax1.plot([x["sigma"] for x in t], [x["homeomorphic"] / x["runs"] for x in t],
                 marker=mk, ls=ls, ms=ms, label=mesh)
        ax2.plot([x["sigma"] for x in t], [x["median_singular"] for x in t], marker=mk,
                 ls=ls, ms=ms, label=mesh)
    ax1.set_xlabel("σ (working units; R = 25)")
    ax1.set_ylabel(f"homeomorphic rate ({len(seeds)} seeds)")
    ax1.set_ylim(-0.05, 1.05)
    ax2.set_xlabel("σ (working units)")
    ax2.set_ylabel("singular units at the end (median)")
    for ax in (ax1, ax2):
        ax.grid(True, color="0.9")
        ax.legend(fontsize=8, frameon=False)
    fig.suptitle(f"§V.D: Gaussian noise on the signals, budget {ctx.args.noise_budget:,} "
                 "signals a run", fontsize=10)
    _save_chart(fig, ctx.out / "noise.png")
    return {"image": "noise.png", "sigmas": sigmas, "seeds": seeds,
            "meshes": ctx.args.noise_meshes, "budget": ctx.args.noise_budget,
            "table": table, "rows": rows}


# ============================================================================ §V test set
def testset(ctx) -> dict:
    from soam_core.bench import Job, run_job

    if not ctx.meshes.is_dir() or not any(ctx.meshes.glob("*.ply")):
        return ctx.skip("testset", f"{ctx.meshes}: no meshes there (the development meshes "
                                   "are not on CI; give --meshes DIR)")
    files = sorted(ctx.meshes.glob("*.ply"))
    if ctx.args.testset_limit:
        files = files[:ctx.args.testset_limit]
    rows = []
    k = 0
    for f in files:
        for seed in range(ctx.args.testset_seeds):
            job = Job(index=k, id=f"{k:03d}", input=str(f), label=f.stem, seed=seed,
                      preset="default", overrides=(), pset=0,
                      max_signals=ctx.args.testset_budget, sampling=ctx.args.testset_sampling)
            k += 1
            r = run_job(job)["row"]
            rows.append({"mesh": f.stem, "seed": seed, "genus": r.get("ref_genus"),
                         "euler_ref": r.get("ref_euler"), "homeomorphic": bool(r.get("homeomorphic")),
                         "converged": bool(r.get("converged")), "signals": r.get("signals"),
                         "units": r.get("units"), "euler": r.get("euler"),
                         "symptom": r.get("symptom"), "status": r.get("status"),
                         "false_certificate": bool(r.get("converged") and not r.get("homeomorphic"))})
            ctx.log(f"  testset {f.stem} seed {seed}: "
                    f"{'homeomorphic' if rows[-1]['homeomorphic'] else rows[-1]['symptom']}")
    n_ok = sum(r["homeomorphic"] for r in rows)
    meshes_ok = sorted({r["mesh"] for r in rows if r["homeomorphic"]})
    fig = _chart(9.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    names = [f.stem for f in files]
    order = sorted(names, key=lambda m: (next((r["genus"] for r in rows if r["mesh"] == m), 0) or 0, m))
    rate = [np.mean([r["homeomorphic"] for r in rows if r["mesh"] == m]) for m in order]
    from soam_core.states import STATE_RGB as PAPER_RGB

    ax.bar(range(len(order)), rate, color=np.array(PAPER_RGB[UnitState.PATCH]) / 255)
    ax.set_xticks(range(len(order)))
    ax.set_xticklabels(order, rotation=90, fontsize=7)
    ax.set_ylabel(f"homeomorphic ({ctx.args.testset_seeds} seed"
                  f"{'s' if ctx.args.testset_seeds != 1 else ''})")
    ax.set_ylim(0, 1.05)
    ax.set_title(f"§V test set: {n_ok} of {len(rows)} runs homeomorphic "
                 f"({ctx.args.testset_sampling}, defaults, {ctx.args.testset_budget:,} signals; "
                 "sorted by genus)", fontsize=10)
    _save_chart(fig, ctx.out / "testset.png")
    return {"image": "testset.png", "meshes": len(files), "seeds": ctx.args.testset_seeds,
            "budget": ctx.args.testset_budget, "sampling": ctx.args.testset_sampling,
            "runs": len(rows), "homeomorphic": n_ok, "meshes_homeomorphic": len(meshes_ok),
            "false_certificates": sum(r["false_certificate"] for r in rows), "rows": rows}


# ============================================================================ the command
class _Ctx:
    def __init__(self, args):
        self.args = args
        self.out = Path(args.out)
        self.meshes = Path(args.meshes)
        self.quiet = args.quiet

    def log(self, msg):
        if not self.quiet:
            print(msg, file=sys.stderr, flush=True)

    def skip(self, name, why):
        self.log(f"soam-figures: {name} skipped: {why}")
        return {"skipped": why}


RUNNERS = {"fig1": fig1, "fig8": fig8, "fig9": fig9, "fig10": fig10, "fig12": fig12,
           "fig13": fig13, "noise": noise, "testset": testset}


def _floats(text):
    try:
        return [float(x) for x in str(text).split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected numbers like 0,0.5,1") from None


def _count(text):
    try:
        v = int(float(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: not a number") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be at least 1")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="soam-figures",
        description="Regenerate the paper's figures and claims (Piastra 2009) from this "
                    "implementation's runs: PNGs and summary.json in --out; 'doc' writes "
                    "docs/PAPER.md from the summary.")
    p.add_argument("figures", nargs="*", default=["all"], metavar="FIG",
                   help=f"{' '.join(FIGURES)}, fig11 (= fig9), all, or doc (default: all)")
    p.add_argument("--out", default="paper_figures", help="output folder (default %(default)s)")
    p.add_argument("--meshes", default=os.environ.get("SOAM_MESHES", str(DEFAULT_MESHES)),
                   help="the development meshes, for fig10 and testset (default %(default)s)")
    p.add_argument("--doc", default=None, metavar="FILE.md",
                   help="also write this Markdown page from the summary (e.g. docs/PAPER.md)")
    p.add_argument("--seed", type=int, default=0, help="seed of every figure's run (default 0)")
    p.add_argument("--quick", action="store_true", help="fig1 without the 8-winding contrast")
    p.add_argument("--quiet", action="store_true")
    g = p.add_argument_group("budgets and settings")
    g.add_argument("--helix-windings", type=_count, default=64)
    g.add_argument("--helix-points", type=_count, default=40_000)
    g.add_argument("--fig1-budget", type=_count, default=10_000_000)
    g.add_argument("--fig8-wins", type=_count, nargs=2, default=[250, 1000],
                   metavar=("SINGULAR", "REGULAR"))
    g.add_argument("--fig9-budget", type=_count, default=10_000_000)
    g.add_argument("--fig9-batch", type=_count, default=5_000,
                   help="signals between two points of the Fig. 11 chart (default %(default)s)")
    g.add_argument("--fig10-budget", type=_count, default=20_000_000)
    g.add_argument("--fig10-R", type=float, default=25.0)
    g.add_argument("--fig10-sampling", default="surface", choices=("vertices", "surface"))
    g.add_argument("--fig12-preset", default="default", choices=tuple(sc.PRESETS))
    g.add_argument("--fig12-watch", type=_count, default=3_000_000,
                   help="signals to watch for an edge flip after convergence")
    g.add_argument("--fig13-budget", type=_count, default=3_000_000)
    g.add_argument("--noise-sigmas", type=_floats, default=[0.0, 1.0, 2.0, 3.0, 4.0, 6.0, 8.0])
    g.add_argument("--noise-seeds", type=_count, default=3)
    g.add_argument("--noise-budget", type=_count, default=3_000_000)
    g.add_argument("--noise-meshes", type=lambda s: s.split(","),
                   default=["torus", "spot", "eight"], help="meshes of tests/data")
    g.add_argument("--testset-seeds", type=_count, default=1)
    g.add_argument("--testset-budget", type=_count, default=10_000_000)
    g.add_argument("--testset-sampling", default="vertices", choices=("vertices", "surface"))
    g.add_argument("--testset-limit", type=int, default=0, help="only the first N meshes")
    return p


def _load_summary(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {"figures": {}}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    names = []
    want_doc = False
    for f in args.figures:
        f = ALIASES.get(f, f)
        if f == "all":
            names.extend(FIGURES)
        elif f == "doc":
            want_doc = True
        elif f in FIGURES:
            names.append(f)
        else:
            print(f"soam-figures: error: unknown figure {f!r}; choose from "
                  f"{', '.join(FIGURES)}, fig11, all, doc", file=sys.stderr)
            return 2
    n_hab, n_dis = args.fig8_wins
    wait = sc.preset("default").recovery_wait
    if n_hab < 2 or n_dis < wait + 2:
        # Fig. 8 measures one habituating win's factor (the 2nd) and the first recovering win
        # after the wait, so it needs those wins to exist
        print(f"soam-figures: error: --fig8-wins {n_hab} {n_dis}: give at least 2 singular "
              f"wins and {wait + 2} regular ones (the threshold recovers only after "
              f"{wait} regular wins in a row)", file=sys.stderr)
        return 2
    for n in ("noise_meshes",):
        for m in getattr(args, n):
            if not (TEST_DATA / f"{m}.ply").exists():
                print(f"soam-figures: error: --noise-meshes: {m}.ply is not in {TEST_DATA}",
                      file=sys.stderr)
                return 2
    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        print(f"soam-figures: error: --out {out}: cannot create the folder ({e.strerror})",
              file=sys.stderr)
        return 2
    ctx = _Ctx(args)
    summary_path = out / "summary.json"
    summary = _load_summary(summary_path)
    summary.setdefault("figures", {})
    t_all = time.perf_counter()
    for n in dict.fromkeys(names):
        ctx.log(f"soam-figures: {n} ...")
        t0 = time.perf_counter()
        entry = RUNNERS[n](ctx)
        entry["wall_seconds"] = round(time.perf_counter() - t0, 1)
        entry["command"] = shlex.join(["soam-figures", n, *_settings_argv(args, n)])
        summary["figures"][n] = entry
        summary["soam_version"] = sc.__version__
        atomic_write_text(summary_path, json.dumps(summary, indent=1, default=json_default) + "\n")
        ctx.log(f"soam-figures: {n} done in {entry['wall_seconds']} s"
                + (f" (skipped: {entry['skipped']})" if "skipped" in entry else ""))
    if names:
        summary["last_run"] = {"figures": list(dict.fromkeys(names)),
                               "wall_seconds": round(time.perf_counter() - t_all, 1),
                               "finished": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
        atomic_write_text(summary_path, json.dumps(summary, indent=1, default=json_default) + "\n")
    if want_doc or args.doc:
        doc = Path(args.doc or "docs/PAPER.md")
        write_paper_doc(summary, doc, images=os.path.relpath(out, doc.parent))
        ctx.log(f"soam-figures: wrote {doc}")
    return 0


def _settings_argv(args, name) -> list[str]:
    """The options that matter to figure ``name``, as given."""
    keys = {"fig1": ["helix_windings", "helix_points", "fig1_budget"],
            "fig8": ["fig8_wins"], "fig9": ["fig9_budget", "fig9_batch"],
            "fig10": ["fig10_budget", "fig10_R", "fig10_sampling"],
            "fig12": ["fig12_preset", "fig12_watch"], "fig13": ["fig13_budget"],
            "noise": ["noise_sigmas", "noise_seeds", "noise_budget", "noise_meshes"],
            "testset": ["testset_seeds", "testset_budget", "testset_sampling"]}[name]
    out = ["--seed", str(args.seed)]
    for k in keys:
        v = getattr(args, k)
        opt = "--" + k.replace("_", "-")
        if isinstance(v, list):
            out += [opt] + ([",".join(f"{x:g}" if isinstance(x, float) else str(x) for x in v)]
                            if k not in ("fig8_wins",) else [str(x) for x in v])
        else:
            out += [opt, str(v)]
    return out


from ._paper_doc import write_paper_doc  # noqa: E402  (the page's text lives there)

if __name__ == "__main__":
    sys.exit(main())
