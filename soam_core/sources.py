"""Where signals come from: finite point sets, meshes and built-in shapes.

Every source works in the *working* coordinates of the paper: the input is
rescaled so that the major side of its bounding box is 256 ([P09] §V), and
``original = working / scale + offset``.  Randomness comes only from the
``numpy.random.Generator`` passed to :meth:`Source.sample`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from .topology import Component, Topology, analyse, surface_genus

__all__ = ["Source", "PointSetSource", "MeshSource", "ShapeSource", "SHAPES", "make_shape",
           "BOX_SIDE"]

BOX_SIDE = 256.0


def _normaliser(lo: np.ndarray, hi: np.ndarray) -> tuple[float, np.ndarray]:
    side = float(np.max(hi - lo))
    return BOX_SIDE / side, np.asarray(lo, dtype=np.float64)


class Source:
    """Base class.  Subclasses set the attributes below and implement ``sample``.

    Attributes
    ----------
    name : str
    ambient_dim : int
        d, the dimension of the space the points live in.
    dim_hint : int
        Manifold dimension this input is meant for (1 curve, 2 surface).
    reference : Topology or None
        The input's own topology (χ, orientability per component), if known.
    scale, offset : float, (d,) float64
        ``working = (original - offset) * scale``.
    spacing : float or None
        Median distance between a sample and its nearest other sample
        (working units), for finite samples; None for fresh samples.
    n_points : int or None
        Size of the finite sample.
    expect_manifold : bool
        False for inputs that are not a manifold in their space (the Klein
        bottle immersed in R^3): no run is expected to converge.
    has_boundary : bool
        The input is a surface with boundary (a mesh with edges on one face
        only, an open built-in shape, or a point cloud said to be open):
        ``boundary_stable="auto"`` then counts BOUNDARY units as stable.
    """

    name: str = "source"
    ambient_dim: int = 3
    dim_hint: int = 2
    reference: Topology | None = None
    scale: float = 1.0
    offset: np.ndarray
    spacing: float | None = None
    n_points: int | None = None
    expect_manifold: bool = True
    has_boundary: bool = False
    faces: np.ndarray | None = None

    def sample(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """``n`` signals (n, d) in working coordinates, and the local feature
        size at each ((n,) float, ``inf`` where unknown)."""
        raise NotImplementedError

    def sample_full(self, n: int, rng: np.random.Generator, jitter: float = 0.0,
                    weighted: bool = False, spread: float = 0.0, vertex_jitter: float = 0.0,
                    lift: float = 0.0, normal_scale: float = 0.0):
        """Signals with everything known about them: ``(X, lfs, spacing, normals)``.

        ``spacing`` is the local sample spacing (0 where the source draws
        fresh points or jitters them, which bounds nothing); ``normals`` the surface normal
        (rows of zeros where unknown).  ``jitter`` (the parameter
        ``sample_jitter``) matters only to finite point clouds, see
        :class:`PointSetSource`.  ``weighted`` (the parameter
        ``sample_weights = "area"``) draws a finite sample's points with
        probability proportional to the area each stands for; ``spread``
        (``normal_spread``) blends a mesh vertex's normal with a neighbour's;
        ``vertex_jitter`` moves a drawn mesh vertex within its dual cell on the
        mesh's triangles (:meth:`MeshSource._jitter_dual`), and a cloud's point that
        has a normal on its osculating disk (:meth:`PointSetSource._jitter_osculating`);
        ``lift`` (``normal_lift``) makes the areas that ``weighted`` and fresh surface
        points follow those of the lifted surface ``(x, lift * n)``, and
        ``normal_scale`` smooths the normals the signals carry
        (:func:`~soam_core.lfs.smooth_normals`).
        A subclass must accept all of these keywords.  With
        ``jitter = 0`` and ``weighted = False`` it uses ``rng`` exactly as
        ``sample``.
        """
        X, L = self.sample(n, rng)
        return X, L, np.zeros(n), np.zeros_like(X)

    def display_points(self, max_points: int = 20000, seed: int = 0) -> np.ndarray:
        """Up to ``max_points`` input points (working coordinates), for drawing."""
        X, _ = self.sample(max_points, np.random.default_rng(seed))
        return X

    def describe(self) -> dict:
        return {"name": self.name, "ambient_dim": self.ambient_dim, "dim_hint": self.dim_hint,
                "points": self.n_points, "spacing": self.spacing,
                "has_boundary": bool(self.has_boundary),
                "scale": self.scale, "offset": np.asarray(self.offset).tolist()}


#: A cloud with estimated normals whose points scatter about their surface by more than this
#: share of their spacing (:meth:`PointSetSource.scatter`) is a noisy scan: the development
#: meshes' clean clouds reach 0.39, their scans at noise of one spacing 0.43 to 0.49, where 27
#: of 48 converge with sign_repair and 11 without (README, Noisy scans).  The diagnosis
#: names it
NOISY_SCATTER = 0.4

#: A cloud whose points scatter about their fitted planes by more than this share of their
#: spacing gets no crust (:meth:`PointSetSource.crusted`): a crust's triangles join the points
#: as they lie, about a spacing apart, so heights off the surface of a quarter of the spacing
#: tilt them by up to about 27° (atan 0.5), the angle the project counts a normal as off at.
#: Measured (README, Defaults that read the input): scans at noise 0.25 of their spacing
#: (scatter 0.18-0.20) converge as often with the crust as without, at noise 0.5 (0.30-0.32)
#: far less often; the clean clouds the crust gains (pig, vessel, thing_1146164, screwdriver)
#: scatter 0.04-0.17, and those above 0.25 (octopus, the dragon, the sword, the heptoroid,
#: knight_sparse: thin parts sampled more sparsely than their thickness) fail either way
CRUST_MAX_SCATTER = 0.25


def _mirror_agreement(N: np.ndarray, P: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """n_i . m(n_j) for each pair (i, j): m reflects across the plane that bisects
    P_i P_j at right angles.  +1 when the two normals are those of a common circle
    through both points (facing the same way along it), -1 when one is flipped."""
    d = P[j] - P[i]
    ln = np.linalg.norm(d, axis=1, keepdims=True)
    d = d / np.where(ln > 0, ln, 1.0)
    return (N[i] * N[j]).sum(1) - 2.0 * (N[i] * d).sum(1) * (N[j] * d).sum(1)


def _median_nn(dist: np.ndarray) -> float:
    """Median nearest-other-point distance from k-NN distances (first column is
    the point itself), ignoring exact duplicates."""
    d = np.where(dist > 0, dist, np.inf)[:, 1:4].min(axis=1)
    d = d[np.isfinite(d)]
    return float(np.median(d)) if len(d) else 0.0


class PointSetSource(Source):
    """A finite sample: signals are its points drawn uniformly with replacement.

    With ``jitter = c > 0`` (``sample_jitter``) each drawn point is moved by a
    random offset in its tangent space, uniform in a disk (a segment, for a
    curve) of radius c times its local spacing.  The tangent space is spanned
    by the ``dim_hint`` principal directions of the point's 8 nearest samples.
    A sparse sample otherwise leaves edges of the network that no signal
    witnesses, and those holes never close.  The offset stays near the surface
    (its distance from it is of order κ·(c·h)² for curvature κ and spacing h).
    """

    def __init__(self, points: np.ndarray, *, name: str = "points", dim_hint: int = 2,
                 reference: Topology | None = None, lfs: np.ndarray | None = None,
                 normalise: bool = True, estimate_normals: bool = False,
                 normals: np.ndarray | None = None):
        P = np.asarray(points, dtype=np.float64)
        self.name = name
        self.ambient_dim = P.shape[1]
        self.dim_hint = dim_hint
        self.reference = reference
        if normalise:
            self.scale, self.offset = _normaliser(P.min(axis=0), P.max(axis=0))
        else:
            self.scale, self.offset = 1.0, np.zeros(P.shape[1])
        self.points = np.ascontiguousarray((P - self.offset) * self.scale)
        self.n_points = len(P)
        self.lfs = None if lfs is None else np.asarray(lfs, dtype=np.float64) * self.scale
        # one k-NN query gives the median spacing, the local spacing and the
        # neighbours the tangent frames are fitted to
        k = min(9, self.n_points)
        #: the k-d tree of ``points``, built once for every neighbour query on them
        self.tree = cKDTree(self.points)
        d, nn = self.tree.query(self.points, k=k, workers=-1)
        self.spacing = _median_nn(d)
        #: per point: radius of the ball holding its 6 nearest other samples
        self.local_spacing = np.ascontiguousarray(d[:, min(7, self.n_points) - 1])
        self._knn = nn[:, 1:]  # up to 8 nearest other samples
        self._area_cdf = None
        surface3 = dim_hint == 2 and self.ambient_dim == 3
        if normals is not None and surface3:
            # the file's own (a scanner's, a photogrammetry tool's): unit length, as given
            N = np.asarray(normals, dtype=np.float64)
            ln = np.linalg.norm(N, axis=1, keepdims=True)
            self.normals = np.ascontiguousarray(N / np.where(ln > 0, ln, 1.0))
            self.normals_given = True
        elif estimate_normals and surface3 and self.n_points > 9:
            self.normals = self.estimate_normals()
            self.normals_estimated = True

    def describe(self) -> dict:
        d = super().describe()
        d["normals"] = ("given" if self.normals_given else "estimated"
                        if self.normals_estimated else "mesh" if self.normals is not None
                        else None)
        if self._capped is not None:  # looked for (a closed cloud's run): what was filled
            extra = self._capped.n_points - self.n_points
            d["caps"] = {"loops": len(self.caps), "points": int(extra)}
        drawn = self._capped if self._capped is not None else self
        if drawn._crusted is not None:  # refined by its crust (cloud_normals = "crust")
            if drawn.crust_info:
                d["crust"] = dict(drawn.crust_info)
            drawn = drawn._crusted
        if drawn.sign_flips is not None:  # repaired (sign_repair): how many were turned
            d["sign_flips"] = int(drawn.sign_flips)
        return d

    _scatter: float | None = None

    def scatter(self) -> float:
        """How far the points scatter about their surface, against their spacing: the
        median over the points of the RMS distance of their 8 nearest samples from those
        samples' own fitted plane, over the median spacing (R^3 only; 0 elsewhere).  A
        clean sample's is its curvature's (the 48 development meshes' vertices: at most
        0.39, on knight_sparse's 502; even random points on them: at most 0.27); a scan
        whose points are moved by noise of one spacing gives 0.43-0.49.  Computed on first
        use."""
        if self._scatter is None:
            if self.ambient_dim != 3 or self.n_points < 10 or not self.spacing > 0:
                self._scatter = 0.0
            else:
                ev = self._scatter_eig(self.points[self._knn] - self.points[:, None, :])[0]
                rms = np.sqrt(np.maximum(ev[:, 0], 0.0) / self._knn.shape[1])
                self._scatter = float(np.median(rms) / self.spacing)
        return self._scatter

    #: how many normals :meth:`sign_repaired` turned round, once it was called
    sign_flips: int | None = None
    _repaired = None
    #: :meth:`sign_repaired` turns a normal that disagrees with at least this many of
    #: its 8 nearest samples' normals, when those agree with one another
    LONE_SIGN_VOTES = 7
    #: and looks again this many times (a pair of outliers side by side)
    LONE_SIGN_PASSES = 3

    def sign_repaired(self) -> PointSetSource:
        """The cloud the signals are drawn from with ``sign_repair``: this one with the
        sign of each estimated normal that stands alone turned round, or this one itself
        when its normals are not estimated or none stands alone.  A normal stands alone
        when it points against at least :attr:`LONE_SIGN_VOTES` of its 8 nearest samples'
        normals (by their plain dot product) while those agree with their own mean: in a
        noisy scan (noise of the order of the spacing) a point in the noise's tail lies
        above all its neighbours, its edges to them are steep, and the mirror test the
        orientation trusts (:meth:`estimate_normals`) then takes opposite normals for
        agreeing ones.  Up to :attr:`LONE_SIGN_PASSES` passes.  On a clean cloud a point
        of a part thinner than the spacing can have its 8 nearest on the far face, whose
        normals do point the other way, and is turned wrongly (35 of the 51 turned over the
        48 development vertex clouds); over 960 runs of clouds with noise up to half a
        spacing that moved 5 verdicts, 3 of them for the better (README, Defaults that read
        the input)."""
        if not (self.normals_estimated and self.ambient_dim == 3 and self.dim_hint == 2):
            return self
        if self._repaired is None:  # from the normals as estimated, before any smoothing
            N = (self._given_normals if self._given_normals is not None else self.normals).copy()
            knn = self._knn
            flips = 0
            for _ in range(self.LONE_SIGN_PASSES):
                Nq = N[knn]
                against = ((Nq * N[:, None, :]).sum(-1) < 0).sum(1)
                together = ((Nq * Nq.mean(1)[:, None, :]).sum(-1) > 0).all(1)
                lone = together & (against >= self.LONE_SIGN_VOTES)
                if not lone.any():
                    break
                N[lone] *= -1.0
                flips += int(lone.sum())
            self.sign_flips = flips
            self._repaired = self
            if flips:
                c = self._with_normals(N)
                c._repaired = c
                self._repaired = c
        return self._repaired

    def _with_normals(self, N: np.ndarray) -> PointSetSource:
        """A copy of this cloud with the normals ``N``, and everything made from the
        normals (smoothing, osculating fits, area weights, the 1-sample test, caps,
        repairs) to be made again from them."""
        import copy

        c = copy.copy(self)
        c.normals = np.ascontiguousarray(N)
        c._view, c._given_normals, c._osc, c._area_cdf, c._thin = \
            (0.0, 0.0), None, None, None, None
        c._capped, c._repaired = None, None
        return c

    #: what :meth:`crusted` did: the crust's triangles, how many points took its normal
    #: and how many fitted ones it turned; or why there is no crust
    crust_info: dict | None = None
    _crusted = None

    def crusted(self) -> PointSetSource:
        """The cloud the signals are drawn from with ``cloud_normals = "crust"``: this one
        with its estimated normals refined by the closed crust of its Delaunay
        tetrahedra (:func:`~soam_core.crust.crust_refined`: the crust's normal where the
        crust about a point is a disk of small triangles, the fitted direction with the
        crust's sign elsewhere), or this one itself when its normals are not estimated, when
        its points scatter too far about their fitted planes (:meth:`scatter` above
        :data:`CRUST_MAX_SCATTER`: a crust's triangles join the points as they lie, so
        their normals tilt with the noise, and at noise of one spacing its inside and
        outside interleave) or when no crust could be made (then :attr:`crust_info` says
        why).  Made on first use and kept."""
        if not (self.normals_estimated and self.ambient_dim == 3 and self.dim_hint == 2
                and self.n_points > 9):
            return self
        if self._crusted is None:
            from .crust import CrustError, crust_refined

            self._crusted = self
            if self.scatter() > CRUST_MAX_SCATTER:
                self.crust_info = {"none": f"the points scatter {self.scatter():.2f} of their "
                                           f"spacing about their fitted planes, above "
                                           f"{CRUST_MAX_SCATTER}: too noisy or too sparse "
                                           "for its triangles"}
                return self
            fitted = self._given_normals if self._given_normals is not None else self.normals
            try:
                N, self.crust_info = crust_refined(self.points, fitted, self.local_spacing)
            except CrustError as e:
                self.crust_info = {"none": str(e)}
                return self
            c = self._with_normals(N)
            c._crusted, c.sign_flips = c, None
            self._crusted = c
        return self._crusted

    #: the loops found by :meth:`capped` (:class:`~soam_core.caps.Cap`), once it was called
    caps: tuple = ()
    _capped = None

    def capped(self) -> PointSetSource:
        """The cloud the signals of a closed surface's run are drawn from: this one with
        each flat face it left unsampled (a loop of edge samples with nothing inside,
        :mod:`soam_core.caps`) filled with points at the loop's spacing, and the normals
        estimated again with them; or this one itself, when it has no such loop or its
        normals are not estimated from its points.  Found on first use and kept (about a
        second for 50,000 points).  A mesh (its faces are all there) and a cloud with its
        own normals are never looked at, and report nothing."""
        if not (self.normals_estimated and self.ambient_dim == 3 and self.dim_hint == 2):
            return self
        if self._capped is None:
            from .caps import cap_points, find_caps

            self._capped = self
            self.caps = tuple(find_caps(self.points, self.tree, self.local_spacing))
            extra = cap_points(self.points, list(self.caps)) if self.caps else None
            if extra is not None and len(extra):
                c = PointSetSource(np.vstack([self.points, extra]), name=self.name,
                                   dim_hint=self.dim_hint, reference=self.reference,
                                   normalise=False, estimate_normals=True)
                c.scale, c.offset = self.scale, self.offset
                self._capped = c
        return self._capped

    #: a point's weight is at most this many times the median weight, so that
    #: a stray point far from the rest (a scanner outlier) does not take a
    #: large share of the signals
    MAX_WEIGHT_RATIO = 20.0

    #: (lift, normal_scale) that the normals and the area weights are for
    #: (:meth:`_prepare`); the normals as given or estimated are kept in
    #: ``_given_normals`` once they have been smoothed
    _view = (0.0, 0.0)
    _given_normals: np.ndarray | None = None

    def _prepare(self, lift: float, normal_scale: float) -> None:
        """Make the normals and area weights those of ``lift`` and ``normal_scale``
        (``normal_lift`` and ``normal_scale``).  Smoothed normals are cached by
        scale; the weights and every fit that depends on the normals are rebuilt
        when either changes."""
        key = (float(lift), float(normal_scale))
        if key == self._view:
            return
        if self.normals is not None and key[1] != self._view[1]:
            if self._given_normals is None:
                self._given_normals = self.normals
                self._smoothed = {0.0: self.normals}
            if key[1] not in self._smoothed:
                from .lfs import smooth_normals

                self._smoothed[key[1]] = smooth_normals(
                    self.points, self._given_normals, self._flat_areas(), key[1])
            self.normals = self._smoothed[key[1]]
            self._osc = None
        self._view = key
        self._forget_areas()

    def _flat_areas(self) -> np.ndarray:
        """The area each point stands for on the surface itself (not lifted, not
        clipped), up to a common factor: what its normal weighs when normals are
        smoothed."""
        return self.local_spacing ** self.dim_hint

    def _forget_areas(self) -> None:
        self._area_cdf = None

    def point_areas(self, lift: float | None = None) -> np.ndarray:
        """(n,) the area (the length, for a curve) each sample stands for, up to
        a common factor: the square of its local spacing (the spacing itself
        for a curve), clipped at :attr:`MAX_WEIGHT_RATIO` times the median.  With
        ``lift`` > 0 (default: the one :meth:`_prepare` was given) and normals, the
        area is that of the lifted surface ``(x, lift * n)``: times the stretch of
        the osculating fit's normal field."""
        w = self._flat_areas()
        lift = self._view[0] if lift is None else lift
        if lift > 0 and self.normals is not None and self.dim_hint == 2 \
                and self.ambient_dim == 3 and self.n_points > 9:
            # the lifted surface (x, lift n) stretches the tangent plane by the normal
            # field's derivative J: its area element is sqrt(det(I + lift^2 J J^T))
            J = self._osculating()[1]
            G = np.eye(2) + lift * lift * np.einsum("nad,nbd->nab", J, J)
            w = w * np.sqrt(np.maximum(np.linalg.det(G), 1.0))
        med = float(np.median(w)) if len(w) else 0.0
        if med > 0:
            w = np.minimum(w, self.MAX_WEIGHT_RATIO * med)
        return w

    def _draw(self, n, rng, weighted):
        """Indices of ``n`` samples: uniform, or by the area each stands for."""
        if not weighted:
            return rng.integers(0, self.n_points, size=n)
        if self._area_cdf is None:
            w = np.asarray(self.point_areas(), dtype=np.float64)
            if not (w.sum() > 0 and np.isfinite(w).all()):
                w = np.ones(self.n_points)
            self._area_cdf = np.cumsum(w) / w.sum()
        return np.minimum(np.searchsorted(self._area_cdf, rng.random(n), side="right"),
                          self.n_points - 1)

    def sample(self, n, rng):
        X, L, _, _ = self.sample_full(n, rng)
        return X, L

    normals: np.ndarray | None = None
    #: the normals were estimated from the points (``cloud_normals``), not given
    normals_estimated: bool = False
    #: the normals came with the points (a PLY cloud's nx, ny, nz), not from a mesh
    normals_given: bool = False

    _tangents: np.ndarray | None = None

    #: a fit's neighbours leave an angular gap around the point (seen in the fitted
    #: plane) of at most this many degrees, or the fit is made again with more of them
    FIT_GAP_DEGREES = 90.0
    #: the neighbourhood sizes tried in turn, the last one kept whatever its gap
    FIT_SIZES = (8, 12, 16, 24, 32)

    def _principal_axes(self) -> np.ndarray:
        """(n, d, d) per point: the eigenvectors (columns, by ascending eigenvalue)
        of the scatter of its 8 nearest samples, or, for a surface in R^3 where those
        8 lie to one side of it or along a line through it (an angular gap of more than
        :attr:`FIT_GAP_DEGREES` around it in the fitted plane), of the first of
        :attr:`FIT_SIZES` nearest that close the gap.  Meshes made of rings of vertices
        (the heptoroid: each vertex's 8 nearest on its own ring, a curve, whose plane is
        the tube's cross-section, 90° from the surface) and the edges of thin parts
        otherwise get a normal that lies in the surface."""
        Q = self.points[self._knn] - self.points[:, None, :]
        ev, vec = self._scatter_eig(Q)
        self._flatness = self._flatness_of(ev)  # the 8 nearest's, for fit_flatness
        sizes = [k for k in self.FIT_SIZES[1:] if k < self.n_points]
        if self.ambient_dim != 3 or self.dim_hint != 2 or not sizes:
            return vec
        gap = np.radians(self.FIT_GAP_DEGREES)
        todo = np.flatnonzero(self._max_gap(vec, Q) >= gap)
        if not len(todo):
            return vec
        nn = self.tree.query(self.points[todo], k=sizes[-1] + 1, workers=-1)[1]
        for k in sizes:
            Qk = self.points[nn[:, 1:k + 1]] - self.points[todo, None, :]
            vk = self._scatter_eig(Qk)[1]
            ok = np.ones(len(todo), dtype=bool) if k == sizes[-1] else \
                self._max_gap(vk, Qk) < gap
            vec[todo[ok]] = vk[ok]
            todo, nn = todo[~ok], nn[~ok]
            if not len(todo):
                break
        return vec

    @staticmethod
    def _scatter_eig(Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Eigenvalues and eigenvectors (columns), ascending, of the scatter of each row's
        offsets ``Q`` about their mean."""
        Qc = Q - Q.mean(axis=1, keepdims=True)
        return np.linalg.eigh(np.einsum("nki,nkj->nij", Qc, Qc))

    def _flatness_of(self, ev: np.ndarray) -> np.ndarray:
        """Least over summed eigenvalue of each scatter (zeros outside R^3)."""
        if self.ambient_dim != 3:
            return np.zeros(len(ev))
        return ev[:, 0] / np.maximum(ev.sum(axis=1), 1e-300)

    @staticmethod
    def _max_gap(vec: np.ndarray, Q: np.ndarray) -> np.ndarray:
        """Per row: the largest angle between consecutive offsets ``Q`` seen around the
        point in the plane of the two largest axes of ``vec``."""
        t1, t2 = vec[:, :, 2], vec[:, :, 1]
        a = np.sort(np.arctan2((Q * t2[:, None, :]).sum(-1), (Q * t1[:, None, :]).sum(-1)),
                    axis=1)
        return np.diff(np.concatenate([a, a[:, :1] + 2 * np.pi], axis=1), axis=1).max(axis=1)

    _flatness: np.ndarray | None = None

    def fit_flatness(self) -> np.ndarray:
        """(n,) per point: the least eigenvalue of the scatter of its 8 nearest samples over
        the sum of the three (0 when they lie on a plane, at most 1/3), the first fit an
        estimated normal is tried from (R^3 only: zeros elsewhere).  Kept from the normals'
        estimate, or computed on first use."""
        if self._flatness is None:
            Q = self.points[self._knn] - self.points[:, None, :]
            self._flatness = self._flatness_of(self._scatter_eig(Q)[0])
        return self._flatness

    _thin: np.ndarray | None = None

    def undersampled(self) -> np.ndarray | None:
        """(n,) per point of a surface sample in R^3 with normals: whether its local
        spacing (the radius of its 6 nearest others) exceeds the local feature size there
        (a mesh's own, ``lfs``, or else estimated from the points and their normals,
        :func:`~soam_core.lfs.local_feature_size`): whether the sample is not a 1-sample
        there, at a thin part or a narrow gap thinner than the samples' spacing, whose two
        sides the points alone do not tell apart.  None without normals or for another
        kind of input.  Computed on first use (about a second for 50,000 points)."""
        if self.normals is None or self.ambient_dim != 3 or self.dim_hint != 2 \
                or self.n_points < 10:
            return None
        if self._thin is None:
            lfs = self.lfs
            if lfs is None:
                from .lfs import local_feature_size

                N = self._given_normals if self._given_normals is not None else self.normals
                lfs = local_feature_size(self.points, N, tree=self.tree)
            self._thin = self.local_spacing > lfs
        return self._thin

    def _tangents_from(self, vec: np.ndarray) -> np.ndarray:
        # the largest dim_hint eigenvectors span the tangent
        top = vec[:, :, ::-1][:, :, :self.dim_hint]
        return np.ascontiguousarray(top.transpose(0, 2, 1))

    def tangent_frames(self) -> np.ndarray:
        """(n, dim_hint, d) orthonormal tangent directions at each point (PCA of
        its 8 nearest samples), computed on first use."""
        if self._tangents is None:
            self._tangents = self._tangents_from(self._principal_axes())
        return self._tangents

    def sample_full(self, n, rng, jitter=0.0, weighted=False, spread=0.0, vertex_jitter=0.0,
                    lift=0.0, normal_scale=0.0):
        self._prepare(lift, normal_scale)
        # A cloud whose points have normals (estimated: ``cloud_normals``) is a
        # sample of a surface like a mesh's vertices, and is jittered like them:
        # on each point's osculating disk, keeping its spacing (r_min_local).
        # Without normals, a flat disk in the tangent plane (``jitter``).
        if vertex_jitter > 0 and self.normals is not None and self.dim_hint == 2:
            idx, X, L, S, N = self._sample_points(n, rng, 0.0, weighted)
            X, N = self._jitter_osculating(idx, X, S, N, rng, vertex_jitter)
            return X, L, S, N
        return self._sample_points(n, rng, jitter, weighted)[1:]

    def estimate_normals(self) -> np.ndarray:
        """(n, 3) unit normals of a surface sample in R^3, with consistent signs.

        A point's normal is the least principal direction of its 8 nearest
        samples.  The signs are made to agree along the k-NN graph (Hoppe et
        al., "Surface reconstruction from unorganized points", SIGGRAPH 1992),
        judged by the *mirror agreement* of each edge p-q: n_p . m(n_q), where
        m reflects across the plane that bisects p-q at right angles
        (:func:`_mirror_agreement`).  Two points of a common circle or sphere
        have normals that are each other's mirror images, however far the
        surface turns between them, so the test is right where the plain
        n_p . n_q is wrong: across a sharp crease, across the two sides of a
        thin part, and across a narrow gap whose sides face each other; on a
        gently curved surface the two agree.  First a minimum spanning tree of
        the graph whose edge costs 1 - |agreement| is walked; each connected
        piece starts from its point of largest x, whose normal is made to
        point along +x (outward, for a closed surface).  A walk that takes one
        wrong edge flips everything beyond it (boat: 42 % of its points in one
        piece), so the signs are then made to agree globally
        (:meth:`_orient_spectral`).  Pieces of the k-NN graph that do not
        reach each other (a densely sampled detail whose 8 nearest neighbours
        all lie within it) are linked to the rest by their shortest edges out
        (:meth:`_bridged`), so that they are oriented with it rather than by
        their own largest x.
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import breadth_first_order, connected_components, \
            minimum_spanning_tree

        n = self.n_points
        P = self.points
        vec = self._principal_axes()
        if self._tangents is None:  # the same fit gives the jitter's tangent frames
            self._tangents = self._tangents_from(vec)
        nrm = np.ascontiguousarray(vec[:, :, 0])
        rows, cols = self._bridged(np.repeat(np.arange(n), self._knn.shape[1]),
                                   self._knn.ravel())
        w = 1.0 - np.abs(_mirror_agreement(nrm, P, rows, cols)) + 1e-6
        G = coo_matrix((w, (rows, cols)), shape=(n, n)).tocsr()
        T = minimum_spanning_tree(G.maximum(G.T))
        T = T.maximum(T.T)
        ncomp, lab = connected_components(T, directed=False)
        order = np.argsort(-P[:, 0], kind="stable")
        _, at = np.unique(lab[order], return_index=True)
        sign = np.ones(n)
        for root in order[at]:  # the point of largest x of each piece
            if nrm[root, 0] < 0:
                sign[root] = -1.0
            seq, pred = breadth_first_order(T, root, directed=False)
            child = seq[1:]
            agree = np.where(_mirror_agreement(nrm, P, pred[child], child) < 0, -1.0, 1.0)
            for v, a in zip(child.tolist(), agree.tolist()):  # parents come first
                sign[v] = sign[pred[v]] * a
        nrm *= sign[:, None]
        dv = P[cols] - P[rows]
        dl = np.linalg.norm(dv, axis=1)
        across = np.abs((dv * nrm[rows]).sum(1)) / np.where(dl > 0, dl, 1.0)
        return self._orient_spectral(nrm, rows, cols, across, lab, order[at])

    #: links from a piece of the k-NN graph to the rest: at most this many, the shortest
    BRIDGES = 8

    def _bridged(self, rows, cols):
        """The k-NN graph's edges ``(rows, cols)`` plus, for each of its connected
        pieces but the largest, its :attr:`BRIDGES` shortest edges to points of
        other pieces (both ways), found among each point's 32 nearest samples,
        or, for a piece none of whose points has another piece that near, by a
        search over all the points outside it (for the 50 largest such pieces;
        the rest stay apart)."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        n = self.n_points
        k, lab = connected_components(coo_matrix((np.ones(len(rows)), (rows, cols)),
                                                 shape=(n, n)), directed=False)
        if k == 1:
            return rows, cols
        size = np.bincount(lab)
        small = np.flatnonzero(lab != np.argmax(size))
        d, j = self.tree.query(self.points[small], k=min(33, n), workers=-1)
        out = lab[j] != lab[small][:, None]
        first = np.where(out.any(1), out.argmax(1), -1)
        has = first >= 0
        p_i = small[has]
        q_i = j[has, first[has]]
        dist = d[has, first[has]]
        add_r, add_c = [], []
        # per piece: its shortest links (sorted by piece, then by length)
        o = np.lexsort((dist, lab[p_i]))
        p_i, q_i, pl = p_i[o], q_i[o], lab[p_i[o]]
        start = np.flatnonzero(np.r_[True, pl[1:] != pl[:-1]])
        rank = np.arange(len(pl)) - np.repeat(start, np.diff(np.r_[start, len(pl)]))
        keep = rank < self.BRIDGES
        add_r.append(p_i[keep])
        add_c.append(q_i[keep])
        linked = np.zeros(k, dtype=bool)
        linked[pl] = True
        linked[np.argmax(size)] = True
        lonely = np.flatnonzero(~linked)
        for c in lonely[np.argsort(-size[lonely], kind="stable")][:50]:
            inside = np.flatnonzero(lab == c)
            outside = np.flatnonzero(lab != c)
            dd, jj = cKDTree(self.points[outside]).query(self.points[inside], k=1)
            best = np.argsort(dd, kind="stable")[:self.BRIDGES]
            add_r.append(inside[best])
            add_c.append(outside[jj[best]])
        ar = np.concatenate(add_r)
        ac = np.concatenate(add_c)
        return np.concatenate([rows, ar, ac]), np.concatenate([cols, ac, ar])

    #: a graph edge's weight in the spectral orientation is (1 - sine of its angle to
    #: the tangent plane) to this power: 0.68 at 10°, 0.25 at 30°, so that edges along
    #: the surface count most; the mirror agreement makes the far side of a thin part
    #: a witness too, at a lower weight
    ORIENT_POWER = 2

    def _orient_spectral(self, nrm, rows, cols, across, lab, roots):
        """The signs of ``nrm`` (already walked along the spanning tree) made to agree
        globally: the leading eigenvector of the signed agreement matrix of the graph
        (an edge's entry its mirror agreement, weighted by how tangential the edge
        is, normalised by the degrees) is the relaxation of
        the sign assignment that agrees with the most weight (for a graph whose signs
        can all agree, exactly that assignment).  A walk that crossed a thin part once
        flips everything beyond; the eigenvector does not depend on one edge.  Each
        piece of the graph (``lab``) is done alone; pieces under 10 points, or whose
        eigenvector does not converge, keep the walk's signs.  Then each piece's
        point of largest x (``roots``) points along +x, as the walk's did."""
        from scipy.sparse import coo_matrix, diags
        from scipy.sparse.linalg import ArpackError, eigsh

        n = self.n_points
        dot = _mirror_agreement(nrm, self.points, rows, cols)
        a = (1.0 - np.minimum(across, 1.0)) ** self.ORIENT_POWER * np.abs(dot)
        W = coo_matrix((a * np.sign(dot), (rows, cols)), shape=(n, n)).tocsr()
        W = 0.5 * (W + W.T)
        deg = np.asarray(abs(W).sum(1)).ravel()
        dinv = diags(1.0 / np.sqrt(np.maximum(deg, 1e-12)))
        M = dinv @ W @ dinv
        out = nrm.copy()
        for c in range(lab.max() + 1):
            idx = np.flatnonzero(lab == c)
            if len(idx) < 10:
                continue
            try:
                _, v = eigsh(M[idx][:, idx], k=1, which="LA", v0=np.ones(len(idx)), tol=1e-6,
                             maxiter=5000)
            except ArpackError:  # no convergence: the walk's signs stand
                continue
            out[idx] *= np.where(v[:, 0] < 0, -1.0, 1.0)[:, None]
        for root in roots:
            if out[root, 0] < 0:
                out[lab == lab[root]] *= -1.0
        return out

    _osc = None

    def _osculating(self):
        """Per point of a cloud with normals: a tangent frame ``T`` (2, 3) orthogonal
        to its normal, the normal field's derivative ``J`` (2, 3) along it and the
        Hessian ``H`` (2, 2) of the surface's height over the tangent plane, fitted by
        least squares to its 8 nearest samples (those whose normal is within 60° of
        its own: the others are the far side of a thin part)."""
        if self._osc is None:
            nv = self.normals
            a = np.zeros_like(nv)
            a[:, 0] = 1.0
            a[np.abs(nv[:, 0]) > 0.9] = (0.0, 1.0, 0.0)
            t1 = a - (a * nv).sum(1, keepdims=True) * nv
            ln = np.linalg.norm(t1, axis=1, keepdims=True)
            t1 = t1 / np.where(ln > 0, ln, 1.0)
            T = np.stack([t1, np.cross(nv, t1)], axis=1)
            nb = self._knn
            keep = ((nv[nb] * nv[:, None, :]).sum(-1) > 0.5)[..., None]
            D = np.einsum("nkd,nad->nka", self.points[nb] - self.points[:, None, :], T) * keep
            dN = (nv[nb] - nv[:, None, :]) * keep
            A = np.einsum("nka,nkb->nab", D, D)
            A += (1e-3 * np.trace(A, axis1=1, axis2=2) + 1e-12)[:, None, None] * np.eye(2)
            J = np.linalg.solve(A, np.einsum("nka,nkd->nad", D, dN))
            H = -np.einsum("nad,nbd->nab", J, T)  # dn = -T^T H u for a height z = u^T H u / 2
            H = 0.5 * (H + H.transpose(0, 2, 1))
            ok = (np.linalg.norm(nv, axis=1) > 0)[:, None, None]
            self._osc = tuple(np.ascontiguousarray(M * ok) for M in (T, J, H))
        return self._osc

    def _jitter_osculating(self, idx, X, S, N, rng, c):
        """The drawn points ``X`` (normals ``N``) moved to a uniform random point
        of their osculating disk of radius ``c`` times the local spacing ``S``,
        with the normal the fitted surface has there.  The spacing is kept:
        the signals still come from this finite sample's neighbourhoods, whose
        spacing bounds the resolution it can witness (``r_min_local``)."""
        T, J, H = self._osculating()
        n = len(idx)
        rad = np.sqrt(rng.random(n)) * c * S
        ang = rng.random(n) * (2 * np.pi)
        u = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
        Ti, Ji = T[idx], J[idx]
        z = 0.5 * np.einsum("na,nab,nb->n", u, H[idx], u)
        X = X + np.einsum("na,nad->nd", u, Ti) + z[:, None] * N
        M = N + np.einsum("na,nad->nd", u, Ji)
        ln = np.linalg.norm(M, axis=1, keepdims=True)
        return X, np.where(ln > 0, M / np.where(ln > 0, ln, 1.0), N)

    def _sample_points(self, n, rng, jitter, weighted):
        """``(idx, X, L, S, N)``: which samples were drawn, and ``sample_full``'s tuple."""
        idx = self._draw(n, rng, weighted)
        L = self.lfs[idx] if self.lfs is not None else np.full(n, np.inf)
        N = self.normals[idx] if self.normals is not None else np.zeros((n, self.ambient_dim))
        X = self.points[idx]
        S = self.local_spacing[idx]
        if jitter > 0 and self.n_points > self.dim_hint + 1:
            if self.dim_hint == 2:  # uniform in the disk
                rad = np.sqrt(rng.random(n))
                ang = rng.random(n) * (2 * np.pi)
                uv = np.stack([rad * np.cos(ang), rad * np.sin(ang)], axis=1)
            else:  # uniform on the segment
                uv = rng.uniform(-1.0, 1.0, (n, 1))
            uv *= (jitter * S)[:, None]
            X = X + np.einsum("nk,nkd->nd", uv, self.tangent_frames()[idx])
            # jittered signals are fresh points of each sample's disk: they witness the
            # network everywhere, so the sample's spacing bounds nothing (r_min_local)
            S = np.zeros(n)
        return idx, X, L, S, N

    def display_points(self, max_points=20000, seed=0):
        if self.n_points <= max_points:
            return self.points
        idx = np.random.default_rng(seed).choice(self.n_points, max_points, replace=False)
        return self.points[np.sort(idx)]


def drawn_source(source: Source, params, *, has_boundary: bool, bare: bool = False) -> Source:
    """The source a run's signals are drawn from, given its ``params``: a closed cloud's
    unsampled flat faces filled (``cloud_caps``, not on an input with boundary), its
    fitted normals refined by its crust (``cloud_normals = "crust"``), and a noisy scan's
    lone flipped normals turned (``sign_repair``); neither caps nor repair for a cloud
    whose normals are left out of the run (``bare``).  Each step is made once per source
    and kept, so calling this per batch costs nothing after the first."""
    if params.cloud_caps and not bare and not has_boundary and hasattr(source, "capped"):
        source = source.capped()  # a closed cloud's unsampled flat faces filled
    if params.cloud_normals == "crust" and hasattr(source, "crusted"):
        source = source.crusted()  # the fitted normals refined by the cloud's crust
    if params.sign_repair and not bare and hasattr(source, "sign_repaired"):
        source = source.sign_repaired()  # a noisy scan's lone flipped normals turned
    return source


def _triangle_weights(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 3) barycentric weights of points uniform in a triangle (two draws each)."""
    r1 = np.sqrt(rng.random(n))[:, None]
    r2 = rng.random(n)[:, None]
    return np.hstack([1 - r1, r1 * (1 - r2), r1 * r2])


def _blend(A: np.ndarray, w: np.ndarray, i0, i1, i2) -> np.ndarray:
    """Rows ``i0, i1, i2`` of ``A`` mixed by the barycentric weights ``w`` (n, 3)."""
    return w[:, :1] * A[i0] + w[:, 1:2] * A[i1] + w[:, 2:] * A[i2]


class MeshSource(PointSetSource):
    """A triangle mesh: its vertices are the sample (the paper's protocol), or,
    with ``sampling="surface"``, fresh area-uniform points on its triangles."""

    def __init__(self, vertices, faces, *, name="mesh", sampling="vertices", lfs=None):
        V = np.asarray(vertices, dtype=np.float64)
        F = np.asarray(faces, dtype=np.int64)
        ref = analyse(len(V), np.zeros((0, 2), np.int64), F, 2)
        super().__init__(V, name=name, dim_hint=2, reference=ref, lfs=lfs)
        self.faces = F
        self.has_boundary = ref.boundary_loops > 0
        if V.shape[1] == 3:
            from .lfs import vertex_normals

            self.normals = vertex_normals(V, F)
        self.sampling = sampling
        if sampling == "surface":
            self.spacing = None

    _cdf = None

    def triangle_areas(self, lift: float | None = None) -> np.ndarray:
        """(faces,) each triangle's area in working coordinates (valid in any R^d);
        with ``lift`` > 0 (default: the one :meth:`_prepare` was given) and normals,
        the area of the lifted triangle, corners ``(x, lift * n)``.  Its points, with
        normals interpolated between the corners' as signals carry them, are the
        linear triangle of R^2d, so a uniform point of the flat triangle is uniform
        on it too."""
        W, F = self.points, self.faces
        lift = self._view[0] if lift is None else lift
        if lift > 0 and self.normals is not None:
            W = np.hstack([W, lift * self.normals])
        a = W[F[:, 1]] - W[F[:, 0]]
        b = W[F[:, 2]] - W[F[:, 0]]
        if W.shape[1] == 3:
            return 0.5 * np.linalg.norm(np.cross(a, b), axis=1)
        return 0.5 * np.sqrt(np.maximum(0, (a * a).sum(1) * (b * b).sum(1) - (a * b).sum(1) ** 2))

    def point_areas(self, lift: float | None = None):
        """(n,) a third of each vertex's one-ring area: the area it stands for (lifted
        as in :meth:`triangle_areas`)."""
        return np.bincount(self.faces.ravel(),
                           weights=np.repeat(self.triangle_areas(lift) / 3.0, 3),
                           minlength=self.n_points)

    def _flat_areas(self):
        return self.point_areas(0.0)

    def _forget_areas(self):
        self._area_cdf = None
        self._cdf = None
        self._cells = None

    _ring = None

    def _neighbours(self):
        """CSR (indptr, indices) of each vertex's neighbours along mesh edges."""
        if self._ring is None:
            F = self.faces
            e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
            e = np.unique(np.concatenate([e, e[:, ::-1]]), axis=0)
            indptr = np.zeros(self.n_points + 1, dtype=np.int64)
            np.cumsum(np.bincount(e[:, 0], minlength=self.n_points), out=indptr[1:])
            self._ring = (indptr, np.ascontiguousarray(e[:, 1]))
        return self._ring

    def sample_full(self, n, rng, jitter=0.0, weighted=False, spread=0.0, vertex_jitter=0.0,
                    lift=0.0, normal_scale=0.0):
        self._prepare(lift, normal_scale)
        # a mesh's vertices are drawn as they are (the paper's protocol), or
        # by the area each stands for; sampling="surface" draws between them.
        # ``jitter`` is the point clouds' parameter; a mesh has its own.
        if self.sampling != "surface":
            idx, X, L, S, N = self._sample_points(n, rng, 0.0, weighted)
            if vertex_jitter > 0:
                X, N = self._jitter_dual(idx, rng, vertex_jitter)
            if spread > 0 and self.normals is not None:
                N = self._spread_normals(idx, N, rng, spread)
            return X, L, S, N
        X, L, F, w = self._surface(n, rng)
        N = np.zeros_like(X)
        if self.normals is not None:
            N = _blend(self.normals, w, F[:, 0], F[:, 1], F[:, 2])
        return X, L, np.zeros(n), N

    def sample(self, n, rng):
        if self.sampling != "surface":
            return super().sample(n, rng)
        X, L, _, _ = self._surface(n, rng)
        return X, L

    _cells = None

    def _dual_cells(self):
        """Per vertex, its corners in the faces, as CSR: ``(indptr, next, prev,
        cumulative area)``, the corners of each vertex contiguous, each with the
        face's other two vertices in order and weighted by the face's area (a third
        of which is the vertex's dual cell there)."""
        if self._cells is None:
            F = self.faces
            corner = F.ravel()
            order = np.argsort(corner, kind="stable")
            face = np.repeat(np.arange(len(F)), 3)[order]
            slot = np.tile(np.arange(3), len(F))[order]
            indptr = np.zeros(self.n_points + 1, dtype=np.int64)
            np.cumsum(np.bincount(corner, minlength=self.n_points), out=indptr[1:])
            self._cells = (indptr, np.ascontiguousarray(F[face, (slot + 1) % 3]),
                           np.ascontiguousarray(F[face, (slot + 2) % 3]),
                           np.cumsum(self.triangle_areas()[face]))
        return self._cells

    def _jitter_dual(self, idx, rng, c):
        """The drawn vertices ``idx`` moved to a uniform random point of their dual
        cell: in one of their faces (picked by area), the part whose barycentric
        weight is largest at the vertex, a third of the face.  The cell is shrunk
        towards the vertex by ``min(1, 2 c)`` (so ``c = 0.5``, the default, reaches
        the edges' midpoints: half-way to the neighbours).  Normals are interpolated
        between the face's vertex normals, as for fresh surface points (zeros where
        the mesh has none, outside R^3)."""
        indptr, nxt, prv, cum = self._dual_cells()
        n = len(idx)
        first, last = indptr[idx], indptr[idx + 1] - 1
        ok = last >= first  # a vertex in no face stays where it is
        every = bool(ok.all())
        lo = cum[first - 1]  # wraps to the last entry for first = 0: mended below
        lo[first == 0] = 0.0
        hi = cum[np.maximum(last, 0)]
        k = np.searchsorted(cum, lo + rng.random(n) * (hi - lo), side="right")
        np.clip(k, first, np.maximum(last, first), out=k)
        w = np.sort(_triangle_weights(rng, n), axis=1)[:, ::-1]  # the vertex's third
        w[:, 1:] *= min(1.0, 2.0 * c)
        w[:, 0] = 1.0 - w[:, 1] - w[:, 2]
        if every:
            o1, o2 = nxt[k], prv[k]
        else:
            k[~ok] = 0
            w[~ok] = (1.0, 0.0, 0.0)
            o1 = np.where(ok, nxt[k], idx)
            o2 = np.where(ok, prv[k], idx)
        X = _blend(self.points, w, idx, o1, o2)
        if self.normals is None:
            return X, np.zeros_like(X)
        return X, _blend(self.normals, w, idx, o1, o2)

    def _spread_normals(self, idx, N, rng, spread):
        """The normals ``N`` of the drawn vertices ``idx``, each blended with a random
        neighbour's by a uniform fraction in [0, spread]: the vertex stays where it
        is, and at a sharp crease the normals between the two faces' get witnesses too."""
        n = len(idx)
        indptr, nb = self._neighbours()
        deg = indptr[idx + 1] - indptr[idx]
        pick = rng.random(n)
        t = rng.random(n) * spread
        ok = deg > 0
        u = np.where(ok, nb[np.minimum(indptr[idx] + (pick * deg).astype(np.int64),
                                       len(nb) - 1)], idx)
        return (1.0 - t)[:, None] * N + t[:, None] * self.normals[u]

    def _surface(self, n, rng):
        if self._cdf is None:
            area = self.triangle_areas()
            self._cdf = np.cumsum(area) / area.sum()
        t = np.minimum(np.searchsorted(self._cdf, rng.random(n)), len(self.faces) - 1)
        w = _triangle_weights(rng, n)
        F = self.faces[t]
        X = _blend(self.points, w, F[:, 0], F[:, 1], F[:, 2])
        if self.lfs is not None:
            L = np.minimum(np.minimum(self.lfs[F[:, 0]], self.lfs[F[:, 1]]), self.lfs[F[:, 2]])
        else:
            L = np.full(n, np.inf)
        return X, L, F, w

    def describe(self):
        d = super().describe()
        d["faces"] = int(len(self.faces))
        d["sampling"] = self.sampling
        return d


# ============================================================================ shapes
@dataclass(frozen=True)
class ShapeSpec:
    name: str
    description: str
    dim: int  # 1 curve, 2 surface
    ambient: int
    fn: Callable  # (u[, v]) arrays -> (n, ambient) points
    ranges: tuple  # ((u0,u1)[, (v0,v1)])
    reference: tuple  # per component (euler, orientable[, boundary loops])
    manifold: bool = True


def _torus(u, v, R=1.0, r=0.4):
    return np.stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u),
                     r * np.sin(v)], axis=-1)


