"""Tracking a moving, deforming input: SOAM on non-stationary manifolds.

A :class:`TrackSource` is a sequence of frames, each a :class:`~soam_core.sources.Source`
in one shared working frame (the 256 box of the whole sequence, so positions
stay comparable from frame to frame).  :func:`track` feeds one network, never
reset, ``signals_per_frame`` signals of each frame in turn and reads out, per
frame, how many signals it took to re-converge and the topology it reached,
against the frame's own.

Frames come from files (:func:`load_sequence`: a folder, a glob or a list of
meshes or point clouds, in name order) or from a built-in morph
(:func:`make_morph`):

- ``rigid``: any input moved rigidly, by ``step`` working units along x and
  ``turn`` degrees about the z axis through its centre, per frame;
- ``torus-fill``: a torus whose hole fills in (genus 1 -> 0);
- ``spheres-merge``: two spheres that approach and merge (2 components -> 1).

The two topology changes are level sets of smooth implicit functions (a
polynomial torus minus a Gaussian bump in its hole; two Gaussian metaballs).
Each frame's level set is meshed by marching tetrahedra (a consistent
triangulation of the grid: a closed 2-manifold, never self-intersecting),
its reference topology is computed from that mesh, and signals are drawn
afresh, area-uniformly on the mesh and projected onto the exact level set.
"""

from __future__ import annotations

import glob as _glob
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import _kernels as K
from .io import INPUT_EXTENSIONS, InputError, load_input
from .params import SOAMParams
from .runner import RunResult, RunState, feed, finish_run, start_run
from .sources import BOX_SIDE, Source, _blend, _triangle_weights
from .states import UnitState
from .topology import Topology, analyse, homeomorphic, orient_triangles

__all__ = ["marching_tetrahedra", "ImplicitFrame", "Reframed", "RigidFrame", "TrackSource",
           "MORPHS", "make_morph", "load_sequence", "FrameReadout", "TrackResult", "track",
           "frame_params", "frame_gap", "follow_rate", "unit_positions", "NEVER"]

#: ``convergence_hold`` given to the network while tracking, so that the kernel
#: never stops a batch at convergence: frames advance by signals, not by state.
NEVER = 10 ** 9


# ============================================================================ meshing
# the six tetrahedra of a cube around its diagonal 0-6 (Kuhn): consistent
# between neighbouring cubes, so the level set's mesh is a closed manifold
_CUBE = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0),
                  (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)])
_TETS = np.array([(0, 1, 2, 6), (0, 2, 3, 6), (0, 3, 7, 6), (0, 7, 4, 6), (0, 4, 5, 6),
                  (0, 5, 1, 6)])


def _tet_table():
    """Per inside-mask (4 bits): triangles as triples of tetrahedron edges (i, j)."""
    table = {}
    for m in range(1, 15):
        ins = [i for i in range(4) if m >> i & 1]
        out = [i for i in range(4) if not m >> i & 1]
        if len(ins) == 1 or len(out) == 1:
            a = ins[0] if len(ins) == 1 else out[0]
            o = out if len(ins) == 1 else ins
            table[m] = [[(a, o[0]), (a, o[1]), (a, o[2])]]
        else:
            i, j = ins
            k, l = out
            table[m] = [[(i, k), (i, l), (j, l)], [(i, k), (j, l), (j, k)]]
    return table


_TABLE = _tet_table()


