"""SOAM parameters: one frozen, validated value object, and the presets.

Every numeric threshold assumes the input has been rescaled so that the
major side of its bounding box is 256 ([P09] §V; spec §9).  Each field's
``metadata`` carries its bounds, the paper's symbol and a description; the
viewer builds its sliders from it and :meth:`SOAMParams.__post_init__`
validates against it, so an invalid value can never reach the kernels.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = ["SOAMParams", "PRESETS", "preset", "ParameterError", "AGING_EXEMPTIONS"]

AGING_EXEMPTIONS = ("regular", "stable", "none")
THRESHOLD_RECOVERY = ("regular", "disk")
ETA_STABLE_ON = ("stable", "disk")
QUAD_FLIP = ("delaunay", "off")
BRIDGE_GUARD = ("one", "both", "off")
SAMPLE_WEIGHTS = ("area", "uniform")
CLOUD_NORMALS = ("crust", "estimate", "none")


class ParameterError(ValueError):
    """A parameter value is out of its documented range or inconsistent."""


def _num(default, lo, hi, symbol, text, *, integer=False, open_lo=False, live=True):
    return field(
        default=default,
        metadata={
            "minimum": lo,
            "maximum": hi,
            "exclusive_minimum": open_lo,
            "symbol": symbol,
            "description": text,
            "integer": integer,
            "live": live,
        },
    )


def _choice(default, choices, text, live=True):
    return field(default=default, metadata={"choices": choices, "description": text, "live": live})


@dataclass(frozen=True, slots=True, kw_only=True)
class SOAMParams:
    """Parameters of a Self-Organizing Adaptive Map.

    Names follow the paper's symbols ([P09] §IV–V).  Change a value with
    :meth:`replace`, which validates again.  ``live`` fields may be changed
    while a network runs; the others (``dim``) need a new network.
    """

    dim: int = _num(2, 1, 2, "k", "Expected manifold dimension: 1 = curve, 2 = surface.",
                    integer=True, live=False)
    R: float = _num(25.0, 0.0, 1000.0, "R",
                    "Initial and maximum insertion threshold (scale 256).", open_lo=True)
    r_min: float = _num(0.5, 0.0, 1000.0, "r_min",
                        "Minimum insertion threshold (scale 256).", open_lo=True)
    r_min_spacing: float = _num(0.0, 0.0, 100.0, "c_s",
                                "If > 0 and the input is a finite sample, r_min is raised to "
                                "c_s times the median nearest-sample distance (0 = off).")
    r_min_local: float = _num(1.0, 0.0, 100.0, "c_loc",
                              "If > 0 and the input is a finite sample, a winner's threshold "
                              "never drops below c_loc times the local sample spacing at the "
                              "signal (radius of its 6 nearest samples) (0 = off).")
    sample_jitter: float = _num(1.0, 0.0, 10.0, "c_j",
                                "Point clouds without normals: each drawn sample is moved by a "
                                "random offset in its tangent plane, uniform in a disk of radius "
                                "c_j times its local spacing, so that a sparse sample still "
                                "witnesses every edge (0 = the samples themselves, the paper's "
                                "protocol; mesh vertices and clouds with normals have "
                                "vertex_jitter).")
    cloud_normals: str = _choice("crust", CLOUD_NORMALS,
                                 "Point clouds of a surface in R^3: estimate each point's normal "
                                 "(principal directions of its 8 nearest samples, signs made "
                                 "to agree by mirror along the neighbour graph), so that the "
                                 "normal-aware competition and the position-and-normal lift act "
                                 "on clouds as on meshes; crust = then refine them by the "
                                 "closed crust of the points' Delaunay tetrahedra (its normal "
                                 "where it is a disk of small triangles, its sign elsewhere); "
                                 "estimate = the fit alone; a PLY cloud whose vertices have nx, "
                                 "ny, nz keeps its own (none = clouds carry no normals, "
                                 "estimated or given).",
                                 live=False)
    cloud_caps: bool = _choice(True, (False, True),
                               "Point clouds of a closed surface whose normals are estimated: "
                               "a flat face the cloud left unsampled (a planar loop of samples "
                               "at the edge of the sampled region, met by the surface from one "
                               "side, with none inside: a CAD face or a flat sole whose vertices "
                               "are only on its edges) is filled with points at the loop's "
                               "spacing before the signals are drawn (not with --open, whose "
                               "loops may be the surface's own border).", live=False)
    sign_repair: bool = _choice(True, (False, True),
                                "Point clouds whose normals are estimated: turn round each "
                                "normal that points against 7 or more of its 8 nearest "
                                "samples' while those agree with one another, before the "
                                "signals are drawn. For noisy scans (noise of the order of "
                                "the points' spacing), whose outliers' signs the orientation "
                                "gets wrong (27 of 48 scans at noise of one spacing converge "
                                "with it, 11 without); on a clean cloud it also meets a few "
                                "points whose 8 nearest are a thin part's far face (over "
                                "960 runs of clouds with noise up to half a spacing it moved "
                                "5 verdicts, 3 for the better). Off in the paper and jsoam "
                                "presets.", live=False)
    vertex_jitter: float = _num(0.5, 0.0, 10.0, "c_vj",
                                "Finite samples that know their surface: a drawn mesh vertex "
                                "moves to a random point of its dual cell on the mesh's own "
                                "triangles (the third of each incident face nearest to it, "
                                "the area its weight counts), shrunk towards it by "
                                "min(1, 2 c_vj); a point of a cloud with (estimated) normals "
                                "to a random point of its osculating disk (the surface fitted "
                                "to its nearest samples and their normals) of radius c_vj "
                                "times its local spacing, with the normal there.  Either way "
                                "the point keeps its spacing (r_min_local), and a sparse "
                                "sample still witnesses every edge (0 = the samples "
                                "themselves, the paper's protocol).")
    sample_weights: str = _choice("area", SAMPLE_WEIGHTS,
                                  "Finite samples: draw each sample with probability "
                                  "proportional to the area it stands for (mesh vertices: a "
                                  "third of their one-ring area; point clouds: the square of "
                                  "their local spacing, for a curve the spacing), so that the "
                                  "signals follow the surface's area and not the density of "
                                  "its sampling; with the lift on (normal_lift > 0), the area "
                                  "of the lifted surface the units compete on, as fresh "
                                  "surface points do ('uniform': every sample alike, the "
                                  "paper's protocol).")
    noise: float = _num(0.0, 0.0, 256.0, "σ",
                        "Gaussian noise added to every signal, standard deviation in working "
                        "units of the 256 box, drawn from the run's own generator ([P09] §V.D; "
                        "0 = off, the signals as drawn).")
    lfs_factor: float = _num(0.0, 0.0, 100.0, "c_lfs",
                             "If > 0, a unit's insertion threshold is capped by c_lfs times the "
                             "local feature size at the signal (0 = off, one global R).")
    alpha_h: float = _num(1.3, 1.0, 100.0, "α_h",
                          "Firing-counter habituation rate; the counter's floor is 1 − 1/α_h.",
                          open_lo=True)
    T_f: float = _num(0.243, 0.0, 1.0, "T_f",
                      "Habituation threshold: a unit is habituated when f < T_f.", open_lo=True)
    tau_f: float = _num(3.33, 1.0, 1000.0, "τ_f", "Firing-counter time constant of the winner.",
                        open_lo=True)
    tau_fn: float = _num(14.33, 1.0, 1000.0, "τ_f,n",
                         "Firing-counter time constant of the winner's neighbours.", open_lo=True)
    tau_r_hab: float = _num(3.0, 1.0, 1000.0, "τ_r,hab",
                            "Time constant of the threshold decay (singular winners).",
                            open_lo=True)
    tau_r_dis: float = _num(9.0, 1.0, 1000.0, "τ_r,dis",
                            "Time constant of the threshold recovery (regular winners).",
                            open_lo=True)
    eta_b: float = _num(0.5, 0.0, 1.0, "η_b", "Winner learning rate (multiplied by f_b).")
    eta_n: float = _num(0.005, 0.0, 1.0, "η_n",
                        "Neighbour learning rate (multiplied by f_n).")
    eta_stable: float = _num(0.002, 0.0, 1.0, "η_stable",
                             "Winner learning rate when the winner is stable or, with "
                             "eta_stable_on = 'disk', DISK (× f_b).  The default keeps the "
                             "paper's ratio to η_b (0.0002 / 0.05): a settled landmark still "
                             "drifts slowly towards its signals, so a hole or an edge flip "
                             "among settled neighbours is not frozen in place (0 = settled "
                             "units never move).")
    eta_stable_on: str = _choice("disk", ETA_STABLE_ON,
                                 "Which winners move at η_stable (and leave their neighbours "
                                 "where they are): 'stable', the paper's stable units only; "
                                 "'disk', on surfaces also a winner whose own link is "
                                 "already a disk while a neighbour is not yet regular (DISK), "
                                 "so that an edge flip or a hole beside a settled "
                                 "neighbourhood does not move it and spread (the default: "
                                 "converged runs take about half the signals; curves keep "
                                 "the paper's rule).")
    T_age: int = _num(30, 1, 100000, "T_age", "Maximum connection age.", integer=True)
    aging_exemption: str = _choice("regular", AGING_EXEMPTIONS,
                                   "Which winners skip the aging of their connections.")
    threshold_recovery: str = _choice("regular", THRESHOLD_RECOVERY,
                                      "Which winners dishabituate r towards R: all regular "
                                      "states [P09], or only disk/patch [JS].")
    adapt_connected: bool = _choice(False, (False, True),
                                    "CONNECTED winners habituate their insertion threshold "
                                    "too, like singular ones (lab code option): holes refine.")
    adapt_half_disk: bool = _choice(False, (False, True),
                                    "HALF_DISK and BOUNDARY winners habituate their insertion "
                                    "threshold (lab code option; for closed surfaces only).")
    recovery_wait: int = _num(25, 0, 10**6, "T_rec",
                              "A winner's insertion threshold recovers towards R only once it "
                              "has gone more than this many wins in a row without being "
                              "singular, so a unit that turns singular now and then (a thin "
                              "part or a crease the network is too coarse for) keeps refining "
                              "until it stays regular; for a finite sample only while the "
                              "threshold is above c_h times the local sample spacing (0 = "
                              "recover at every regular win, the paper's rule and the "
                              "paper and jsoam presets'; 25 converges the heptoroid on "
                              "surface points).", integer=True)
    quad_flip: str = _choice("delaunay", QUAD_FLIP,
                             "A new edge whose ends already share exactly two neighbours, "
                             "joined to each other, is the second diagonal of a quad: with "
                             "both, none of the four units has a disk for a link.  "
                             "'delaunay' keeps the diagonal whose opposite angles sum to less "
                             "than π (the refused one is not added, or, if it was there, "
                             "dropped), as a Delaunay edge flip does; 'off' adds it and leaves "
                             "aging to settle the quad, the paper's rule (surfaces only).")
    bridge_guard: str = _choice("one", BRIDGE_GUARD,
                                "A new edge whose ends share at most one neighbour has at most "
                                "one triangle; with 'one', it is not added when either end's "
                                "link is already a disk (DISK or PATCH) and the other end is "
                                "no longer new (past HABITUATED): it can only break that disk, "
                                "and its witness lies where another part of the surface comes "
                                "within the network's spacing.  'both' refuses it only when both "
                                "ends' links are disks; 'off' adds it, the paper's rule "
                                "(surfaces only).")
    hole_wins: int = _num(0, 0, 10**6, "T_hole",
                          "A unit that stays on the rim of a hole (CONNECTED, or HALF_DISK / "
                          "BOUNDARY unless boundaries are stable) for more than this many "
                          "wins in a row habituates its insertion threshold like a singular "
                          "one, so the network refines where holes persist and only there "
                          "(0 = off, the paper: only singular units refine).", integer=True)
    hole_spacing: float = _num(4.0, 0.0, 100.0, "c_h",
                               "Finite samples: a hole's rim refines (see T_hole), and a unit "
                               "singular within its last T_rec wins waits to recover (see "
                               "T_rec), only while "
                               "its threshold is above c_h times the local sample spacing "
                               "(radius of the 6 nearest samples); below that the sample is "
                               "too sparse to witness a finer network (fresh samples: no "
                               "limit).")
    hole_loop: int = _num(6, 0, 1000, "L_h",
                          "Open inputs (boundaries stable): a loop of at most this many "
                          "boundary edges is a small hole in the network, not the input's "
                          "border: its units refine like singular ones and do not count as "
                          "stable, so the run does not stop on it (a border that short is "
                          "below the network's resolution, and refining resolves it into a "
                          "longer loop; 0 = off).", integer=True)
    normal_lift: float = _num(6.0, 0.0, 1000.0, "λ_n",
                              "Mesh inputs: if > 0, units compete in position-and-normal "
                              "space, a signal at x with unit normal n being the point "
                              "(x, λ_n n) of R^2d, so that two parts of the surface that face "
                              "different ways are far apart however close they lie (narrow "
                              "grooves, sharp concave creases). Scale 256. Fixed when a "
                              "network starts: it applies only if its first signals come with "
                              "normals, and on such a network a new value weighs the next "
                              "signals (0 = off).", live=False)
    lift_per_floor: float = _num(0.8, 0.0, 100.0, "c_λ",
                                 "Finite samples with the lift on (mesh vertices, clouds with "
                                 "normals): λ_n is raised to c_λ times the median resolution "
                                 "floor (r_min_local times the local spacing, at most R/2), so "
                                 "that a network held at the floor still goes round a tube "
                                 "however thin, whose lifted circumference is at least 2π λ_n "
                                 "(0.8: five units). Never lowered; 0 = λ_n as given.",
                                 live=False)
    lift_blend: float = _num(0.5, 0.0, 1.0, "γ_b",
                             "With the lift on: a signal inside a triangle (fresh surface "
                             "points, a vertex's dual cell) carries the blend N of its "
                             "corners' unit normals, shorter than 1 where they differ, and "
                             "is lifted to (x, λ_n |N|^γ_b N/|N|).  Any γ_b > 0 keeps the "
                             "lifted surface in one piece; at 0 (the blend made unit, as "
                             "before session 15) it tears where the corners' normals "
                             "nearly oppose (a thin part one triangle across): the unit "
                             "blend jumps from n to -n there.  1 lifts each triangle flat "
                             "(the surface the area weights measure); 0.5, the default, "
                             "keeps it nearer the unit sphere of normals.  Unit normals "
                             "(a vertex, a cloud's fitted disk) are lifted as they are.",
                             live=False)
    normal_scale: float = _num(3.0, 0.0, 100.0, "s_n",
                               "Inputs with normals: the normals that signals carry are the "
                               "given (or estimated) ones averaged with a Gaussian of this "
                               "scale (256 box) over the nearby samples on the same side "
                               "(n_i . n_j > 0), so that normals that turn back and forth "
                               "within a few samples (scan noise, a bumpy texture, a crease "
                               "one triangle wide) do not become roughness of the lifted "
                               "surface the units compete on (0 = the normals as given).")
    normal_spread: float = _num(0.0, 0.0, 1.0, "c_ns",
                                "Mesh vertices with the lift on: each signal's normal is "
                                "blended with a random neighbour vertex's by a uniform "
                                "fraction up to c_ns, so that at a sharp crease the lifted "
                                "surface between the two faces' normals has witnesses too "
                                "(0 = the vertex normal as it is).")
    normal_min_cos: float = _num(-0.5, -1.0, 1.0, "c_n",
                                 "Mesh inputs: a signal competes only among units whose normal "
                                 "(running mean of their signals' normals) makes an angle of "
                                 "cosine ≥ c_n with its own, so the two sides of a thin part "
                                 "do not connect (-1 = off, every unit competes).")
    face_completion: bool = _choice(False, (False, True),
                                    "Close a triangle whose third edge is missing when a "
                                    "signal witnesses it (lab code option).")
    boundary_stable: bool | str = _choice(
        "auto", ("auto", False, True),
        "Count BOUNDARY units as stable: an open surface's border is a legitimate end "
        "state. auto = yes for inputs known to have a boundary (a mesh with edges on one "
        "face only, an open built-in shape, a point cloud run with --open), no otherwise, "
        "so closed inputs run exactly as with false.")
    inactivity_limit: int = _num(50000, 0, 10**9, "T_inact",
                                 "Delete units that have not won for this many signals "
                                 "(0 = never).", integer=True)
    max_units: int = _num(100000, 4, 10**7, "N_max", "Maximum number of units.", integer=True)
    convergence_hold: int = _num(0, 0, 10**9, "H_conv",
                                 "Signals all units must stay stable before the run stops.",
                                 integer=True)

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            md = f.metadata
            if "choices" in md:
                switch = any(isinstance(c, bool) for c in md["choices"])
                if switch and not isinstance(v, str):  # true or false, not 1 or 0
                    if getattr(v, "dtype", None) is not None and v.dtype.kind == "b" \
                            and v.ndim == 0:  # numpy's
                        v = bool(v)
                        object.__setattr__(self, f.name, v)
                    if not isinstance(v, bool):
                        raise ParameterError(f"{f.name} = {v!r} is not a boolean "
                                             "(true or false)")
                if v not in md["choices"]:
                    raise ParameterError(
                        f"{f.name} = {v!r} is not one of {', '.join(map(repr, md['choices']))}")
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ParameterError(f"{f.name} = {v!r} is not a number")
            if md.get("integer") and int(v) != v:
                raise ParameterError(f"{f.name} = {v!r} must be an integer")
            if not math.isfinite(v):
                raise ParameterError(f"{f.name} = {v!r} is not finite")
            lo, hi = md["minimum"], md["maximum"]
            if v < lo or (md.get("exclusive_minimum") and v == lo) or v > hi:
                lo_b = "(" if md.get("exclusive_minimum") else "["
                raise ParameterError(f"{f.name} = {v!r} is outside {lo_b}{lo}, {hi}]")
            if md.get("integer"):
                object.__setattr__(self, f.name, int(v))
            else:
                object.__setattr__(self, f.name, float(v))
        if self.r_min >= self.R:
            raise ParameterError(f"r_min = {self.r_min} must be smaller than R = {self.R}")
        floor = 1.0 - 1.0 / self.alpha_h
        if self.T_f <= floor:
            raise ParameterError(
                f"T_f = {self.T_f} must be above the firing-counter floor 1 − 1/α_h = {floor:.6f}"
                " or no unit ever habituates")
        if self.alpha_h >= self.tau_f or self.alpha_h >= self.tau_fn:
            raise ParameterError("α_h must be smaller than τ_f and τ_f,n (stable Euler step)")

    # ------------------------------------------------------------------ helpers
    def replace(self, **changes: Any) -> "SOAMParams":
        """A copy with ``changes`` applied, validated again."""
        unknown = set(changes) - set(self.field_names())
        if unknown:
            raise ParameterError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        return dataclasses.replace(self, **changes)

    def boundary_stable_for(self, has_boundary: bool | None) -> bool:
        """``boundary_stable`` resolved for an input that has a boundary or not
        (None: unknown, taken as closed)."""
        if self.boundary_stable == "auto":
            return bool(has_boundary)
        return bool(self.boundary_stable)

    @property
    def alpha_r(self) -> float:
        """Threshold rate α_r = 1 / (R − r_min) ([P09]; spec A3)."""
        return 1.0 / (self.R - self.r_min)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    @classmethod
    def field_info(cls) -> dict[str, Mapping[str, Any]]:
        """Name → metadata (bounds, symbol, description) for every field."""
        return {f.name: dict(f.metadata, default=f.default) for f in dataclasses.fields(cls)}

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], base: "SOAMParams | None" = None) -> "SOAMParams":
        """Build from a mapping (e.g. JSON); unknown keys are an error."""
        base = base or cls()
        return base.replace(**dict(data))

    def to_json(self, path) -> None:
        from .export import atomic_write_text

        atomic_write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def from_json(cls, path) -> "SOAMParams":
        """Read a JSON object of parameters (or ``{"params": {...}}``, as in a run
        report; a ``"preset"`` key names the base).  Any problem is a
        :class:`ParameterError` whose message starts with the file's name."""
        try:
            with open(path, encoding="utf-8") as fh:
                data = json.load(fh)
        except json.JSONDecodeError as e:
            raise ParameterError(f"{path}: line {e.lineno}: not valid JSON ({e.msg})") from None
        except FileNotFoundError:
            raise ParameterError(f"{path}: no such file") from None
        except IsADirectoryError:
            raise ParameterError(f"{path}: is a folder, not a JSON file") from None
        except (OSError, UnicodeDecodeError) as e:
            why = getattr(e, "strerror", None) or str(e)
            raise ParameterError(f"{path}: cannot read the file ({why})") from None
        if not isinstance(data, dict):
            raise ParameterError(f"{path}: expected a JSON object of parameters")
        data = data.get("params", data)
        if not isinstance(data, dict):
            raise ParameterError(f"{path}: \"params\" must be a JSON object of parameters")
        try:
            name = data.pop("preset", None)
            return cls.from_dict(data, base=preset(name) if name else None)
        except (ParameterError, TypeError) as e:
            raise ParameterError(f"{path}: {e}") from None


