"""Immutable snapshots of a SOAM network, safe to hand to another thread."""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from .params import SOAMParams
from .states import N_STATES, STATE_NAMES


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True)
class Snapshot:
    """A read-only copy of the network at one moment.

    Units are numbered ``0..n_units-1`` in this snapshot only (the network's
    internal slots are compacted away).

    Attributes
    ----------
    signals : int
        Signals fed so far.
    positions : (n, d) float64
        Landmarks, in the network's working coordinates (the 256 box).
    edges : (m, 2) int32
        Connections, ``i < j``.
    triangles : (t, 3) int32
        3-cliques of the connection graph (surfaces only; empty for curves).
    states : (n,) int8
        :class:`~soam_core.states.UnitState` of each unit.
    firing : (n,) float64
        Firing counters f.
    thresholds : (n,) float64
        Insertion thresholds r.
    last_win : (n,) int64
        Signal index of each unit's last win (its creation counts as one).
    counts : (8,) int64
        Units per state.
    converged : bool
        All units stable now.
    first_convergence : int
        Signal at which all units were first stable, or -1.
    params : SOAMParams
        Parameters in force.
    boundary_stable : bool
        BOUNDARY units count as stable in this run (``params.boundary_stable``
        with "auto" resolved for the input).
    scale, offset : float, (d,) float64
        ``original = positions / scale + offset``.
    """

    signals: int
    positions: np.ndarray
    edges: np.ndarray
    triangles: np.ndarray
    states: np.ndarray
    firing: np.ndarray
    thresholds: np.ndarray
    last_win: np.ndarray
    counts: np.ndarray
    converged: bool
    first_convergence: int
    params: SOAMParams
    scale: float
    offset: np.ndarray
    stats: Mapping[str, float]
    boundary_stable: bool = False

    @classmethod
    def build(cls, **kw) -> "Snapshot":
        for k in ("positions", "edges", "triangles", "states", "firing", "thresholds",
                  "last_win", "counts", "offset"):
            kw[k] = _ro(kw[k])
        kw["stats"] = MappingProxyType(dict(kw.get("stats", {})))
        return cls(**kw)

    @property
    def n_units(self) -> int:
        return int(self.positions.shape[0])

    @property
    def dim(self) -> int:
        """Expected manifold dimension k of the run."""
        return self.params.dim

    @property
    def stable_fraction(self) -> float:
        n = self.n_units
        if n == 0:
            return 0.0
        st = self.counts[6] + (self.counts[5] if self.boundary_stable else 0)
        return float(st) / n

    def counts_by_name(self) -> dict[str, int]:
        return {STATE_NAMES[i]: int(self.counts[i]) for i in range(N_STATES)}

    def original_positions(self) -> np.ndarray:
        """Landmarks mapped back to the input's own coordinates."""
        return self.positions / self.scale + self.offset

    def neighbours(self, i: int) -> np.ndarray:
        """Units connected to unit ``i``."""
        e = self.edges
        return np.sort(np.concatenate([e[e[:, 0] == i, 1], e[e[:, 1] == i, 0]]))