def marching_tetrahedra(fn: Callable[[np.ndarray], np.ndarray], lo, hi, h: float):
    """The level set ``fn = 0`` in the box [lo, hi] as a triangle mesh ``(V, F)``.

    ``fn`` maps (n, 3) points to (n,) values, negative inside.  The grid has
    spacing about ``h``; grid values that are exactly zero are nudged outside,
    so every vertex lies inside an edge and the mesh is a closed 2-manifold
    wherever the level set stays inside the box.  Triangles face up the
    gradient of ``fn`` (outward).
    """
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    n = np.maximum(2, np.ceil((hi - lo) / h).astype(int) + 1)
    axes = [np.linspace(lo[i], hi[i], n[i]) for i in range(3)]
    G = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    val = np.asarray(fn(G), dtype=np.float64)
    val[val == 0] = 1e-12
    sign = (val < 0).reshape(n)
    # cubes with corners on both sides
    nc = n - 1
    corner = np.stack([sign[dx:dx + nc[0], dy:dy + nc[1], dz:dz + nc[2]]
                       for dx, dy, dz in _CUBE], axis=-1)
    anyin, allin = corner.any(-1), corner.all(-1)
    ci = np.argwhere(anyin & ~allin)
    if len(ci) == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    gid = ((ci[:, None, :] + _CUBE[None]) * np.array([n[1] * n[2], n[2], 1])).sum(-1)  # (c, 8)
    tet = gid[:, _TETS].reshape(-1, 4)  # (6c, 4) grid vertex ids
    tv = val[tet]
    mask = ((tv < 0) * np.array([1, 2, 4, 8])).sum(1)
    ekeys = []
    for m, tris in _TABLE.items():
        sel = tet[mask == m]
        if not len(sel):
            continue
        for tri in tris:
            ends = np.stack([np.stack([sel[:, i], sel[:, j]], axis=1) for i, j in tri], axis=1)
            ekeys.append(ends)  # (t, 3, 2)
    E = np.concatenate(ekeys)
    a = np.minimum(E[..., 0], E[..., 1])
    b = np.maximum(E[..., 0], E[..., 1])
    key = a * len(val) + b
    uniq, inv = np.unique(key.ravel(), return_inverse=True)
    ua, ub = uniq // len(val), uniq % len(val)
    va, vb = val[ua], val[ub]
    s = (va / (va - vb))[:, None]
    V = G[ua] + s * (G[ub] - G[ua])
    F = inv.reshape(-1, 3).astype(np.int64)
    # orient outward, up the gradient: each vertex's edge points from its lower to its
    # higher end
    grad_dir = np.sign(vb - va)[:, None] * (G[ub] - G[ua])
    fnrm = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    gd = grad_dir[F].sum(axis=1)
    flip = (fnrm * gd).sum(1) < 0
    F[flip] = F[flip][:, [0, 2, 1]]
    return V, F


def _tri_areas(V, F):
    return 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]),
                                axis=1)


# ============================================================================ frames
class ImplicitFrame(Source):
    """One frame of an implicit morph: the level set ``fn = 0``, meshed, with signals
    drawn area-uniformly on the mesh and projected onto the exact level set, in
    the working frame ``(scale, offset)``.  Normals are the field's gradient."""

    def __init__(self, fn, V, F, *, name, scale, offset, newton: int = 2):
        self.fn = fn
        self.V = np.asarray(V, dtype=np.float64)
        self.faces = np.asarray(F, dtype=np.int64)
        self.name = name
        self.ambient_dim = 3
        self.dim_hint = 2
        self.scale = float(scale)
        self.offset = np.asarray(offset, dtype=np.float64)
        self.reference = analyse(len(self.V), np.zeros((0, 2), np.int64), self.faces, 2)
        area = _tri_areas(self.V, self.faces)
        self._cdf = np.cumsum(area) / area.sum()
        self.newton = newton
        self.sampling = "surface"

    def _grad(self, X, eps=1e-5):
        g = np.empty_like(X)
        for i in range(3):
            d = np.zeros(3)
            d[i] = eps
            g[:, i] = (self.fn(X + d) - self.fn(X - d)) / (2 * eps)
        return g

    def _draw_original(self, n, rng):
        t = np.minimum(np.searchsorted(self._cdf, rng.random(n)), len(self.faces) - 1)
        F = self.faces[t]
        X = _blend(self.V, _triangle_weights(rng, n), F[:, 0], F[:, 1], F[:, 2])
        for _ in range(self.newton):  # onto the exact level set
            g = self._grad(X)
            g2 = np.maximum((g * g).sum(1), 1e-300)
            X = X - (self.fn(X) / g2)[:, None] * g
        g = self._grad(X)
        N = g / np.maximum(np.linalg.norm(g, axis=1, keepdims=True), 1e-300)
        return X, N

    def sample_full(self, n, rng, jitter=0.0, weighted=False, spread=0.0, vertex_jitter=0.0,
                    lift=0.0, normal_scale=0.0):
        X, N = self._draw_original(n, rng)
        W = np.ascontiguousarray((X - self.offset) * self.scale)
        return W, np.full(n, np.inf), np.zeros(n), N

    def sample(self, n, rng):
        X, L, _, _ = self.sample_full(n, rng)
        return X, L

    def bbox(self):
        return self.V.min(axis=0), self.V.max(axis=0)


