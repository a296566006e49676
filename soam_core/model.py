"""The SOAM estimator: scikit-learn style ``fit`` / ``partial_fit`` around the kernels."""

from __future__ import annotations

import threading

import numpy as np

from . import _kernels as K
from .params import SOAMParams
from .snapshot import Snapshot
from .states import N_STATES
from .topology import short_boundary_loops, triangles_from_edges

__all__ = ["SOAM", "NotFittedError"]

_EXEMPT = {"regular": 0, "stable": 1, "none": 2}
_RECOVERY = {"regular": 0, "disk": 1}
_BRIDGE = {"off": 0, "both": 1, "one": 2}


class NotFittedError(RuntimeError):
    """The network has not seen any signal yet."""


def _pow2(n: int) -> int:
    return 1 << max(4, int(n - 1).bit_length())


def floor_lift(source, p: SOAMParams) -> float | None:
    """The λ_n that ``p`` asks for on ``source`` when that is more than ``normal_lift``,
    else None: for a finite sample with known normals (mesh vertices, a cloud that came
    with its own; not fresh surface points, which have no floor, nor a cloud whose normals
    were estimated, whose errors a larger lift would weigh more), ``lift_per_floor`` times
    the median of the resolution floor min(``r_min_local`` × local spacing, R/2).

    The floor keeps a unit's threshold, hence the network's edges, at least that
    long.  Lifted, a tube of radius ρ is a circle of radius sqrt(ρ² + λ_n²) in
    position-and-normal space, so however thin the tube, a network whose edges are
    r long goes round it with at least 2π λ_n / r units: with λ_n at 0.8 times the
    floor, five, enough for a ring of triangles.  Below that (the heptoroid's tubes,
    LFS 2.2 against a floor of 10.6) the network cannot close round the tube and
    keeps it singular."""
    if p.normal_lift <= 0 or p.lift_per_floor <= 0 or p.r_min_local <= 0 or p.dim != 2:
        return None
    S = getattr(source, "local_spacing", None)
    if S is None or len(S) == 0 or getattr(source, "sampling", None) == "surface" \
            or getattr(source, "normals_estimated", False):
        return None
    floor = np.minimum(p.r_min_local * np.asarray(S, dtype=np.float64), 0.5 * p.R)
    lam = p.lift_per_floor * float(np.median(floor))
    return lam if lam > p.normal_lift else None


