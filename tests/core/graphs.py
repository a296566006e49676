"""Hand-made graphs in the kernels' adjacency layout, for predicate tests."""

import numpy as np

from soam_core import _kernels as K


class Graph:
    def __init__(self, n, edges, K_=16):
        self.n = n
        self.nbr = np.full((n, K_), -1, dtype=np.int64)
        self.age = np.zeros((n, K_), dtype=np.int64)
        self.deg = np.zeros(n, dtype=np.int64)
        self.lt = np.full(n, -1, dtype=np.int8)
        for i, j in edges:
            K._add_edge(self.nbr, self.age, self.deg, i, j, self.lt)
        self.mark = np.zeros(n, dtype=np.int64)
        self.loc = np.zeros(n, dtype=np.int64)
        self.cnt = np.zeros(K.N_CNT, dtype=np.int64)

    def link(self, i, dim=2):
        Kd = self.nbr.shape[1]
        return K.link_type(i, self.nbr, self.deg, dim, self.mark, self.loc, self.cnt,
                           np.zeros(Kd, np.int64), np.zeros(Kd, np.int64))

    def next_state(self, i, state, firing=None, dim=2, T_f=0.243):
        firing = np.full(self.n, 0.2) if firing is None else firing
        Kd = self.nbr.shape[1]
        return K.next_state(i, np.asarray(state, dtype=np.int8), firing, self.nbr, self.deg,
                            dim, T_f, self.mark, self.loc, self.cnt, np.zeros(Kd, np.int64),
                            np.zeros(Kd, np.int64), np.full(self.n, -1, np.int8))


def cone(link_edges, n_link):
    """Centre 0 joined to units 1..n_link, plus the given edges among them (1-based)."""
    edges = [(0, i) for i in range(1, n_link + 1)] + list(link_edges)
    return Graph(n_link + 1, edges)


def cycle(vs):
    return [(vs[k], vs[(k + 1) % len(vs)]) for k in range(len(vs))]


def path(vs):
    return [(vs[k], vs[k + 1]) for k in range(len(vs) - 1)]