class Reframed(Source):
    """A source re-expressed in another working frame (the sequence's shared one)."""

    def __init__(self, src: Source, scale: float, offset):
        self.src = src
        self.name = src.name
        self.ambient_dim = src.ambient_dim
        self.dim_hint = src.dim_hint
        self.reference = src.reference
        self.expect_manifold = src.expect_manifold
        self.faces = getattr(src, "faces", None)
        self.sampling = getattr(src, "sampling", "vertices")
        self.normals_estimated = getattr(src, "normals_estimated", False)
        self.n_points = src.n_points
        self.scale = float(scale)
        self.offset = np.asarray(offset, dtype=np.float64)
        self._k = self.scale / src.scale
        self.spacing = None if src.spacing is None else src.spacing * self._k

    def _map(self, X):
        return np.ascontiguousarray((X / self.src.scale + self.src.offset - self.offset)
                                    * self.scale)

    def sample_full(self, n, rng, jitter=0.0, weighted=False, spread=0.0, vertex_jitter=0.0,
                    lift=0.0, normal_scale=0.0):
        # lengths of this frame are _k times the source's: its lift and scale shrink by _k
        X, L, S, N = self.src.sample_full(n, rng, jitter=jitter, weighted=weighted, spread=spread,
                                          vertex_jitter=vertex_jitter, lift=lift / self._k,
                                          normal_scale=normal_scale / self._k)
        return self._map(X), L * self._k, S * self._k, N

    def sample(self, n, rng):
        X, L = self.src.sample(n, rng)
        return self._map(X), L * self._k

    def display_points(self, max_points=20000, seed=0):
        return self._map(self.src.display_points(max_points, seed))


def _original_points(src: Source, max_points=20000) -> np.ndarray:
    return src.display_points(max_points, seed=0) / src.scale + src.offset


def _rotation(d: int, degrees: float) -> np.ndarray:
    """Rotation by ``degrees`` in the plane of the first two coordinates of R^d."""
    a = np.deg2rad(degrees)
    Rm = np.eye(d)
    Rm[0, 0], Rm[0, 1], Rm[1, 0], Rm[1, 1] = np.cos(a), -np.sin(a), np.sin(a), np.cos(a)
    return Rm


class RigidFrame(Reframed):
    """A source moved rigidly: ``x -> rot (x - centre) + centre + shift`` (original units)."""

    def __init__(self, src, rot, centre, shift, scale, offset, name):
        super().__init__(src, scale, offset)
        self.rot = np.asarray(rot, dtype=np.float64)
        self.centre = np.asarray(centre, dtype=np.float64)
        self.shift = np.asarray(shift, dtype=np.float64)
        self.name = name

    def _map(self, X):
        P = X / self.src.scale + self.src.offset
        P = (P - self.centre) @ self.rot.T + self.centre + self.shift
        return np.ascontiguousarray((P - self.offset) * self.scale)

    def sample_full(self, n, rng, jitter=0.0, weighted=False, spread=0.0, vertex_jitter=0.0,
                    lift=0.0, normal_scale=0.0):
        X, L, S, N = super().sample_full(n, rng, jitter=jitter, weighted=weighted, spread=spread,
                                         vertex_jitter=vertex_jitter, lift=lift,
                                         normal_scale=normal_scale)
        return X, L, S, np.ascontiguousarray(N @ self.rot.T)  # positions mapped by _map


class TrackSource(Source):
    """A sequence of frames in one working frame; signals come from the current one."""

    def __init__(self, frames: list[Source], *, name: str, times=None, kind="sequence"):
        if not frames:
            raise InputError(f"{name}: no frames")
        self.frames = list(frames)
        self.name = name
        self.kind = kind
        self.times = list(times) if times is not None else list(range(len(frames)))
        f0 = frames[0]
        self.ambient_dim = f0.ambient_dim
        self.dim_hint = f0.dim_hint
        self.scale = f0.scale
        self.offset = np.asarray(f0.offset, dtype=np.float64)
        self.spacing = f0.spacing
        self.n_points = f0.n_points
        self.expect_manifold = all(f.expect_manifold for f in frames)
        self.index = 0

    def __len__(self):
        return len(self.frames)

    @property
    def frame(self) -> Source:
        return self.frames[self.index]

    def set_frame(self, k: int) -> None:
        if not 0 <= k < len(self.frames):
            raise IndexError(f"frame {k} of {len(self.frames)}")
        self.index = k

    # the current frame's facts
    @property
    def reference(self):
        return self.frame.reference

    @property
    def faces(self):
        return getattr(self.frame, "faces", None)

    @property
    def sampling(self):
        return getattr(self.frame, "sampling", "vertices")

    @property
    def normals_estimated(self):
        return getattr(self.frame, "normals_estimated", False)

    def sample_full(self, n, rng, jitter=0.0, weighted=False, spread=0.0, vertex_jitter=0.0,
                    lift=0.0, normal_scale=0.0):
        return self.frame.sample_full(n, rng, jitter=jitter, weighted=weighted, spread=spread,
                                      vertex_jitter=vertex_jitter, lift=lift,
                                      normal_scale=normal_scale)

    def sample(self, n, rng):
        return self.frame.sample(n, rng)

    def display_points(self, max_points=20000, seed=0):
        return self.frame.display_points(max_points, seed)

    def describe(self):
        d = super().describe()
        d.update(kind=self.kind, frames=[f.name for f in self.frames],
                 times=[float(t) for t in self.times])
        return d


