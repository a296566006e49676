"""Hand-built networks inside a real SOAM, for one-signal tests of ``run_signals``.

The network is made through the estimator itself (``partial_fit`` of the two
first units, then the kernels' own ``add_unit`` and ``_add_edge``), so the
parameters reach the kernel through ``SOAM._packed_params`` exactly as in a
run; only the states, counters and thresholds are then set by hand.
"""

from __future__ import annotations

import numpy as np

from soam_core import SOAM, SOAMParams
from soam_core import _kernels as K


class Net:
    def __init__(self, positions, edges=(), states=None, firing=None, thr=None,
                 params: SOAMParams | None = None, ages=None):
        P = np.asarray(positions, dtype=np.float64)
        # kernel rules in isolation: the lab code's mobile stable winner (η_stable 0.01,
        # the default is 0), and no short-loop rule for the tiny open nets built here
        p = params or SOAMParams(inactivity_limit=0, eta_stable=0.01, hole_loop=0)
        self.m = SOAM(p, scale_to=None, random_state=0)
        self.m.partial_fit(P[:2])  # the two initial units; no signal is processed
        st = self.m._st
        for x in P[2:]:
            self.add_unit(x)
        self.n = len(P)
        for k, (i, j) in enumerate(edges):
            K._add_edge(st["nbr"], st["age"], st["deg"], i, j, st["lt"])
            if ages is not None:
                self.set_age(i, j, ages[k])
        if states is not None:
            self.set_states(states)
        if firing is not None:
            st["firing"][:self.n] = firing
        if thr is not None:
            st["thr"][:self.n] = thr
        # units built by hand have not been singular for long: their thresholds recover
        # at regular wins (recovery_wait); a test of the wait sets ``sw`` itself
        st["sw"][:self.n] = 10 ** 9

    def add_unit(self, x, edges_to=()) -> int:
        """A new unit at ``x`` through the kernels' own ``add_unit`` (state ACTIVE,
        threshold R), joined to the units ``edges_to``; returns its index."""
        st, p = self.m._st, self.m._p
        u = int(K.add_unit(np.asarray(x, dtype=np.float64), p.R, st["pos"], st["firing"],
                           st["thr"], st["state"], st["last_win"], st["alive"], st["counts"],
                           st["deg"], self.m._cell, st["head"], st["nxt"], st["prv"],
                           st["bucket"], st["free"], st["cnt"], self.m._grid_d))
        for j in edges_to:
            K._add_edge(st["nbr"], st["age"], st["deg"], u, j, st["lt"])
        return u

    @property
    def st(self):
        return self.m._st

    @property
    def params(self) -> SOAMParams:
        return self.m._p

    def set_states(self, states):
        st = self.st
        states = np.broadcast_to(np.asarray(states, dtype=np.int8), (self.n,))
        for u in range(self.n):
            st["counts"][st["state"][u]] -= 1
            st["state"][u] = states[u]
            st["counts"][states[u]] += 1

    def set_age(self, i, j, a):
        st = self.st
        st["age"][i, list(st["nbr"][i, :st["deg"][i]]).index(j)] = a
        st["age"][j, list(st["nbr"][j, :st["deg"][j]]).index(i)] = a

    def age(self, i, j):
        st = self.st
        return int(st["age"][i, list(st["nbr"][i, :st["deg"][i]]).index(j)])

    def signal(self, x, times=1, **kw):
        X = np.tile(np.asarray(x, dtype=np.float64), (times, 1))
        kw = {k: (np.full(times, v) if np.isscalar(v) else np.tile(v, (times, 1)))
              for k, v in kw.items()}
        self.m.partial_fit(X, **kw)
        return self

    # read-outs ----------------------------------------------------------------
    def state(self, u):
        return int(self.st["state"][u])

    def firing(self, u):
        return float(self.st["firing"][u])

    def thr(self, u):
        return float(self.st["thr"][u])

    def pos(self, u):
        return self.st["pos"][u].copy()

    def nbrs(self, u):
        st = self.st
        return sorted(int(j) for j in st["nbr"][u, :st["deg"][u]])

    def edges(self):
        return sorted((i, j) for i in range(self.n_slots()) if self.st["alive"][i]
                      for j in self.nbrs(i) if i < j)

    def n_slots(self):
        return int(self.st["cnt"][K.C_HIWATER])

    def alive(self, u):
        return bool(self.st["alive"][u])


def octahedron_positions(r=10.0, centre=(0.0, 0.0, 0.0)):
    """0 and 5 the poles, 1-4 the equator (every link is a 4-cycle)."""
    c = np.asarray(centre)
    P = [(0, 0, r), (r, 0, 0), (0, r, 0), (-r, 0, 0), (0, -r, 0), (0, 0, -r)]
    return np.asarray(P, dtype=np.float64) + c


def octahedron_edges():
    eq = [1, 2, 3, 4]
    return ([(eq[k], eq[(k + 1) % 4]) for k in range(4)] + [(0, v) for v in eq]
            + [(5, v) for v in eq])


def octahedron_faces():
    """The 8 triangles over :func:`octahedron_positions`, wound outwards."""
    eq = [1, 2, 3, 4]
    return np.array([(0, eq[k], eq[(k + 1) % 4]) for k in range(4)]
                    + [(5, eq[(k + 1) % 4], eq[k]) for k in range(4)])