def _sphere(u, v):
    return np.stack([np.sin(v) * np.cos(u), np.sin(v) * np.sin(u), np.cos(v)], axis=-1)


def _helix(t, windings=8, R=1.0, r=0.4):
    return _torus(t, windings * t, R, r)


def _knot(t, p=2, q=3, R=1.0, r=0.45):
    return _torus(p * t, q * t, R, r)


def _klein4(u, v, R=1.0, r=0.5):
    # a flat-ish embedding of the Klein bottle in R^4
    return np.stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u),
                     r * np.sin(v) * np.cos(u / 2), r * np.sin(v) * np.sin(u / 2)], axis=-1)


def _cylinder(u, v):
    return np.stack([np.cos(u), np.sin(u), v], axis=-1)


def _annulus(u, v):
    return np.stack([v * np.cos(u), v * np.sin(u), np.zeros_like(u)], axis=-1)


def _moebius(u, v):
    # a strip of half-width |v| ≤ 0.35 round the unit circle, half a twist
    w = 1.0 + v * np.cos(u / 2)
    return np.stack([w * np.cos(u), w * np.sin(u), v * np.sin(u / 2)], axis=-1)


def _klein3(u, v, a=2.0):
    # the "figure-8" immersion in R^3, which intersects itself along a circle
    c, s = np.cos(u / 2), np.sin(u / 2)
    w = a + c * np.sin(v) - s * np.sin(2 * v)
    return np.stack([w * np.cos(u), w * np.sin(u), s * np.sin(v) + c * np.sin(2 * v)], axis=-1)