def _shared_frame(lo, hi):
    side = float(np.max(hi - lo))
    return BOX_SIDE / side, np.asarray(lo, dtype=np.float64)


# ============================================================================ morphs
def _torus_fill_field(a, R=1.0, r=0.4, sigma=0.5):
    """A polynomial torus minus a Gaussian bump of height ``a`` in its hole: the hole
    closes (at the origin, a saddle of the field) when ``a`` passes (R² - r²)²."""
    c = R * R - r * r

    def fn(P):
        q = (P * P).sum(-1)
        return (q + c) ** 2 - 4 * R * R * (P[..., 0] ** 2 + P[..., 1] ** 2) \
            - a * np.exp(-q / (sigma * sigma))
    return fn


def _spheres_field(d, s=1.0):
    """Two Gaussian metaballs at (±d, 0, 0), level e^-1: unit spheres when far
    apart; they touch when d = s·sqrt(1 + ln 2) ≈ 1.30 s."""
    lvl = np.exp(-1.0)

    def fn(P):
        x = P[..., 0]
        yz = P[..., 1] ** 2 + P[..., 2] ** 2
        return lvl - np.exp(-((x - d) ** 2 + yz) / (s * s)) - np.exp(-((x + d) ** 2 + yz) / (s * s))
    return fn


@dataclass(frozen=True)
class MorphSpec:
    name: str
    description: str
    needs_input: bool
    frames: int  # default number of frames


MORPHS: dict[str, MorphSpec] = {
    "rigid": MorphSpec("rigid", "INPUT moved rigidly: --step working units along x and --turn "
                       "degrees about z per frame", True, 5),
    "torus-fill": MorphSpec("torus-fill", "a torus whose hole fills in (genus 1 -> 0)", False, 5),
    "spheres-merge": MorphSpec("spheres-merge", "two spheres that approach and merge "
                               "(2 components -> 1)", False, 5),
}

#: the morphs' schedules: frame k of K has time t = k / (K - 1) in [0, 1]
TORUS_FILL_A = (0.0, 1.8 * (1.0 - 0.16) ** 2)  # bump height from 0 to 1.8 × the closing value
SPHERES_D = (1.9, 0.9)  # centre distance from the axis, merging at ≈ 1.30


def _implicit_frames(name, fields, lo, hi, h):
    meshes = [marching_tetrahedra(fn, lo, hi, h) for fn in fields]
    allv = np.concatenate([V for V, _ in meshes])
    scale, offset = _shared_frame(allv.min(axis=0), allv.max(axis=0))
    return [ImplicitFrame(fn, V, F, name=f"{name}[{k}]", scale=scale, offset=offset)
            for k, (fn, (V, F)) in enumerate(zip(fields, meshes))]


def make_morph(name: str, base: Source | None = None, *, frames: int | None = None,
               step: float = 12.5, turn: float = 0.0, resolution: float | None = None
               ) -> TrackSource:
    """A built-in morph as a :class:`TrackSource` of ``frames`` frames.

    ``rigid`` moves ``base`` (any source) by ``step`` units of the shared
    working frame along x and ``turn`` degrees about z per frame; the others
    ignore ``base``.  ``resolution`` is the meshing grid's spacing (original
    units) for the implicit morphs.
    """
    if name not in MORPHS:
        raise InputError(f"unknown morph {name!r}: use one of {', '.join(MORPHS)}")
    spec = MORPHS[name]
    K_ = spec.frames if frames is None else int(frames)
    if K_ < 1:
        raise InputError(f"--frames: at least 1 frame, got {K_}")
    ts = np.linspace(0.0, 1.0, K_) if K_ > 1 else np.zeros(1)
    if name == "rigid":
        if base is None:
            raise InputError("morph 'rigid' moves an input: give INPUT (a file or a built-in "
                             "shape)")
        return _rigid(base, K_, step, turn)
    h = resolution or 0.07
    if name == "torus-fill":
        a0, a1 = TORUS_FILL_A
        fields = [_torus_fill_field(a0 + t * (a1 - a0)) for t in ts]
        fr = _implicit_frames(name, fields, (-1.6, -1.6, -0.8), (1.6, 1.6, 0.8), h)
    else:
        d0, d1 = SPHERES_D
        fields = [_spheres_field(d0 + t * (d1 - d0)) for t in ts]
        fr = _implicit_frames(name, fields, (-d0 - 1.3, -1.3, -1.3), (d0 + 1.3, 1.3, 1.3), h)
    return TrackSource(fr, name=name, times=ts, kind="morph")