#: The presets (spec §9.2).  "default" converges on the sample meshes.
PRESETS: dict[str, SOAMParams] = {
    "default": SOAMParams(),
    # [P09] §V.C exactly: one parameter set for all the paper's experiments.
    "paper": SOAMParams(R=25.0, r_min=0.5, eta_b=0.05, eta_n=0.0005, eta_stable=0.0002,
                        normal_min_cos=-1.0, sample_jitter=0.0, normal_lift=0.0,
                        sample_weights="uniform", r_min_local=0.0, normal_spread=0.0,
                        normal_scale=0.0,
                        hole_loop=0, cloud_normals="none", cloud_caps=False,
                        vertex_jitter=0.0, recovery_wait=0, eta_stable_on="stable",
                        lift_per_floor=0.0, quad_flip="off", bridge_guard="off",
                        sign_repair=False),
    # The lab's Java code defaults ([JS], spec §9.1), plus the inactivity reaper.
    "jsoam": SOAMParams(R=24.0, r_min=4.0, eta_b=0.5, eta_n=0.005, eta_stable=0.01,
                        face_completion=True, threshold_recovery="disk", normal_min_cos=-1.0,
                        sample_jitter=0.0, normal_lift=0.0, sample_weights="uniform",
                        r_min_local=0.0, normal_spread=0.0, hole_loop=0,
                        cloud_normals="none", cloud_caps=False, vertex_jitter=0.0,
                        normal_scale=0.0,
                        recovery_wait=0, eta_stable_on="stable", lift_per_floor=0.0,
                        quad_flip="off", bridge_guard="off", sign_repair=False),
}


def preset(name: str) -> SOAMParams:
    """The preset called ``name`` (see :data:`PRESETS`)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ParameterError(
            f"unknown preset {name!r}; choose one of {', '.join(PRESETS)}") from None