TWO_PI = 2 * np.pi
SHAPES: dict[str, ShapeSpec] = {
    "sphere": ShapeSpec("sphere", "unit sphere (genus 0)", 2, 3, _sphere,
                        ((0, TWO_PI), (0, np.pi)), ((2, True),)),
    "torus": ShapeSpec("torus", "torus R = 1, r = 0.4 (genus 1)", 2, 3, _torus,
                       ((0, TWO_PI), (0, TWO_PI)), ((0, True),)),
    "helix": ShapeSpec("helix", "helical curve winding 8 times round a torus ([P09] Fig. 1)",
                       1, 3, _helix, ((0, TWO_PI),), ((0, True),)),
    "knot": ShapeSpec("knot", "(2,3) torus knot, the trefoil", 1, 3, _knot,
                      ((0, TWO_PI),), ((0, True),)),
    "klein4d": ShapeSpec("klein4d", "Klein bottle embedded in R^4 (non-orientable, χ = 0)",
                         2, 4, _klein4, ((0, TWO_PI), (0, TWO_PI)), ((0, False),)),
    "klein3d": ShapeSpec("klein3d", "Klein bottle immersed in R^3: not a manifold there "
                         "([P09] Fig. 13)", 2, 3, _klein3, ((0, TWO_PI), (0, TWO_PI)),
                         ((0, False),), manifold=False),
    # surfaces with boundary: reference (χ, orientable, boundary loops)
    "hemisphere": ShapeSpec("hemisphere", "upper unit hemisphere, open at the equator "
                            "(a disk: χ = 1, 1 boundary loop)", 2, 3, _sphere,
                            ((0, TWO_PI), (0, np.pi / 2)), ((1, True, 1),)),
    "cylinder": ShapeSpec("cylinder", "open cylinder, radius 1, height 2 (χ = 0, 2 boundary "
                          "loops)", 2, 3, _cylinder, ((0, TWO_PI), (-1.0, 1.0)),
                          ((0, True, 2),)),
    "annulus": ShapeSpec("annulus", "flat annulus, radii 0.4 and 1, in R^3 (χ = 0, 2 boundary "
                         "loops)", 2, 3, _annulus, ((0, TWO_PI), (0.4, 1.0)), ((0, True, 2),)),
    "moebius": ShapeSpec("moebius", "Möbius strip, width 0.7 round the unit circle "
                         "(non-orientable, χ = 0, 1 boundary loop)", 2, 3, _moebius,
                         ((0, TWO_PI), (-0.35, 0.35)), ((0, False, 1),)),
}