def _rigid(base: Source, K_: int, step: float, turn: float) -> TrackSource:
    d = base.ambient_dim
    P = _original_points(base)
    centre = 0.5 * (P.min(axis=0) + P.max(axis=0))
    rots = [_rotation(d, turn * k) for k in range(K_)]
    moved = [(P - centre) @ r.T + centre for r in rots]
    ex = np.zeros(d)
    ex[0] = 1.0

    def box(delta):
        allp = np.concatenate([Q + k * delta * ex for k, Q in enumerate(moved)])
        return allp.min(axis=0), allp.max(axis=0)

    def side(delta):
        lo, hi = box(delta)
        return float(np.max(hi - lo))

    # the shift per frame, in original units, that is `step` units of the shared box
    delta = 0.0
    if step > 0 and K_ > 1:
        if step * (K_ - 1) >= BOX_SIDE:
            raise InputError(f"--step {step:g} × {K_ - 1} frame changes leaves the 256 box: "
                             "use a smaller step or fewer frames")
        lo_d, hi_d = 0.0, 1.0
        while BOX_SIDE * hi_d / side(hi_d) < step:
            hi_d *= 2
        for _ in range(60):
            mid = 0.5 * (lo_d + hi_d)
            if BOX_SIDE * mid / side(mid) < step:
                lo_d = mid
            else:
                hi_d = mid
        delta = 0.5 * (lo_d + hi_d)
    lo, hi = box(delta)
    scale, offset = _shared_frame(lo, hi)
    fr = [RigidFrame(base, rots[k], centre, k * delta * ex, scale, offset,
                     name=f"{base.name}[{k}]") for k in range(K_)]
    return TrackSource(fr, name=f"rigid({base.name})", times=list(range(K_)), kind="morph")


# ============================================================================ sequences
def _sequence_paths(inputs: list[str]) -> list[Path]:
    paths: list[Path] = []
    for spec in inputs:
        p = Path(spec)
        if p.is_dir():
            files = sorted(q for q in p.iterdir() if q.is_file()
                           and q.suffix.lower() in INPUT_EXTENSIONS)
            if not files:
                raise InputError(f"{spec}: the folder holds no mesh or point cloud "
                                 f"({' '.join(INPUT_EXTENSIONS)})")
            paths += files
        elif any(c in spec for c in "*?[") and not p.exists():
            files = sorted(Path(q) for q in _glob.glob(spec) if Path(q).is_file())
            if not files:
                raise InputError(f"{spec}: no file matches")
            paths += files
        else:
            paths.append(p)
    return paths


def load_sequence(inputs: list[str], *, sampling: str = "vertices", dim: int | None = None,
                  lfs: bool = False) -> TrackSource:
    """A frame sequence from files: a folder (its meshes and point clouds in name
    order), a glob, or files in the order given.  All frames share the 256 box
    of the whole sequence.  Raises :class:`InputError` naming the bad frame."""
    paths = _sequence_paths(list(inputs))
    frames = []
    for k, p in enumerate(paths):
        try:
            src = load_input(str(p), sampling=sampling, dim=dim, lfs=lfs)
        except InputError as e:
            raise InputError(f"frame {k + 1} of {len(paths)}: {e}") from None
        if frames and src.ambient_dim != frames[0].ambient_dim:
            raise InputError(f"frame {k + 1} of {len(paths)}: {p}: points in R^{src.ambient_dim}, "
                             f"but frame 1 ({paths[0]}) is in R^{frames[0].ambient_dim}")
        frames.append(src)
    lo = np.min([_bbox(s)[0] for s in frames], axis=0)
    hi = np.max([_bbox(s)[1] for s in frames], axis=0)
    scale, offset = _shared_frame(lo, hi)
    name = inputs[0] if len(inputs) == 1 else f"{paths[0].name}..{paths[-1].name}"
    return TrackSource([Reframed(s, scale, offset) for s in frames], name=str(name),
                       times=list(range(len(frames))))


def _bbox(src):
    P = src.points / src.scale + src.offset if hasattr(src, "points") else _original_points(src)
    return P.min(axis=0), P.max(axis=0)