class SOAM:
    """Self-Organizing Adaptive Map (Piastra, 2009).

    Parameters
    ----------
    params : SOAMParams, default: the "default" preset
        Algorithm parameters (the paper's symbols).
    random_state : int, numpy Generator or None
        Seed of the generator that ``fit`` draws signals with, and that picks
        the two initial units.  The same seed gives the same run.
    scale_to : float or None, default: 256
        ``fit`` (and the first ``partial_fit``) rescale the input so that its
        bounding box's major side is this ([P09] §V).  None: use the
        coordinates as given (they must already be at that scale).
    capacity : int, default: 1024
        Initial number of unit slots; grown by doubling.
    brute_force : bool, default: False
        Search the two nearest units by a linear scan instead of the grid
        (for benchmarks and cross-checks only).
    frame : (scale, offset) or None
        The signals are already in working coordinates, obtained from the
        original ones as ``(original - offset) * scale`` (what a
        :class:`~soam_core.sources.Source` gives); snapshots map back with it.
        Overrides ``scale_to``.

    Attributes
    ----------
    n_units_ : int
    n_signals_ : int
        Signals processed so far.
    scale_, offset_ : float, (d,) float64
        ``working = (original - offset_) * scale_``.
    """

    def __init__(self, params: SOAMParams | None = None, *, random_state=None,
                 scale_to: float | None = 256.0, capacity: int = 1024,
                 brute_force: bool = False, frame=None):
        self.frame = frame
        self.params = params
        self.random_state = random_state
        self.scale_to = scale_to
        self.capacity = capacity
        self.brute_force = brute_force

    # ---------------------------------------------------------------- sklearn API
    def get_params(self, deep: bool = True) -> dict:
        return {"params": self.params, "random_state": self.random_state,
                "scale_to": self.scale_to, "capacity": self.capacity,
                "brute_force": self.brute_force, "frame": self.frame}

    def set_params(self, **kw) -> "SOAM":
        """Change constructor arguments; a new ``params`` applies from the next signal."""
        for k, v in kw.items():
            if k not in self.get_params():
                raise ValueError(f"unknown argument {k!r}")
            if k == "params" and v is not None and not isinstance(v, SOAMParams):
                raise TypeError("params must be a SOAMParams")
            if k == "params" and v is not None and hasattr(self, "_st") and \
                    v.dim != self._p.dim:
                raise ValueError("dim cannot change on a running network; reset it")
            setattr(self, k, v)
        if "params" in kw and hasattr(self, "_st"):
            self._p = self.params or SOAMParams()
        return self

    def _rng(self) -> np.random.Generator:
        if not hasattr(self, "_rng_"):
            rs = self.random_state
            self._rng_ = rs if isinstance(rs, np.random.Generator) else np.random.default_rng(rs)
        return self._rng_

    def fit(self, X, y=None, *, max_signals: int = 1_000_000, lfs=None,
            batch: int = 65536) -> "SOAM":
        """Grow a new network on the finite sample ``X`` ((n, d) float).

        Signals are drawn from ``X`` uniformly with replacement (the paper's
        protocol), moved in the tangent plane by ``params.sample_jitter``
        times the local spacing (0 = the points themselves; see
        :class:`~soam_core.sources.PointSetSource`), until all units are
        stable (and held for ``params.convergence_hold`` signals) or
        ``max_signals`` were used.
        """
        from .sources import PointSetSource, drawn_source

        self.reset()
        X = self._check_X(X, first=True)
        p = self.params_
        src = PointSetSource(self._to_working(X), dim_hint=p.dim, lfs=lfs, normalise=False,
                             estimate_normals=p.cloud_normals != "none")
        self.lift_override = floor_lift(src, p)
        # no normals are given here, so none are left out: never bare
        src = drawn_source(src, p, has_boundary=self.has_boundary)
        rng = self._rng()
        done = 0
        while done < max_signals:
            m = min(batch, max_signals - done)
            Xs, L, S, N = src.sample_full(m, rng, jitter=p.sample_jitter,
                                          weighted=p.sample_weights == "area",
                                          vertex_jitter=p.vertex_jitter,
                                          lift=self.lift_, normal_scale=p.normal_scale)
            self._feed(Xs, L, stop_on_convergence=True, S=S,
                       N=N if src.normals is not None else None)
            done += m
            if self.converged_:
                break
        return self

    def partial_fit(self, X, y=None, *, lfs=None, spacing=None, normals=None,
                    stop_on_convergence: bool = False) -> "SOAM":
        """Feed the signals ``X`` ((n, d) float) in order, one iteration each.

        ``lfs`` and ``spacing`` ((n,) float, working units) give the local
        feature size and the local sample spacing at each signal, and
        ``normals`` ((n, d) float) the surface normal there, when known.  If
        ``params.normal_lift`` > 0 and the first call brings normals, the
        units live in position-and-normal space (R^2d, see
        :class:`~soam_core.params.SOAMParams`); snapshots still report their
        first d coordinates.
        """
        first = not hasattr(self, "_st")
        X = self._check_X(X, first=first)
        self._feed(self._to_working(X), lfs, stop_on_convergence=stop_on_convergence,
                   S=spacing, N=normals)
        return self

    def reset(self) -> "SOAM":
        """Forget the network (and the generator's position): the next fit starts afresh."""
        for a in ("_st", "_rng_", "scale_", "offset_", "n_features_in_"):
            if hasattr(self, a):
                delattr(self, a)
        return self

    # ---------------------------------------------------------------- input
    def _check_X(self, X, first: bool) -> np.ndarray:
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2:
            raise ValueError(f"X must be a 2-D array of points, got shape {X.shape}")
        if X.shape[1] < 2:
            raise ValueError(f"points need at least 2 coordinates, got {X.shape[1]}")
        if not np.isfinite(X).all():
            raise ValueError("X contains NaN or infinite coordinates")
        if not first and X.shape[1] != self.n_features_in_:
            raise ValueError(f"X has {X.shape[1]} features, but SOAM is expecting "
                             f"{self.n_features_in_} features")
        if first:
            if len(X) < 2:
                raise ValueError("need at least 2 points to start a network")
            self.n_features_in_ = X.shape[1]
            if self.frame is not None:
                self.scale_ = float(self.frame[0])
                self.offset_ = np.asarray(self.frame[1], dtype=np.float64)
            elif self.scale_to is None:
                self.scale_, self.offset_ = 1.0, np.zeros(X.shape[1])
            else:
                lo, hi = X.min(axis=0), X.max(axis=0)
                side = float((hi - lo).max())
                if side <= 0:
                    raise ValueError("all points are identical")
                self.scale_ = float(self.scale_to) / side
                self.offset_ = lo
        return X

    def _to_working(self, X: np.ndarray) -> np.ndarray:
        if self.frame is not None or (self.scale_ == 1.0 and not self.offset_.any()):
            return np.ascontiguousarray(X)
        return np.ascontiguousarray((X - self.offset_) * self.scale_)

    # ---------------------------------------------------------------- state
    #: neighbour slots per unit at allocation (grown by 16 when a unit fills them)
    _initial_degree = 24

    def _allocate(self, d: int, C: int) -> None:
        Kdeg = self._initial_degree
        st = {}
        st["pos"] = np.zeros((C, d))
        st["unrm"] = np.zeros((C, d))
        st["firing"] = np.ones(C)
        st["thr"] = np.zeros(C)
        st["state"] = np.zeros(C, dtype=np.int8)
        st["last_win"] = np.zeros(C, dtype=np.int64)
        st["alive"] = np.zeros(C, dtype=np.bool_)
        st["counts"] = np.zeros(N_STATES, dtype=np.int64)
        st["nbr"] = np.full((C, Kdeg), -1, dtype=np.int64)
        st["age"] = np.zeros((C, Kdeg), dtype=np.int64)
        st["deg"] = np.zeros(C, dtype=np.int64)
        M = _pow2(2 * C)
        st["head"] = np.full(M, -1, dtype=np.int64)
        st["nxt"] = np.full(C, -1, dtype=np.int64)
        st["prv"] = np.full(C, -1, dtype=np.int64)
        st["bucket"] = np.full(C, -1, dtype=np.int64)
        st["free"] = np.zeros(C, dtype=np.int64)
        st["mark"] = np.zeros(C, dtype=np.int64)
        st["loc"] = np.zeros(C, dtype=np.int64)
        st["lt"] = np.full(C, -1, dtype=np.int8)
        st["hw"] = np.zeros(C, dtype=np.int64)
        st["sw"] = np.zeros(C, dtype=np.int64)
        st["rim"] = np.zeros(C, dtype=np.int8)
        cnt = np.zeros(K.N_CNT, dtype=np.int64)
        cnt[K.C_FIRSTCONV] = -1
        cnt[K.C_STABLESINCE] = -1
        st["cnt"] = cnt
        self._st = st
        self._cell = None
        self._cell_n = 0

    def _grow_capacity(self) -> None:
        st = self._st
        C = st["pos"].shape[0]
        C2 = 2 * C
        for k in ("pos", "unrm", "firing", "thr", "state", "last_win", "alive", "nbr", "age", "deg",
                  "nxt", "prv", "bucket", "free", "mark", "loc", "lt", "hw", "rim", "sw"):
            a = st[k]
            fill = -1 if k in ("nbr", "nxt", "prv", "bucket", "lt") else (1 if k == "firing" else 0)
            new = np.full((C2,) + a.shape[1:], fill, dtype=a.dtype)
            new[:C] = a
            st[k] = new
        st["head"] = np.full(_pow2(2 * C2), -1, dtype=np.int64)
        self._regrid(force=True)

    def _grow_degree(self) -> None:
        st = self._st
        C, Kd = st["nbr"].shape
        for k, fill in (("nbr", -1), ("age", 0)):
            new = np.full((C, Kd + 16), fill, dtype=np.int64)
            new[:, :Kd] = st[k]
            st[k] = new

    def _slot_pairs(self):
        """``(i, j)``: every edge of the network as unit slots, in both directions."""
        nbr = self._st["nbr"][:self._st["cnt"][K.C_HIWATER]]
        i, a = np.nonzero(nbr >= 0)
        return i, nbr[i, a]

    def _mean_edge_length(self) -> float:
        i, j = self._slot_pairs()
        if len(i) == 0:
            return 0.0
        pos = self._st["pos"]
        return float(np.linalg.norm(pos[i] - pos[j], axis=1).mean())

    def _regrid(self, force: bool = False) -> None:
        st = self._st
        n = int(st["cnt"][K.C_NALIVE])
        p = self._p
        if not force and self._cell is not None and 0.8 * self._cell_n <= n <= 1.25 * self._cell_n:
            return
        # cells about twice the mean edge: the two nearest units of a signal
        # are then nearly always within the 2^d cells around its nearest cell
        # corner, the search's first phase
        h = 2.0 * self._mean_edge_length()
        if not h > 0:
            h = p.R
        h = float(np.clip(h, 0.25, 4 * p.R))
        if not force and self._cell is not None and 0.75 < h / self._cell < 1.33:
            self._cell_n = n
            return
        self._cell = h
        self._cell_n = n
        K.grid_rebuild(st["pos"], st["alive"], st["cnt"][K.C_HIWATER], h, st["head"],
                       st["nxt"], st["prv"], st["bucket"], self._grid_d)

    def _mark_rims(self) -> int:
        """Flag (``rim``) the units on a loop of at most ``hole_loop`` boundary edges:
        on an open input such a loop is a small hole in the network, not the
        input's border (a border that short is below the network's resolution,
        and refining its units resolves it into a longer loop).  Returns the count."""
        st = self._st
        hi = int(st["cnt"][K.C_HIWATER])
        rim = st["rim"]
        rim[:] = 0
        i, j = self._slot_pairs()
        keep = i < j
        if not keep.any():
            return 0
        flags = short_boundary_loops(hi, np.stack([i[keep], j[keep]], axis=1),
                                     self._p.hole_loop)
        flags &= st["alive"][:hi]
        rim[:hi] = flags
        return int(flags.sum())

    def _packed_params(self):
        p = self._p
        fp = np.zeros(K.N_FP)
        fp[K.F_R] = p.R
        fp[K.F_RMIN] = self.r_min_
        fp[K.F_ALPHA_H] = p.alpha_h
        fp[K.F_TF] = p.T_f
        fp[K.F_TAU_F] = p.tau_f
        fp[K.F_TAU_FN] = p.tau_fn
        fp[K.F_TAU_RHAB] = p.tau_r_hab
        fp[K.F_TAU_RDIS] = p.tau_r_dis
        fp[K.F_ETA_B] = p.eta_b
        fp[K.F_ETA_N] = p.eta_n
        fp[K.F_ETA_STABLE] = p.eta_stable
        fp[K.F_ALPHA_R] = 1.0 / (p.R - self.r_min_)
        fp[K.F_CELL] = self._cell
        fp[K.F_LFS] = p.lfs_factor
        fp[K.F_LOCAL] = p.r_min_local
        fp[K.F_NCOS] = p.normal_min_cos
        fp[K.F_HOLE_SPACING] = p.hole_spacing
        ip = np.zeros(K.N_IP, dtype=np.int64)
        ip[K.I_DIM] = p.dim
        ip[K.I_TAGE] = p.T_age
        ip[K.I_EXEMPT] = _EXEMPT[p.aging_exemption]
        ip[K.I_RECOVERY] = _RECOVERY[p.threshold_recovery]
        ip[K.I_FACE] = int(p.face_completion)
        ip[K.I_BSTABLE] = int(self.boundary_stable_)
        ip[K.I_INACT] = p.inactivity_limit
        ip[K.I_MAXUNITS] = p.max_units
        ip[K.I_HOLD] = p.convergence_hold
        ip[K.I_BRUTE] = int(self.brute_force)
        ip[K.I_ADAPT_CONN] = int(p.adapt_connected)
        ip[K.I_ADAPT_HALF] = int(p.adapt_half_disk)
        ip[K.I_GRIDD] = self._grid_d
        ip[K.I_HOLE_WINS] = p.hole_wins
        ip[K.I_REC_WAIT] = p.recovery_wait
        # a curve has no triangles to flip: it keeps the paper's rule (with DISK winners
        # still, two of three helix runs of Fig. 1 stopped with a break the final check caught)
        ip[K.I_STILL_DISK] = 1 if p.eta_stable_on == "disk" and p.dim == 2 else 0
        # the edge rules are for surfaces: a curve's links have no triangles
        ip[K.I_QUAD_FLIP] = 1 if p.quad_flip == "delaunay" and p.dim == 2 else 0
        ip[K.I_BRIDGE] = _BRIDGE[p.bridge_guard] if p.dim == 2 else 0

        return fp, ip

    @property
    def params_(self) -> SOAMParams:
        """The parameters in force: those of the running network, or, before the
        first signal, ``params`` (the defaults when it is None)."""
        if hasattr(self, "_st"):
            return self._p
        return self.params or SOAMParams()

    #: Whether the input has a boundary (set by whoever knows the input, e.g.
    #: :func:`soam_core.runner.make_model`); resolves ``boundary_stable="auto"``.
    has_boundary: bool | None = None

    @property
    def boundary_stable_(self) -> bool:
        """Whether BOUNDARY units count as stable: the parameter, with "auto"
        resolved by :attr:`has_boundary`."""
        return self.params_.boundary_stable_for(self.has_boundary)

    @property
    def r_min_(self) -> float:
        """The r_min in force: the parameter, or the value derived from the sample."""
        p = self._p
        derived = getattr(self, "r_min_override", None)
        return float(max(p.r_min, derived)) if derived else p.r_min

    @property
    def lifted_(self) -> bool:
        """Whether the network lives in position-and-normal space (fixed by its
        first signals: the lift on, and normals with them)."""
        return hasattr(self, "_st") and self._st["pos"].shape[1] > self._grid_d

    @property
    def lift_(self) -> float:
        """The λ_n in force: the parameter, or the value raised to the sample's
        resolution floor (:func:`floor_lift`), whichever is larger."""
        p = self.params_
        raised = getattr(self, "lift_override", None)
        return float(max(p.normal_lift, raised)) if raised and p.normal_lift > 0 \
            else p.normal_lift

    def _lift(self, X: np.ndarray, N):
        """``(X, N)`` in position-and-normal space when ``normal_lift`` is on:
        each signal x with normal n becomes (x, λ_n n), and its normal (n / |n|, 0),
        so the normal test still sees the surface normal.  A normal shorter than 1
        (a blend of its corners' unit normals) is lifted at its length to the power
        ``lift_blend`` (1: as it is; 0: made unit), a longer one made unit."""
        if N is None:
            n = np.zeros_like(X)
        else:
            ln = np.linalg.norm(N, axis=1, keepdims=True)
            n = np.divide(N, ln, out=np.zeros_like(N), where=ln > 0)
        g = self.params_.lift_blend
        if N is not None and g > 0:
            # a blend of unit normals, shorter than 1 where they differ, keeps some of
            # its length: the lifted surface stays in one piece where the blend nears 0
            up = n * np.minimum(ln, 1.0) ** g
        else:
            up = n
        return (np.ascontiguousarray(np.hstack([X, self.lift_ * up])),
                np.ascontiguousarray(np.hstack([n, np.zeros_like(n)])))

    def _feed(self, X: np.ndarray, L, stop_on_convergence: bool, S=None, N=None) -> int:
        if N is not None:
            N = np.asarray(N, dtype=np.float64)
            if N.shape != X.shape:
                raise ValueError("lfs, spacing and normals must have one row per signal")
        first = not hasattr(self, "_st")
        if first:
            self._p = self.params or SOAMParams()
            if self.r_min_ >= self._p.R:
                raise ValueError(f"derived r_min {self.r_min_:.3g} is not below R = {self._p.R}")
            # The network's space is fixed by its first signals: position-and-normal
            # space if normal_lift is on and they come with normals, else the input's.
            lifted = bool(self.lift_ > 0 and N is not None and np.any(N))
        else:
            lifted = self.lifted_
        if lifted:
            X, N = self._lift(X, N)
        if first:
            # the grid is keyed by the input's own coordinates (not a lifted normal part)
            self._grid_d = int(self.n_features_in_)
            self._allocate(X.shape[1], max(16, int(self.capacity)))
            st = self._st
            self._cell = self._p.R
            self._cell_n = 2
            for i in range(2):
                K.add_unit(X[i], self._p.R, st["pos"], st["firing"], st["thr"], st["state"],
                           st["last_win"], st["alive"], st["counts"], st["deg"], self._cell,
                           st["head"], st["nxt"], st["prv"], st["bucket"], st["free"], st["cnt"],
                           self._grid_d)
            X = X[2:]
            if L is not None:
                L = np.asarray(L)[2:]
            if S is not None:
                S = np.asarray(S)[2:]
            if N is not None:
                N = np.asarray(N)[2:]
        L = np.full(len(X), np.inf) if L is None else np.ascontiguousarray(L, dtype=np.float64)
        S = np.zeros(len(X)) if S is None else np.ascontiguousarray(S, dtype=np.float64)
        N = np.zeros_like(X) if N is None else np.ascontiguousarray(N, dtype=np.float64)
        if len(L) != len(X) or len(S) != len(X) or N.shape != X.shape:
            raise ValueError("lfs, spacing and normals must have one row per signal")
        st = self._st
        k, n = 0, len(X)
        check_rims = bool(self.boundary_stable_ and self._p.hole_loop > 0)
        rims = None  # units on short boundary loops, counted before a chunk
        while k < n:
            fp, ip = self._packed_params()
            ip[K.I_STOP] = int(stop_on_convergence)
            if rims is None:
                rims = self._mark_rims() if check_rims else 0
            ip[K.I_RIM_N] = rims
            # bounded chunks so the grid follows the network's density
            stop = min(n, k + 20000)
            k, status = K.run_signals(X, L, S, N, k, stop, fp, ip, st["pos"], st["firing"], st["thr"],
                                      st["state"], st["last_win"], st["alive"], st["counts"],
                                      st["nbr"], st["age"], st["deg"], st["head"], st["nxt"],
                                      st["prv"], st["bucket"], st["free"], st["mark"], st["loc"],
                                      st["cnt"], st["unrm"], st["lt"], st["hw"], st["rim"],
                                      st["sw"])
            rims = None
            if status == K.STATUS_NEED_CAPACITY:
                self._grow_capacity()
            elif status == K.STATUS_NEED_DEGREE:
                self._grow_degree()
            else:
                self._regrid()
                if status == K.STATUS_CONVERGED:
                    if check_rims:
                        rims = self._mark_rims()  # also what the next chunk starts from
                        if rims:  # a hole opened within the chunk: not converged after all
                            st["cnt"][K.C_STABLESINCE] = -1
                            continue
                    break
        return k

    # ---------------------------------------------------------------- saving and restoring
    @classmethod
    def _state_keys(cls) -> dict:
        """The network's arrays, name -> (dtype, ndim): every one ``_allocate`` makes
        (scratch and grid included, so a restored network continues bit for bit)."""
        tmp = cls.__new__(cls)
        tmp._allocate(2, 16)
        return {k: (a.dtype, a.ndim) for k, a in tmp._st.items()}

    def state_dict(self) -> dict:
        """Everything that decides the network's future, as ``{"meta": dict, "arrays": dict}``:
        ``meta`` is JSON-ready (parameters, frame, grid, the ``fit`` generator's state),
        ``arrays`` the network's own arrays (copies).  See :meth:`load_state_dict`."""
        self._check_fitted()
        meta = {
            "params": self._p.to_dict(),
            "n_features_in": int(self.n_features_in_),
            "scale": float(self.scale_),
            "offset": [float(x) for x in np.asarray(self.offset_, dtype=np.float64)],
            "frame": None if self.frame is None else
            [float(self.frame[0]), [float(x) for x in np.asarray(self.frame[1])]],
            "scale_to": self.scale_to,
            "capacity": int(self.capacity),
            "brute_force": bool(self.brute_force),
            "grid_d": int(self._grid_d),
            "cell": float(self._cell),
            "cell_n": int(self._cell_n),
            "r_min_override": getattr(self, "r_min_override", None),
            "lift_override": getattr(self, "lift_override", None),
            "has_boundary": self.has_boundary,
            "rng": self._rng_.bit_generator.state if hasattr(self, "_rng_") else None,
        }
        return {"meta": meta, "arrays": {k: self._st[k].copy() for k in self._state_keys()}}

    def load_state_dict(self, state: dict) -> "SOAM":
        """Become the network ``state`` (from :meth:`state_dict`) describes; it continues
        exactly as the saved one would have.  Raises ``ValueError`` naming what is wrong."""
        meta, arrays = state["meta"], state["arrays"]
        # a network saved before recovery_wait existed has no run counts: it goes on
        # with the rule it ran with (recover at every regular win)
        before_wait = "sw" not in arrays and "pos" in arrays
        if before_wait:
            arrays = dict(arrays, sw=np.zeros(np.shape(arrays["pos"])[0], dtype=np.int64))
        keys = self._state_keys()
        missing = [k for k in keys if k not in arrays]
        if missing:
            raise ValueError(f"network arrays missing: {', '.join(missing)}")
        st = {k: np.ascontiguousarray(arrays[k]).copy() for k in keys}
        wrong = [k for k, (dt, nd) in keys.items() if st[k].dtype != dt or st[k].ndim != nd]
        if wrong:
            raise ValueError(f"network arrays of the wrong type: {', '.join(wrong)}")
        C = st["pos"].shape[0]
        per_unit = ("unrm", "firing", "thr", "state", "last_win", "alive", "nbr", "age", "deg",
                    "nxt", "prv", "bucket", "free", "mark", "loc", "lt", "sw")
        bad = [k for k in per_unit if k in st and st[k].shape[:1] != (C,)]
        if st["pos"].ndim != 2 or bad or st["cnt"].shape != (K.N_CNT,) or \
                st["nbr"].shape != st["age"].shape:
            raise ValueError("network arrays of inconsistent shapes: "
                             + ", ".join(bad or ["pos/nbr/age/cnt"]))
        p = SOAMParams.from_dict(meta["params"])
        if before_wait and "recovery_wait" not in meta["params"]:
            p = p.replace(recovery_wait=0)
        if "eta_stable_on" not in meta["params"]:  # saved before the option: the paper's
            p = p.replace(eta_stable_on="stable")  # rule, the one it ran with
        if "lift_blend" not in meta["params"]:  # saved before the option: blends were
            p = p.replace(lift_blend=0.0)       # made unit, and it goes on so
        if "quad_flip" not in meta["params"]:  # saved before the edge rules: the paper's,
            p = p.replace(quad_flip="off", bridge_guard="off")  # as it ran
        self.params = p
        self._p = p
        fr = meta.get("frame")
        self.frame = None if fr is None else (float(fr[0]), np.asarray(fr[1], dtype=np.float64))
        self.scale_to = meta.get("scale_to", self.scale_to)
        self.capacity = int(meta.get("capacity", self.capacity))
        self.brute_force = bool(meta.get("brute_force", False))
        self.n_features_in_ = int(meta["n_features_in"])
        self.scale_ = float(meta["scale"])
        self.offset_ = np.asarray(meta["offset"], dtype=np.float64)
        self._grid_d = int(meta["grid_d"])
        self._cell = float(meta["cell"])
        self._cell_n = int(meta["cell_n"])
        hb = meta.get("has_boundary")
        self.has_boundary = None if hb is None else bool(hb)
        for key in ("r_min_override", "lift_override"):
            if meta.get(key) is not None:
                setattr(self, key, float(meta[key]))
            elif hasattr(self, key):
                delattr(self, key)
        if hasattr(self, "_rng_"):
            del self._rng_
        if meta.get("rng") is not None:
            g = meta["rng"]
            self._rng_ = np.random.Generator(getattr(np.random, g["bit_generator"])())
            self._rng_.bit_generator.state = g
        self._st = st
        return self

    # ---------------------------------------------------------------- fitted views
    def _check_fitted(self):
        if not hasattr(self, "_st"):
            raise NotFittedError("this SOAM has not seen any signal yet; call fit or partial_fit")

    @property
    def n_units_(self) -> int:
        self._check_fitted()
        return int(self._st["cnt"][K.C_NALIVE])

    @property
    def n_signals_(self) -> int:
        self._check_fitted()
        return int(self._st["cnt"][K.C_TICK])

    @property
    def counts_(self) -> np.ndarray:
        self._check_fitted()
        return self._st["counts"].copy()

    @property
    def first_convergence_(self) -> int:
        self._check_fitted()
        return int(self._st["cnt"][K.C_FIRSTCONV])

    @property
    def converged_(self) -> bool:
        """All units stable now (stored states), held for ``convergence_hold`` signals."""
        if not hasattr(self, "_st"):
            return False
        c = self._st["cnt"]
        return bool(c[K.C_STABLESINCE] >= 0 and
                    c[K.C_TICK] - c[K.C_STABLESINCE] >= self._p.convergence_hold)

    def _alive_index(self) -> np.ndarray:
        st = self._st
        return np.nonzero(st["alive"][: st["cnt"][K.C_HIWATER]])[0]

    def _compact_edges(self, idx: np.ndarray) -> np.ndarray:
        st = self._st
        remap = np.full(st["pos"].shape[0], -1, dtype=np.int64)
        remap[idx] = np.arange(len(idx))
        nbr = st["nbr"][idx]
        i, a = np.nonzero(nbr >= 0)
        j = remap[nbr[i, a]]
        i = np.arange(len(idx))[i]
        keep = i < j
        return np.stack([i[keep], j[keep]], axis=1).astype(np.int32)

    def snapshot(self, *, triangles: bool = True) -> Snapshot:
        """A read-only copy of the network (safe to send to another thread)."""
        self._check_fitted()
        st = self._st
        idx = self._alive_index()
        edges = self._compact_edges(idx)
        n = len(idx)
        if triangles and self._p.dim == 2:
            tris = triangles_from_edges(n, edges)
        else:
            tris = np.zeros((0, 3), dtype=np.int32)
        c = st["cnt"]
        return Snapshot.build(
            signals=int(c[K.C_TICK]), positions=st["pos"][idx, :self.n_features_in_].copy(),
            edges=edges,
            triangles=tris, states=st["state"][idx].copy(), firing=st["firing"][idx].copy(),
            thresholds=st["thr"][idx].copy(), last_win=st["last_win"][idx].copy(),
            counts=st["counts"].copy(), converged=self.converged_,
            first_convergence=int(c[K.C_FIRSTCONV]), params=self._p, scale=float(self.scale_),
            offset=np.asarray(self.offset_, dtype=np.float64).copy(),
            stats={"insertions": int(c[K.C_INSERTIONS]), "removals": int(c[K.C_REMOVALS]),
                   "r_min": self.r_min_, "cell": float(self._cell)},
            boundary_stable=self.boundary_stable_)

    def link_types_(self) -> np.ndarray:
        """Link type (soam_core.linktypes code) of every unit, computed afresh, compacted."""
        self._check_fitted()
        st = self._st
        hi = int(st["cnt"][K.C_HIWATER])
        lt = K.all_link_types(st["nbr"], st["deg"], st["alive"], hi, self._p.dim, st["mark"],
                              st["loc"], st["cnt"])
        return lt[self._alive_index()]


_lock = threading.Lock()


def warm_up() -> None:
    """Compile (or load from cache) every kernel on a tiny input."""
    with _lock:
        rng = np.random.default_rng(0)
        t = rng.uniform(0, 2 * np.pi, 400)
        X = np.stack([np.cos(t), np.sin(t), 0.1 * np.sin(3 * t)], axis=1)
        m = SOAM(SOAMParams(dim=1), random_state=0)
        m.fit(X, max_signals=2000)
        m.snapshot()
        m.link_types_()
        from .topology import analyse

        s = m.snapshot()
        analyse(s.n_units, s.edges, s.triangles, 2)

