"""Compiled SOAM kernels (numba, ``nogil``): raw arrays in, raw arrays out.

Nothing here holds Python objects or reads globals: every parameter is an
argument (packed in ``fp``/``ip`` arrays whose layout is given by the index
constants below, which are compile-time literals).  The network lives in
plain arrays sized by a capacity ``C`` and a maximum degree ``K``; the
Python side (:mod:`soam_core.model`) grows them when a kernel returns
``STATUS_NEED_CAPACITY`` or ``STATUS_NEED_DEGREE``.

Nearest-unit search uses a uniform grid (cell side ``h``) hashed into a
power-of-two bucket table, each bucket a doubly linked list of units; a
search visits rings of cells around the signal's cell until no unvisited
unit can be closer than the second best.  The same kernels run with a
linear scan when ``ip[I_BRUTE]`` is set (the benchmark's baseline).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# --- unit states (mirror soam_core.states.UnitState) -------------------------
ACTIVE = 0
HABITUATED = 1
CONNECTED = 2
HALF_DISK = 3
DISK = 4
BOUNDARY = 5
PATCH = 6
SINGULAR = 7

# --- link types ----------------------------------------------------------------
LINK_NONE = 0
LINK_HALF_SPHERE = 1
LINK_SPHERE = 2
LINK_SINGULAR = 3
LINK_CUSP = 4  # a SPHERE link of exactly 3 units (tetrahedron), singular for k = 2

# --- float parameter layout ----------------------------------------------------
F_R = 0
F_RMIN = 1
F_ALPHA_H = 2
F_TF = 3
F_TAU_F = 4
F_TAU_FN = 5
F_TAU_RHAB = 6
F_TAU_RDIS = 7
F_ETA_B = 8
F_ETA_N = 9
F_ETA_STABLE = 10
F_ALPHA_R = 11
F_CELL = 12
F_LFS = 13
F_LOCAL = 14  # factor of the local sample spacing that bounds r from below
F_NCOS = 15  # min cosine between a signal's and a competing unit's normal (-1 = off)
F_HOLE_SPACING = 16  # holes refine only while r > this times the local sample spacing
N_FP = 17

# --- integer parameter layout --------------------------------------------------
I_DIM = 0
I_TAGE = 1
I_EXEMPT = 2  # 0 regular, 1 stable, 2 none
I_RECOVERY = 3  # 0 regular states, 1 disk/patch only
I_FACE = 4
I_BSTABLE = 5
I_INACT = 6
I_MAXUNITS = 7
I_HOLD = 8
I_BRUTE = 9
I_STOP = 10  # stop the batch when converged (and held)
I_ADAPT_CONN = 11  # CONNECTED winners habituate r too ([JS] ADAPT_CONNECTED)
I_ADAPT_HALF = 12  # HALF_DISK / BOUNDARY winners habituate r ([JS] ADAPT_HALF_DISK)
I_GRIDD = 13  # the grid hashes the first I_GRIDD coordinates (0 = all d)
I_HOLE_WINS = 14  # a unit on a hole's rim for more wins than this refines (0 = never)
I_RIM_N = 15  # units flagged in ``rim`` (on a short boundary loop: a hole, not a border)
I_REC_WAIT = 16  # a threshold recovers only after this many wins in a row not singular
I_STILL_DISK = 17  # 1: DISK winners move at eta_stable and leave their neighbours (0 on curves)
I_QUAD_FLIP = 18  # 1: a quad's two diagonals are settled by the Delaunay angle test (surfaces)
I_BRIDGE = 19  # a new edge with <= 1 triangle at a disk link: 0 added, 1 refused at two, 2 at one
N_IP = 20

# --- counters layout (int64 array "cnt") ---------------------------------------
C_NALIVE = 0
C_TICK = 1
C_NFREE = 2
C_HIWATER = 3
C_FIRSTCONV = 4
C_STABLESINCE = 5
C_STAMP = 6
C_INSERTIONS = 7
C_REMOVALS = 8
C_LASTREAP = 9
N_CNT = 10

STATUS_DONE = 0
STATUS_CONVERGED = 1
STATUS_NEED_CAPACITY = 2
STATUS_NEED_DEGREE = 3


# =============================================================================== grid
# A note on speed: every call of a compiled helper that takes arrays, inlined
# or not, costs an atomic reference-count increment and decrement per array
# argument (numba's NRT).  In the per-signal paths that add up to more than
# the arithmetic, so the hot loops below (bucket walks, grid moves, aging)
# are written out in place and the helpers they use take scalars only.
HASH_SEED = 1469598103934665603 & 0x7FFFFFFFFFFFFFFF
HASH_PRIME = 1099511628211


@njit(cache=True, nogil=True, inline="always")
def _hash_step(hv, c):
    # FNV-style: fold one cell coordinate into the running hash ``hv``
    return (hv ^ (c & 0xFFFFFFFF)) * np.int64(HASH_PRIME)


@njit(cache=True, nogil=True, inline="always")
def _hash_end(hv, mask):
    hv = hv ^ (hv >> 29)
    return hv & mask


@njit(cache=True, nogil=True, inline="always")
def _bucket_of(P, u, h, mask, g):
    # bucket of the point P[u] (its first g coordinates)
    hv = np.int64(HASH_SEED)
    for i in range(g):
        hv = _hash_step(hv, np.int64(np.floor(P[u, i] / h)))
    return _hash_end(hv, mask)


@njit(cache=True, nogil=True, inline="always")
def _grid_link(u, bk, head, nxt, prv, bucket):
    bucket[u] = bk
    first = head[bk]
    nxt[u] = first
    prv[u] = -1
    if first >= 0:
        prv[first] = u
    head[bk] = u


@njit(cache=True, nogil=True, inline="always")
def _grid_unlink(u, head, nxt, prv, bucket):
    bk = bucket[u]
    a = prv[u]
    b = nxt[u]
    if a >= 0:
        nxt[a] = b
    else:
        head[bk] = b
    if b >= 0:
        prv[b] = a
    bucket[u] = -1
    nxt[u] = -1
    prv[u] = -1


@njit(cache=True, nogil=True)
def grid_rebuild(pos, alive, hiwater, h, head, nxt, prv, bucket, g):
    """Re-insert every live unit into an empty grid of cell side ``h`` (keyed by
    the first ``g`` coordinates)."""
    head[:] = -1
    nxt[:] = -1
    prv[:] = -1
    bucket[:] = -1
    mask = head.shape[0] - 1
    for u in range(hiwater):
        if alive[u]:
            bk = _bucket_of(pos, u, h, mask, g)
            _grid_link(u, bk, head, nxt, prv, bucket)


@njit(cache=True, nogil=True, inline="always")
def _insert3(u, sd, i0, i1, i2, d0, d1, d2):
    """Insert unit ``u`` at squared distance ``sd`` into the ascending best
    three (a tie goes after the units already held)."""
    if sd < d0:
        return u, i0, i1, sd, d0, d1
    if sd < d1:
        return i0, u, i1, d0, sd, d1
    return i0, i1, u, d0, d1, sd


@njit(cache=True, nogil=True, inline="always")
def _nearest_brute(X, kx, pos, alive, hiwater, k, NX, unrm, use_nrm):
    i0 = -1
    i1 = -1
    i2 = -1
    d0 = np.inf
    d1 = np.inf
    d2 = np.inf
    d = X.shape[1]
    na = 0.0  # |normal of the signal|^2; a unit competes when the angle is small enough
    for i in range(d):
        na += NX[kx, i] * NX[kx, i]
    for u in range(hiwater):  # written out: see the note on speed
        if alive[u]:
            sd = 0.0
            for i in range(d):
                t = X[kx, i] - pos[u, i]
                sd += t * t
            if sd < (d2 if k == 3 else d1):
                ok = True
                if use_nrm > -1.0:
                    sn = 0.0
                    nb = 0.0
                    for i in range(d):
                        sn += NX[kx, i] * unrm[u, i]
                        nb += unrm[u, i] * unrm[u, i]
                    if na != 0.0 and nb != 0.0:
                        ok = sn >= use_nrm * np.sqrt(na * nb)
                if ok:
                    i0, i1, i2, d0, d1, d2 = _insert3(u, sd, i0, i1, i2, d0, d1, d2)
    return i0, i1, (i2 if k == 3 else -1), d0


@njit(cache=True, nogil=True, inline="always")
def nearest_k(X, kx, pos, alive, hiwater, nalive, h, head, nxt, brute, k, cq, NX, unrm, use_nrm):
    """The ``k`` (2 or 3) nearest live units of the signal ``x = X[kx]``:
    ``(i0, i1, i2, d0)``, nearest first (-1 where there are fewer units; i2
    is -1 when k == 2), d0 the squared distance to the nearest.  ``cq`` is a
    (3, g) int64 scratch array: the grid hashes the first g coordinates (all
    d, or the position part of a position-and-normal signal); distances use
    all d.

    With ``use_nrm`` > -1, only units whose normal ``unrm[u]`` makes an angle
    of cosine at least ``use_nrm`` with the signal's normal ``NX[kx]`` compete.

    Stage 0 visits the 2^g cells around the cell corner nearest to x: they
    reach at least h/2 beyond x on every side, which usually holds the k
    nearest.  Stage r >= 1 visits the ring |offset|_inf == r around x's own
    cell, skipping the cells of stage 0 and every cell whose box is farther
    from x than the current k-th best, until nothing unvisited can be closer.
    """
    d = X.shape[1]
    g = cq.shape[1]
    if brute != 0 or nalive <= 16:
        return _nearest_brute(X, kx, pos, alive, hiwater, k, NX, unrm, use_nrm)
    cell = cq[0]
    qcell = cq[1]
    off = cq[2]
    na = 0.0  # as in _nearest_brute
    for i in range(d):
        na += NX[kx, i] * NX[kx, i]
    i0 = -1
    i1 = -1
    i2 = -1
    d0 = np.inf
    d1 = np.inf
    d2 = np.inf
    mask = head.shape[0] - 1
    for i in range(g):
        q = X[kx, i] / h
        c = np.int64(np.floor(q))
        qcell[i] = c  # x's own cell
        cell[i] = c - 1 if q - c < 0.5 else c  # stage 0's block, lowest corner
    r = 0
    while True:
        lo_o = 0 if r == 0 else -r  # offsets of this stage, per coordinate
        hi_o = 1 if r == 0 else r
        if r > 0:
            n_cells = 1
            for i in range(g):
                n_cells *= 2 * r + 1
            if n_cells > 4 * nalive + 64:
                return _nearest_brute(X, kx, pos, alive, hiwater, k, NX, unrm, use_nrm)
        for i in range(g):
            off[i] = lo_o
        while True:
            dk = d2 if k == 3 else d1
            hv = np.int64(HASH_SEED)
            on_ring = r == 0
            in_block = r > 0
            gap = 0.0
            for i in range(g):
                if r == 0:
                    c = cell[i] + off[i]
                else:
                    o = off[i]
                    if o == r or o == -r:
                        on_ring = True
                    c = qcell[i] + o
                    if c < cell[i] or c > cell[i] + 1:
                        in_block = False
                    lo = c * h
                    xi = X[kx, i]
                    if xi < lo:
                        gap += (lo - xi) * (lo - xi)
                    elif xi > lo + h:
                        gap += (xi - lo - h) * (xi - lo - h)
                hv = _hash_step(hv, c)
            if on_ring and not in_block and gap < dk:
                u = head[_hash_end(hv, mask)]
                while u >= 0:  # the bucket's list; the best k stay in registers
                    sd = 0.0
                    for i in range(d):
                        t = X[kx, i] - pos[u, i]
                        sd += t * t
                    dk = d2 if k == 3 else d1
                    if sd < dk and u != i0 and u != i1 and u != i2:
                        ok = True
                        if use_nrm > -1.0:
                            sn = 0.0
                            nb = 0.0
                            for i in range(d):
                                sn += NX[kx, i] * unrm[u, i]
                                nb += unrm[u, i] * unrm[u, i]
                            if na != 0.0 and nb != 0.0:
                                ok = sn >= use_nrm * np.sqrt(na * nb)
                        if ok:
                            i0, i1, i2, d0, d1, d2 = _insert3(u, sd, i0, i1, i2, d0, d1, d2)
                    u = nxt[u]
            i = 0
            while i < g:  # odometer over [lo_o, hi_o]^g
                off[i] += 1
                if off[i] <= hi_o:
                    break
                off[i] = lo_o
                i += 1
            if i == g:
                break
        # every unit outside the cells visited so far is at least lim away
        lim = np.inf
        for i in range(g):
            lo = (cell[i] if r == 0 else qcell[i] - r) * h
            w = (2 if r == 0 else 2 * r + 1) * h
            xi = X[kx, i]
            if xi - lo < lim:
                lim = xi - lo
            if lo + w - xi < lim:
                lim = lo + w - xi
        dk = d2 if k == 3 else d1
        if dk <= lim * lim:
            return i0, i1, (i2 if k == 3 else -1), d0
        r += 1


# =============================================================================== edges
@njit(cache=True, nogil=True, inline="always")
def _slot(nbr, deg, i, j):
    for a in range(deg[i]):
        if nbr[i, a] == j:
            return a
    return -1


@njit(cache=True, nogil=True, inline="always")
def _touch(lt, nbr, deg, i):
    # an edge at i changes the link of i and of every neighbour of i
    lt[i] = -1
    for a in range(deg[i]):
        lt[nbr[i, a]] = -1


@njit(cache=True, nogil=True, inline="always")
def _add_edge(nbr, age, deg, i, j, lt):
    _touch(lt, nbr, deg, i)
    _touch(lt, nbr, deg, j)
    a = deg[i]
    nbr[i, a] = j
    age[i, a] = 0
    deg[i] = a + 1
    b = deg[j]
    nbr[j, b] = i
    age[j, b] = 0
    deg[j] = b + 1


@njit(cache=True, nogil=True, inline="always")
def _drop_slot(nbr, age, deg, i, a, lt):
    _touch(lt, nbr, deg, i)
    last = deg[i] - 1
    nbr[i, a] = nbr[i, last]
    age[i, a] = age[i, last]
    nbr[i, last] = -1
    age[i, last] = 0
    deg[i] = last


@njit(cache=True, nogil=True, inline="always")
def _remove_edge(nbr, age, deg, i, j, lt):
    a = _slot(nbr, deg, i, j)
    if a >= 0:
        _drop_slot(nbr, age, deg, i, a, lt)
    b = _slot(nbr, deg, j, i)
    if b >= 0:
        _drop_slot(nbr, age, deg, j, b, lt)


# =============================================================================== links
@njit(cache=True, nogil=True, inline="always")
def link_type(i, nbr, deg, dim, mark, loc, cnt, degl, parent):
    """Type of the link of unit ``i`` (LINK_* constant), from the graph only.

    For k = 2 the link is the graph induced on the neighbours; its type is
    the canonical rule of spec §5.3, with the tetrahedron rule folded in as
    ``LINK_CUSP``.  For k = 1 it depends on the degree alone (spec §5.2).
    """
    n = deg[i]
    if dim == 1:
        if n == 2:
            return LINK_SPHERE
        if n == 1:
            return LINK_HALF_SPHERE
        if n >= 3:
            return LINK_SINGULAR
        return LINK_NONE
    if n == 0:
        return LINK_NONE
    cnt[C_STAMP] += 1
    stamp = cnt[C_STAMP]
    for a in range(n):
        u = nbr[i, a]
        mark[u] = stamp
        loc[u] = a
        degl[a] = 0
        parent[a] = a
    for a in range(n):
        u = nbr[i, a]
        for c in range(deg[u]):
            w = nbr[u, c]
            if mark[w] == stamp:
                degl[a] += 1
                if degl[a] >= 3:
                    return LINK_SINGULAR
                b = loc[w]
                if a < b:
                    # union
                    ra = a
                    while parent[ra] != ra:
                        ra = parent[ra]
                    rb = b
                    while parent[rb] != rb:
                        rb = parent[rb]
                    if ra != rb:
                        parent[rb] = ra
    # components: count, and whether each is a cycle (all its vertices deg 2)
    ncomp = 0
    has_cycle = False
    for a in range(n):
        ra = a
        while parent[ra] != ra:
            ra = parent[ra]
        parent[a] = ra
    for a in range(n):
        if parent[a] == a:
            ncomp += 1
            cyc = True
            for b in range(n):
                if parent[b] == a and degl[b] != 2:
                    cyc = False
                    break
            if cyc and degl[a] == 2:
                has_cycle = True
    if has_cycle:
        if ncomp == 1:
            if n == 3:
                return LINK_CUSP
            return LINK_SPHERE
        return LINK_SINGULAR
    if ncomp == 1 and n >= 2:
        return LINK_HALF_SPHERE
    return LINK_NONE


@njit(cache=True, nogil=True, inline="always")
def _is_regular(s):
    return s == DISK or s == HALF_DISK or s == PATCH or s == BOUNDARY


@njit(cache=True, nogil=True, inline="always")
def _is_stable(s, bstable):
    return s == PATCH or (bstable != 0 and s == BOUNDARY)


@njit(cache=True, nogil=True, inline="always")
def _transition(s, habituated, nbr_hab, nbr_reg, t):
    """One transition of a winner in state ``s`` (spec §5.4), from scalars:
    whether its firing counter is below T_f, whether all its neighbours are
    past ACTIVE (``nbr_hab``) and all regular (``nbr_reg``), and its link
    type ``t`` (only read from CONNECTED on, when ``nbr_hab``)."""
    if s == ACTIVE:
        if habituated:
            return HABITUATED
        return ACTIVE
    if s == HABITUATED:
        if nbr_hab:
            return CONNECTED
        return HABITUATED
    if not nbr_hab:
        return HABITUATED
    if t == LINK_SPHERE:
        base = DISK
    elif t == LINK_HALF_SPHERE:
        base = HALF_DISK
    elif t == LINK_NONE:
        base = CONNECTED
    else:
        base = SINGULAR
    if s == CONNECTED:
        return base
    if s == SINGULAR:
        if base != SINGULAR:
            return CONNECTED
        return SINGULAR
    if s == DISK or s == PATCH:
        if base != DISK:
            return CONNECTED
        if s == DISK and nbr_reg:
            return PATCH
        if s == PATCH and not nbr_reg:
            return DISK
        return s
    # HALF_DISK or BOUNDARY
    if base != HALF_DISK:
        return CONNECTED
    if s == HALF_DISK and nbr_reg:
        return BOUNDARY
    if s == BOUNDARY and not nbr_reg:
        return HALF_DISK
    return s


@njit(cache=True, nogil=True)
def next_state(b, state, firing, nbr, deg, dim, T_f, mark, loc, cnt, degl, parent, lt):
    """The state unit ``b`` moves to when it wins (one transition, spec §5.4):
    step 7 of ``run_signals``, which runs the same statements in place.

    ``lt`` caches each unit's link type (-1: not known); the edge primitives
    reset it for every unit whose link an edge change can alter.
    """
    s = state[b]
    nbr_hab = True
    nbr_reg = True
    t = LINK_NONE
    if s != ACTIVE:
        for a in range(deg[b]):
            w = state[nbr[b, a]]
            if w == ACTIVE:
                nbr_hab = False
            if not _is_regular(w):
                nbr_reg = False
        if s != HABITUATED and nbr_hab:
            t = lt[b]
            if t < 0:
                t = link_type(b, nbr, deg, dim, mark, loc, cnt, degl, parent)
                lt[b] = t
    return _transition(s, firing[b] < T_f, nbr_hab, nbr_reg, t)


# =============================================================================== units
@njit(cache=True, nogil=True, inline="always")
def _delete_unit(u, alive, state, counts, deg, head, nxt, prv, bucket, free, cnt):
    alive[u] = False
    counts[state[u]] -= 1
    deg[u] = 0
    _grid_unlink(u, head, nxt, prv, bucket)
    free[cnt[C_NFREE]] = u
    cnt[C_NFREE] += 1
    cnt[C_NALIVE] -= 1
    cnt[C_REMOVALS] += 1


@njit(cache=True, nogil=True, inline="always")
def _new_unit(p, R, pos, firing, thr, state, last_win, alive, counts, deg, h, head, nxt, prv,
              bucket, free, cnt, g):
    if cnt[C_NFREE] > 0:
        cnt[C_NFREE] -= 1
        v = free[cnt[C_NFREE]]
    else:
        v = cnt[C_HIWATER]
        cnt[C_HIWATER] += 1
    for i in range(p.shape[0]):
        pos[v, i] = p[i]
    firing[v] = 1.0
    thr[v] = R
    state[v] = ACTIVE
    counts[ACTIVE] += 1
    last_win[v] = cnt[C_TICK]
    alive[v] = True
    deg[v] = 0
    mask = head.shape[0] - 1
    bk = _bucket_of(pos, v, h, mask, g)
    _grid_link(v, bk, head, nxt, prv, bucket)
    cnt[C_NALIVE] += 1
    cnt[C_INSERTIONS] += 1
    return v


@njit(cache=True, nogil=True)
def add_unit(p, R, pos, firing, thr, state, last_win, alive, counts, deg, h, head, nxt, prv,
             bucket, free, cnt, g):
    """Create an unconnected ACTIVE unit at ``p`` (used for initialisation)."""
    return _new_unit(p, R, pos, firing, thr, state, last_win, alive, counts, deg, h, head, nxt,
                     prv, bucket, free, cnt, g)


@njit(cache=True, nogil=True)
def _reap(tick, limit, pos, alive, state, counts, last_win, nbr, age, deg, head, nxt, prv,
          bucket, free, cnt, lt):
    hi = cnt[C_HIWATER]
    for u in range(hi):
        if alive[u] and tick - last_win[u] > limit and cnt[C_NALIVE] > 2:
            while deg[u] > 0:
                j = nbr[u, deg[u] - 1]
                _remove_edge(nbr, age, deg, u, j, lt)
                if deg[j] == 0 and cnt[C_NALIVE] > 2:
                    _delete_unit(j, alive, state, counts, deg, head, nxt, prv, bucket, free, cnt)
            _delete_unit(u, alive, state, counts, deg, head, nxt, prv, bucket, free, cnt)


@njit(cache=True, nogil=True, inline="always")
def _faces_less_than_pi(pos, b, s, p, q, d):
    """Whether the angles b-p-s and b-q-s sum to less than pi: then b-s, not p-q, is
    the Delaunay diagonal of the quad b, p, s, q (the two sum to 2 pi in a plane)."""
    ang = 0.0
    for w in (p, q):
        e1 = 0.0
        e2 = 0.0
        e12 = 0.0
        for i in range(d):
            u1 = pos[b, i] - pos[w, i]
            u2 = pos[s, i] - pos[w, i]
            e1 += u1 * u1
            e2 += u2 * u2
            e12 += u1 * u2
        c = e12 / np.sqrt(e1 * e2 + 1e-300)
        ang += np.arccos(min(1.0, max(-1.0, c)))
    return ang < np.pi


# =============================================================================== step
@njit(cache=True, nogil=True)
def run_signals(X, L, S, NX, start, stop, fp, ip, pos, firing, thr, state, last_win, alive, counts,
                nbr, age, deg, head, nxt, prv, bucket, free, mark, loc, cnt, unrm, lt, hw, rim, sw):
    """Feed signals ``X[start:stop]`` to the network, one SOAM iteration each.

    Parameters
    ----------
    X : (B, d) float64
        Signals, already rescaled to the 256 box.
    L : (B,) float64
        Local feature size at each signal (used when ``fp[F_LFS] > 0``).
    S : (B,) float64
        Local sample spacing at each signal (used when ``fp[F_LOCAL] > 0``).
    NX : (B, d) float64
        Surface normal at each signal (used when ``fp[F_NCOS] > -1``; rows of
        zeros compete with every unit).
    unrm : (C, d) float64
        Each unit's normal: a running mean of the normals of its signals.
    lt : (C,) int8
        Cached link type of each unit, -1 where unknown (see ``next_state``).
    hw : (C,) int64
        Each unit's run of consecutive wins on a hole's rim (CONNECTED, and
        HALF_DISK / BOUNDARY unless boundaries are stable).
    rim : (C,) int8
        1 for the units on a short loop of boundary edges (set between batches
        by the caller, when boundaries are stable): a small hole, not the
        input's border. They refine and are not stable.
    sw : (C,) int64
        Each unit's run of consecutive wins in which it was not singular: its
        threshold recovers only once the run exceeds ``ip[I_REC_WAIT]``.

    Returns
    -------
    (next_index, status) : the index of the first signal not processed and
    a STATUS_* code saying why the batch stopped.
    """
    d = X.shape[1]
    C = pos.shape[0]
    K = nbr.shape[1]
    R = fp[F_R]
    rmin = fp[F_RMIN]
    alpha_h = fp[F_ALPHA_H]
    T_f = fp[F_TF]
    tau_f = fp[F_TAU_F]
    tau_fn = fp[F_TAU_FN]
    tau_hab = fp[F_TAU_RHAB]
    tau_dis = fp[F_TAU_RDIS]
    eta_b = fp[F_ETA_B]
    eta_n = fp[F_ETA_N]
    eta_s = fp[F_ETA_STABLE]
    alpha_r = fp[F_ALPHA_R]
    h = fp[F_CELL]
    lfs_f = fp[F_LFS]
    local_f = fp[F_LOCAL]
    dim = ip[I_DIM]
    T_age = ip[I_TAGE]
    exempt = ip[I_EXEMPT]
    recovery = ip[I_RECOVERY]
    face = ip[I_FACE]
    bstable = ip[I_BSTABLE]
    inact = ip[I_INACT]
    maxunits = ip[I_MAXUNITS]
    hold = ip[I_HOLD]
    brute = ip[I_BRUTE]
    stop_conv = ip[I_STOP]
    adapt_conn = ip[I_ADAPT_CONN]
    adapt_half = ip[I_ADAPT_HALF]
    hole_wins = ip[I_HOLE_WINS]
    rec_wait = ip[I_REC_WAIT]
    still_disk = ip[I_STILL_DISK]
    qflip = ip[I_QUAD_FLIP]  # both 0 on curves (packed so by the model)
    bridge = ip[I_BRIDGE]
    hole_sp = fp[F_HOLE_SPACING]
    rim_n = ip[I_RIM_N] if bstable != 0 else 0
    use_nrm = fp[F_NCOS]

    kq = 3 if (face != 0 and dim == 2) else 2
    gd = ip[I_GRIDD] if 0 < ip[I_GRIDD] < d else d
    cq = np.zeros((3, gd), dtype=np.int64)
    degl = np.zeros(K, dtype=np.int64)
    parent = np.zeros(K, dtype=np.int64)
    mid = np.empty(d)
    mask = head.shape[0] - 1
    reap_every = inact // 10 if inact >= 10 else 1

    for k in range(start, stop):
        # room for this tick: one new unit and two new edges per winner at most
        if cnt[C_NFREE] == 0 and cnt[C_HIWATER] >= C:
            return k, STATUS_NEED_CAPACITY
        cos = use_nrm
        for attempt in range(2):  # one call site: each inlined copy costs NRT traffic
            b, s, t, dist2 = nearest_k(X, k, pos, alive, cnt[C_HIWATER], cnt[C_NALIVE], h, head,
                                       nxt, brute, kq, cq, NX, unrm, cos)
            if (t if kq == 3 else s) >= 0:
                break
            cos = -1.0  # too few units on this side yet: everyone competes
        if deg[b] >= K - 2 or deg[s] >= K - 2 or (t >= 0 and deg[t] >= K - 2):
            return k, STATUS_NEED_DEGREE
        cnt[C_TICK] += 1
        tick = cnt[C_TICK]
        sb_old = state[b]

        # 3. competitive Hebbian edge
        a = deg[b] - 1
        while a >= 0 and nbr[b, a] != s:
            a -= 1
        exists = a >= 0
        if exists:
            age[b, a] = 0
            c = 0
            while nbr[s, c] != b:
                c += 1
            age[s, c] = 0
        add_bs = not exists
        if (not exists and (qflip != 0 or bridge != 0)) or (qflip != 0 and sb_old != PATCH):
            # the neighbours b and s share: p0, q0 (the first two) and how many (a new
            # edge: both rules; an edge already there, at a winner not stable: the flip)
            p0 = -1
            q0 = -1
            nc = 0
            for a in range(deg[b]):
                j = nbr[b, a]
                if j != s and _slot(nbr, deg, s, j) >= 0:
                    if nc == 0:
                        p0 = j
                    elif nc == 1:
                        q0 = j
                    nc += 1
            if bridge != 0 and nc <= 1 and not exists:
                # 3b (beyond the spec). A bridge: an edge with at most one triangle, at a
                # unit whose link is already a disk, can only break that disk (1: refused
                # when both ends' links are disks; 2: when one is and the other end is not
                # new)
                db = state[b] == DISK or state[b] == PATCH
                ds = state[s] == DISK or state[s] == PATCH
                if (db and ds) or (bridge == 2 and ((db and state[s] > HABITUATED)
                                                    or (ds and state[b] > HABITUATED))):
                    add_bs = False
            if qflip != 0 and nc == 2 and _slot(nbr, deg, p0, q0) >= 0:
                # 3c (beyond the spec). A quad flip: b-s and p0-q0 are the two diagonals
                # of one quad (a K4: no disk for any of the four).  Keep the Delaunay one:
                # b-s when the angles it faces at p0 and q0 sum to less than pi.  A unit is
                # not left with 3 neighbours (a tetrahedron's corner: singular, spec §5).
                if _faces_less_than_pi(pos, b, s, p0, q0, d):
                    if deg[p0] >= 5 and deg[q0] >= 5:
                        _remove_edge(nbr, age, deg, p0, q0, lt)
                    else:
                        add_bs = False
                elif not exists:
                    add_bs = False
                elif deg[b] >= 5 and deg[s] >= 5:
                    _remove_edge(nbr, age, deg, b, s, lt)
        if add_bs:
            _add_edge(nbr, age, deg, b, s, lt)
        if t >= 0:
            # 3.1 face completion on witness (lab-code option, spec §3.1)
            sb = state[b]
            ss = state[s]
            st = state[t]
            ok = ((sb == CONNECTED or sb == HALF_DISK or sb == BOUNDARY)
                  and (ss == CONNECTED or ss == HALF_DISK or ss == BOUNDARY)
                  and (st == CONNECTED or st == HALF_DISK or st == BOUNDARY))
            if ok:
                bt = _slot(nbr, deg, b, t) >= 0
                stt = _slot(nbr, deg, s, t) >= 0
                if (not bt) and stt:
                    _add_edge(nbr, age, deg, b, t, lt)
                elif bt and not stt:
                    _add_edge(nbr, age, deg, s, t, lt)

        # 4. aging, unless the winner is exempt
        if exempt == 0:
            skip = _is_regular(sb_old)
        elif exempt == 1:
            skip = _is_stable(sb_old, bstable)
        else:
            skip = False
        if not skip:
            a = deg[b] - 1
            while a >= 0:
                j = nbr[b, a]
                age[b, a] += 1
                c = 0
                while nbr[j, c] != b:  # b's slot in j's list (edges are symmetric)
                    c += 1
                age[j, c] = age[b, a]
                if age[b, a] > T_age:
                    _drop_slot(nbr, age, deg, b, a, lt)
                    _drop_slot(nbr, age, deg, j, c, lt)
                    if deg[j] == 0 and cnt[C_NALIVE] > 2:
                        _delete_unit(j, alive, state, counts, deg, head, nxt, prv, bucket,
                                     free, cnt)
                a -= 1

        # 5. insertion (habituation read before this tick's firing update)
        dist = np.sqrt(dist2)
        rb = thr[b]
        if firing[b] < T_f and dist > rb and cnt[C_NALIVE] < maxunits:
            for i in range(d):
                mid[i] = 0.5 * (pos[b, i] + X[k, i])
            v = _new_unit(mid, R, pos, firing, thr, state, last_win, alive, counts, deg, h,
                          head, nxt, prv, bucket, free, cnt, gd)
            lt[v] = -1
            hw[v] = 0
            sw[v] = 0
            rim[v] = 0
            for i in range(d):
                unrm[v, i] = NX[k, i]
            if alive[s] and _slot(nbr, deg, b, s) >= 0:
                _remove_edge(nbr, age, deg, b, s, lt)
            _add_edge(nbr, age, deg, b, v, lt)
            if alive[s]:
                _add_edge(nbr, age, deg, v, s, lt)

        # 6. firing counters
        firing[b] += (alpha_h * (1.0 - firing[b]) - 1.0) / tau_f
        for a in range(deg[b]):
            j = nbr[b, a]
            firing[j] += (alpha_h * (1.0 - firing[j]) - 1.0) / tau_fn

        # 7. state of the winner (one transition)
        # (next_state's statements, in place: see the note on speed)
        s0 = state[b]
        nbr_hab = True
        nbr_reg = True
        lk = LINK_NONE
        if s0 != ACTIVE:
            for a in range(deg[b]):
                w = state[nbr[b, a]]
                if w == ACTIVE:
                    nbr_hab = False
                if not _is_regular(w):
                    nbr_reg = False
            if s0 != HABITUATED and nbr_hab:
                lk = lt[b]
                if lk < 0:
                    lk = link_type(b, nbr, deg, dim, mark, loc, cnt, degl, parent)
                    lt[b] = lk
        ns = _transition(s0, firing[b] < T_f, nbr_hab, nbr_reg, lk)
        if ns != state[b]:
            counts[state[b]] -= 1
            counts[ns] += 1
            state[b] = ns

        # 8. insertion threshold.  A unit that stays on the rim of a hole for
        # more than hole_wins wins in a row refines like a singular one, as
        # long as its threshold is above hole_sp times the local spacing of a
        # finite sample (S = 0 for fresh samples): there the hole means the
        # network is too coarse for the surface; below it, that the sample is
        # too sparse to witness a finer network, and refining would only
        # make more holes.
        if ns == CONNECTED or (bstable == 0 and (ns == HALF_DISK or ns == BOUNDARY)):
            hw[b] += 1
        else:
            hw[b] = 0
        # A unit that was singular in its last rec_wait wins does not recover
        # its threshold yet: one singular now and then (a thin part, a crease
        # the network is too coarse for) then ratchets the threshold down
        # until the region is fine enough to stay regular, where recovering
        # at every regular win would hold it at a balance too coarse for the
        # feature (0 = recover at every regular win, the paper's rule).  As
        # for holes, only while the threshold is above hole_sp times the local
        # spacing of a finite sample: below it the sample cannot witness a
        # finer network, and waiting would only refine it into more trouble.
        if ns == SINGULAR:
            sw[b] = 0
        elif sw[b] <= rec_wait:
            sw[b] += 1
        on_rim = rim_n > 0 and rim[b] != 0 and (ns == HALF_DISK or ns == BOUNDARY)
        if (ns == SINGULAR or on_rim or (adapt_conn != 0 and ns == CONNECTED)
                or (hole_wins > 0 and hw[b] > hole_wins and thr[b] > hole_sp * S[k])
                or (adapt_half != 0 and (ns == HALF_DISK or ns == BOUNDARY))):
            thr[b] += (alpha_r * (R - thr[b]) - 1.0) / tau_hab
        elif ((recovery == 0 and _is_regular(ns)) or (ns == DISK or ns == PATCH)) \
                and (sw[b] > rec_wait or thr[b] <= hole_sp * S[k]):
            thr[b] += alpha_r * (R - thr[b]) / tau_dis
        if lfs_f > 0.0:
            cap = lfs_f * L[k]
            if cap < rmin:
                cap = rmin
            if thr[b] > cap:
                thr[b] = cap
        if local_f > 0.0:
            lo = local_f * S[k]
            if lo > 0.5 * R:
                lo = 0.5 * R
            if thr[b] < lo:
                thr[b] = lo

        # 9. landmarks: the winner, and its neighbours unless it is stable
        # With still_disk (surfaces only: the packed flag is 0 for a curve), a winner whose
        # own link is already a disk (DISK: some neighbour not yet regular) keeps its place
        # as a stable one does, so that an edge flip or a hole beside it does not move a
        # settled neighbourhood and spread from there.
        stable_b = (_is_stable(ns, bstable) or (still_disk != 0 and ns == DISK)) \
            and not on_rim
        n_move = 0 if (stable_b or eta_n == 0.0) else deg[b]
        for a in range(-1, n_move):
            if a < 0:
                j = b
                g = (eta_s if stable_b else eta_b) * firing[b]
                if stable_b and g == 0.0:
                    continue
            else:
                j = nbr[b, a]
                g = eta_n * firing[j]
            hv = np.int64(HASH_SEED)
            for i in range(d):
                pos[j, i] += g * (X[k, i] - pos[j, i])
                if i < gd:
                    hv = _hash_step(hv, np.int64(np.floor(pos[j, i] / h)))
            bk = _hash_end(hv, mask)
            if bk != bucket[j]:  # rare: only then the helpers' refcount cost is paid
                _grid_unlink(j, head, nxt, prv, bucket)
                _grid_link(j, bk, head, nxt, prv, bucket)
        last_win[b] = tick
        if use_nrm > -1.0:
            for i in range(d):
                unrm[b, i] += 0.2 * (NX[k, i] - unrm[b, i])

        # inactivity reaper (spec A13)
        if inact > 0 and tick - cnt[C_LASTREAP] >= reap_every:
            cnt[C_LASTREAP] = tick
            _reap(tick, inact, pos, alive, state, counts, last_win, nbr, age, deg, head, nxt,
                  prv, bucket, free, cnt, lt)

        # 10. convergence
        nst = counts[PATCH]
        if bstable != 0:
            nst += counts[BOUNDARY]
        if nst == cnt[C_NALIVE] and rim_n == 0 and cnt[C_STABLESINCE] < 0:
            # every stored state says stable: check every link from scratch, since an
            # edge that left a unit that did not win since (aged at a neighbour, a quad
            # flip) is not in its stored state; such a unit is demoted, as it would be at
            # its next win, and the network runs on
            for u in range(cnt[C_HIWATER]):
                if alive[u]:
                    lk = lt[u]
                    if lk < 0:
                        lk = link_type(u, nbr, deg, dim, mark, loc, cnt, degl, parent)
                        lt[u] = lk
                    if not (lk == LINK_SPHERE or (bstable != 0 and lk == LINK_HALF_SPHERE
                                                  and state[u] == BOUNDARY)):
                        counts[state[u]] -= 1
                        counts[CONNECTED] += 1
                        state[u] = CONNECTED
                        nst -= 1
        if nst == cnt[C_NALIVE] and rim_n == 0:
            if cnt[C_STABLESINCE] < 0:
                cnt[C_STABLESINCE] = tick
            if cnt[C_FIRSTCONV] < 0:
                cnt[C_FIRSTCONV] = tick
            if stop_conv != 0 and tick - cnt[C_STABLESINCE] >= hold:
                return k + 1, STATUS_CONVERGED
        else:
            cnt[C_STABLESINCE] = -1
    return stop, STATUS_DONE


@njit(cache=True, nogil=True)
def all_link_types(nbr, deg, alive, hiwater, dim, mark, loc, cnt):
    """LINK_* type of every unit's link, from scratch (-1 for dead slots)."""
    K = nbr.shape[1]
    out = np.full(hiwater, -1, dtype=np.int8)
    degl = np.zeros(K, dtype=np.int64)
    parent = np.zeros(K, dtype=np.int64)
    for u in range(hiwater):
        if alive[u]:
            out[u] = link_type(u, nbr, deg, dim, mark, loc, cnt, degl, parent)
    return out