# ============================================================================ running
@dataclass
class FrameReadout:
    """What the network reached on one frame (see :func:`track`)."""

    frame: int
    name: str
    time: float
    start: int  # signals when the frame began
    signals: int  # signals fed on this frame
    reconverged: int | None  # signals into the frame until it re-converged, None if never
    readout_at: int  # signals into the frame at which the topology below was taken
    stable: bool  # all units stable and verified there (every unit won on this frame)
    units: int
    euler: int
    orientable: bool
    components: int
    genus: int | None
    reference: dict | None
    homeomorphic: bool | None
    unvisited_at_change: int  # units that had not yet won on this frame after its first batch
    cleared: int | None  # signals into the frame until every unit had won on it
    reaped: int  # units removed during the frame
    lag_median: float  # units' distance from the frame's surface at the readout (working
    lag_max: float     # units): median and largest
    settled: int | None  # signals into the frame until re-converged with a median lag
    #                      of at most settle_tol × R, None if never
    gap: float = 0.0  # at the change: the rise of the signals' median distance from
    #                   their nearest unit, previous frame's to this one's (working units)
    followed: bool = False  # stable units followed the surface on this frame

    def row(self) -> dict:
        d = dict(self.__dict__)
        ref = d.pop("reference") or {}
        for k in ("euler", "orientable", "components", "genus"):
            d[f"ref_{k}"] = ref.get(k)
        return d


@dataclass
class TrackResult:
    source: TrackSource
    params: SOAMParams
    seed: int
    signals_per_frame: int
    frames: list[FrameReadout]
    final: RunResult
    seconds: float
    interrupted: bool = False
    reaper: str = "fixed"

    @property
    def all_reconverged(self) -> bool:
        return len(self.frames) == len(self.source) and all(
            f.reconverged is not None for f in self.frames)

    def table(self) -> list[dict]:
        return [f.row() for f in self.frames]

    def report(self) -> dict:
        fin = self.final.report()
        return {"input": self.source.describe(), "seed": self.seed,
                "signals_per_frame": self.signals_per_frame, "reaper": self.reaper,
                "frames": self.table(), "all_reconverged": self.all_reconverged,
                "interrupted": self.interrupted, "seconds": round(self.seconds, 3),
                "final": {k: fin[k] for k in ("signals", "units", "edges", "triangles", "euler",
                                              "orientable", "components", "genus", "counts")},
                "params": self.params.to_dict()}


def _topo(model, dim):
    snap = model.snapshot()
    tris = orient_triangles(snap.triangles)[0] if dim == 2 else np.zeros((0, 3), np.int32)
    return analyse(snap.n_units, snap.edges, tris, dim), snap.positions


def _surface_tree(frame: Source, n=40_000, seed=0):
    """A k-d tree of ``n`` points of the frame's surface (its own generator)."""
    from scipy.spatial import cKDTree

    X, _ = frame.sample(n, np.random.default_rng(seed))
    return cKDTree(X)


def _lag(positions, tree):
    """Median and largest distance of the units from the frame's surface (working units)."""
    d, _ = tree.query(positions, k=1)
    return round(float(np.median(d)), 2), round(float(d.max()), 2)


#: tracking's stranded-unit rule: a unit that has not won for this many times
#: the unit count (signals) is removed (``reaper="units"``)
REAP_PER_UNIT = 40
#: tracking's η_stable from the second frame on (see :func:`track`)
FOLLOW = 0.05
#: ... on a frame whose gap (:func:`frame_gap`) is above this times R: 1 working unit
#: at R = 25 (the rigid and merging frames' gaps were 1.6-4.3, torus-fill's 0.07-0.57)
FOLLOW_GAP = 0.04
#: a frame has settled when re-converged with the units' median distance from
#: its surface at most this times R
SETTLE_TOL = 0.1


def unit_positions(model, d: int) -> np.ndarray:
    """The live units' positions in R^d (without a normal lift's coordinates)."""
    return model._st["pos"][model._alive_index(), :d]


def frame_gap(units: np.ndarray, old: Source, new: Source, rng, n: int = 2000) -> float:
    """How far the surface moved, as the network sees it: the median distance of
    ``n`` signals of ``new`` from their nearest unit (``units``: positions in
    R^d), minus that of ``old``'s (working units; the network's own
    quantisation error is the baseline)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(np.asarray(units)[:, :old.ambient_dim])
    return float(np.median(tree.query(new.sample(n, rng)[0], k=1)[0])
                 - np.median(tree.query(old.sample(n, rng)[0], k=1)[0]))


def follow_rate(units: np.ndarray, old: Source, new: Source, p: SOAMParams, rng, *,
                follow: float = FOLLOW, follow_gap: float = FOLLOW_GAP) -> tuple[float, float]:
    """``(gap, η)`` at a change from frame ``old`` to ``new``: the network's
    :func:`frame_gap`, and the stable units' learning rate on ``new``:
    ``follow`` if the gap is above ``follow_gap`` × R (the surface moved), else
    0 (the parameter's own; a frame that barely moves is left to the ordinary
    transitions, where following would only unsettle a network that still fits)."""
    gap = frame_gap(units, old, new, rng)
    return gap, (follow if follow > p.eta_stable and gap > follow_gap * p.R else 0.0)


def _unvisited(m, start: int) -> int:
    """Units that have not won since signal ``start``."""
    return int((m._st["last_win"][m._alive_index()] <= start).sum())


def frame_converged(m, start: int = -1) -> bool:
    """A frame's convergence, as ``soam track`` and the viewer take it: every unit stable by
    its stored state (held as the parameters ask), every one has won since signal ``start``
    (so none is stale from the frame before), and every link, evaluated afresh, a disk (or a
    half-disk where boundaries are stable): a stored state can be out of date when a
    neighbour's edge came or went since the unit last won."""
    bs = m.boundary_stable_
    stable_states = [UnitState.PATCH] + ([UnitState.BOUNDARY] if bs else [])
    link_ok = [K.LINK_SPHERE] + ([K.LINK_HALF_SPHERE] if bs else [])
    c = m.counts_
    return (m.converged_ and int(sum(c[s] for s in stable_states)) == m.n_units_
            and _unvisited(m, start) == 0 and bool(np.isin(m.link_types_(), link_ok).all()))