class ShapeSource(Source):
    """A parametric shape sampled afresh at each signal, uniformly by area
    (or arc length): parameters are drawn uniformly, then kept with
    probability proportional to the local area element (rejection)."""

    def __init__(self, spec: ShapeSpec):
        self.spec = spec
        self.name = spec.name
        self.ambient_dim = spec.ambient
        self.dim_hint = spec.dim
        self.expect_manifold = spec.manifold
        ref = [(int(x[0]), bool(x[1]), int(x[2]) if len(x) > 2 else 0) for x in spec.reference]
        comps = tuple(Component(0, 0, 0, e, o, b == 0,
                                None if spec.dim == 1 else surface_genus(e, o, b), b, True)
                      for e, o, b in ref)
        self.reference = Topology(spec.dim, 0, 0, 0, sum(e for e, _, _ in ref),
                                  all(o for _, o, _ in ref), all(b == 0 for _, _, b in ref), comps)
        self.has_boundary = any(b > 0 for _, _, b in ref)
        g = self._grid(200)
        P = spec.fn(*g)
        self._jac_max = 1.05 * self._jacobian(*g).max()
        self.scale, self.offset = _normaliser(P.min(axis=0), P.max(axis=0))

    def _grid(self, m):
        rs = self.spec.ranges
        if self.spec.dim == 1:
            return (np.linspace(rs[0][0], rs[0][1], m * m),)
        u, v = np.meshgrid(np.linspace(*rs[0], m), np.linspace(*rs[1], m))
        return u.ravel(), v.ravel()

    def _jacobian(self, *uv):
        eps = 1e-5
        f = self.spec.fn
        if self.spec.dim == 1:
            (t,) = uv
            return np.linalg.norm(f(t + eps) - f(t - eps), axis=-1) / (2 * eps)
        u, v = uv
        du = (f(u + eps, v) - f(u - eps, v)) / (2 * eps)
        dv = (f(u, v + eps) - f(u, v - eps)) / (2 * eps)
        # area element sqrt(|du|^2 |dv|^2 - (du.dv)^2), valid in any R^d
        g = (du * du).sum(-1) * (dv * dv).sum(-1) - (du * dv).sum(-1) ** 2
        return np.sqrt(np.maximum(g, 0))

    def sample(self, n, rng):
        out = []
        got = 0
        rs = self.spec.ranges
        while got < n:
            m = int((n - got) * 1.6) + 16
            uv = tuple(rng.uniform(lo, hi, m) for lo, hi in rs)
            keep = rng.random(m) * self._jac_max < self._jacobian(*uv)
            P = self.spec.fn(*(c[keep] for c in uv))
            out.append(P)
            got += len(P)
        X = np.concatenate(out)[:n]
        return np.ascontiguousarray((X - self.offset) * self.scale), np.full(n, np.inf)


def make_shape(name: str) -> ShapeSource:
    return ShapeSource(SHAPES[name])