def frame_params(p: SOAMParams, n_units: int, *, reaper: str = "units",
                 reap_per_unit: float = REAP_PER_UNIT, follow: float = FOLLOW) -> SOAMParams:
    """The parameters a tracking network runs with on a frame after the first.

    ``reaper="units"`` lowers the inactivity limit to ``reap_per_unit`` ×
    ``n_units`` signals (at least 1,000, never above the parameter, and never
    when it is 0), so that units stranded where the surface was go after a
    few tens of wins' worth of signals.  ``follow`` is the stable winners'
    learning rate η_stable (when above the parameter's): with η_stable = 0 a
    stable unit never moves, so a stable network follows a moving surface
    only where edge flips break it (see :func:`track`).
    """
    over = {}
    if reaper == "units" and p.inactivity_limit > 0:
        over["inactivity_limit"] = int(min(p.inactivity_limit,
                                           max(1000, reap_per_unit * n_units)))
    if follow > p.eta_stable:
        over["eta_stable"] = float(follow)
    return p.replace(**over) if over else p


def track(source: TrackSource, params: SOAMParams | None = None, *, seed: int = 0,
          signals_per_frame: int = 300_000, first_frame_signals: int = 5_000_000,
          batch: int = 5_000, reaper: str = "units", reap_per_unit: float = REAP_PER_UNIT,
          settle_tol: float = SETTLE_TOL, follow: float = FOLLOW,
          follow_gap: float = FOLLOW_GAP,
          progress: Callable[[object, float, int, dict], None] | None = None,
          stop: Callable[[], bool] | None = None,
          after_frame: Callable[[RunState, list, int], None] | None = None,
          resume: tuple[RunState, list, int] | None = None) -> TrackResult:
    """One network, never reset, fed ``signals_per_frame`` signals of each frame in turn.

    The network has re-converged on the current frame at the first signal at
    which every unit is stable (held for the parameters'
    ``convergence_hold``, as in :func:`~soam_core.runner.run`), every unit's
    link is a disk when computed afresh, and every unit has won a signal of
    this frame (one that has not is stranded where the surface was, so until
    then the frame cannot count as re-converged).  The frame's readout is the
    topology at the frame's end if all that holds there, else at the
    re-convergence; if the network never re-converged, the end's topology,
    marked not stable.

    The first frame is a fresh run: it goes on until the network converges
    or ``first_frame_signals`` are spent; then the frame changes every
    ``signals_per_frame`` signals.

    ``reaper``: ``"fixed"`` keeps the parameters' ``inactivity_limit``;
    ``"units"`` (default) lowers it to ``reap_per_unit`` times the unit count
    at each frame change (never above the parameter, and never when it is 0),
    so units stranded in
    empty space go after a few tens of wins' worth of signals.

    ``follow``: with η_stable = 0 a stable unit never moves (and with the default
    0.002 it drifts by about 0.0005 of the way per win), so a
    stable network follows a moving surface only where edge flips break it,
    and a rigidly moved input re-converges at whatever moment that flicker
    happens to stop.  On a frame whose :func:`frame_gap` (how much farther the
    new frame's signals lie from their nearest unit than the old frame's) is
    above ``follow_gap`` × R, stable winners move towards their signals at
    η_stable = ``follow`` instead (:func:`follow_rate`).

    Re-convergence is topological, and a network can re-converge before its
    units have caught up with the surface; ``settled`` is the first batch
    after it at which the units' median distance from the frame's surface is
    at most ``settle_tol`` × R.

    ``after_frame(state, rows, next_frame)`` is called after every frame that
    ran to its end (the network between two frames: a checkpoint there
    continues the run exactly); ``resume = (state, rows, next_frame)`` goes
    on from such a point (the rows of the frames before it, as
    :class:`FrameReadout`).
    """
    p = params or SOAMParams()
    if reaper not in ("fixed", "units"):
        raise ValueError(f"reaper must be 'fixed' or 'units', got {reaper!r}")
    if resume is None:
        source.set_frame(0)
        state = start_run(source, p, seed=seed, max_signals=0, batch=batch)
        rows: list[FrameReadout] = []
        first_k = 0
    else:
        state, rows, first_k = resume
        state.params, rows = p, list(rows)
    t0 = time.perf_counter()

    for k in range(first_k, len(source)):
        source.set_frame(k)
        start = state.signals
        end = start + int(signals_per_frame if k else first_frame_signals)
        state.max_signals = end
        removals0 = _removals(state.model) if state.signals else 0
        gap, followed = 0.0, False
        if k > 0:
            gap, rate = follow_rate(unit_positions(state.model, source.ambient_dim),
                                    source.frames[k - 1], source.frame, p,
                                    np.random.default_rng((seed, k)), follow=follow,
                                    follow_gap=follow_gap)
            followed = rate > 0
            state.model.set_params(params=frame_params(p, state.model.n_units_, reaper=reaper,
                                                       reap_per_unit=reap_per_unit,
                                                       follow=rate))
        info = {"frame": k, "first": None, "first_topo": None, "unvisited": None,
                "cleared": None, "settled": None}
        tree = _surface_tree(source.frame)
        retry = False  # the last stop at an all-stable signal failed the check
        tb = time.perf_counter()
        before = state.seconds
        while state.signals < end:
            if stop is not None and stop():
                state.interrupted = True
                break
            m = state.model
            fresh = state.signals == 0
            uv = 0 if fresh else _unvisited(m, start)
            if state.signals > start and info["unvisited"] is None:
                info["unvisited"] = uv  # after the frame's first batch
            if uv == 0 and info["cleared"] is None:
                info["cleared"] = state.signals - start
            look = info["first"] is None and uv == 0 and not retry
            feed(m, source, min(batch, end - state.signals), state.rng, stop_on_convergence=look)
            state.history.append((m.n_signals_, m.counts_))
            state.seconds = before + time.perf_counter() - tb
            retry = False
            if look and m.converged_:
                if frame_converged(m, start):
                    info["first"] = state.signals - start
                    info["first_topo"] = (*_topo(m, p.dim), m.n_units_)
                else:
                    retry = True
            if info["first"] is not None and info["settled"] is None:
                pos = unit_positions(m, source.ambient_dim)
                if _lag(pos, tree)[0] <= settle_tol * p.R:
                    info["settled"] = state.signals - start
            if progress is not None:
                progress(m, state.seconds, k, info)
            if k == 0 and info["first"] is not None:
                break  # the first frame runs until it converges
        m = state.model
        if state.signals == start:  # interrupted before this frame's first batch
            break
        at = state.signals - start
        if info["first"] == at or (info["first"] is not None and frame_converged(m, start)):
            (topo, pos), units, ok = _topo(m, p.dim), m.n_units_, True
        elif info["first"] is not None:
            (topo, pos, units), at, ok = info["first_topo"], info["first"], True
        else:
            (topo, pos), units, ok = _topo(m, p.dim), m.n_units_, False
        lag = _lag(pos, tree)
        ref = source.frame.reference
        rows.append(FrameReadout(
            frame=k, name=source.frame.name, time=float(source.times[k]), start=start,
            signals=state.signals - start, reconverged=info["first"], readout_at=at,
            stable=ok, units=units, euler=topo.euler, orientable=topo.orientable,
            components=topo.n_components, genus=topo.genus,
            reference=None if ref is None else {"euler": ref.euler, "orientable": ref.orientable,
                                                "components": ref.n_components,
                                                "genus": ref.genus},
            homeomorphic=None if ref is None else bool(ok and homeomorphic(topo, ref)),
            unvisited_at_change=int(info["unvisited"] or 0), cleared=info["cleared"],
            reaped=_removals(m) - removals0, lag_median=lag[0], lag_max=lag[1],
            settled=info["settled"], gap=round(gap, 2), followed=followed))
        if state.interrupted:
            break
        if after_frame is not None:
            after_frame(state, rows, k + 1)
    state.model.set_params(params=p)
    final = finish_run(state)
    return TrackResult(source=source, params=p, seed=seed, signals_per_frame=signals_per_frame,
                       frames=rows, final=final, seconds=time.perf_counter() - t0,
                       interrupted=state.interrupted, reaper=reaper)


def _removals(model) -> int:
    return int(model._st["cnt"][K.C_REMOVALS])
