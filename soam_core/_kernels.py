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
N_FP = 16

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
N_IP = 13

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
@njit(cache=True, nogil=True)
def _cell_hash(cell, mask):
    h = np.int64(1469598103934665603 & 0x7FFFFFFFFFFFFFFF)
    for i in range(cell.shape[0]):
        h = (h ^ (cell[i] & 0xFFFFFFFF)) * np.int64(1099511628211)
    h = h ^ (h >> 29)
    return h & mask


@njit(cache=True, nogil=True)
def _bucket_of(p, h, mask, cell):
    for i in range(p.shape[0]):
        cell[i] = np.int64(np.floor(p[i] / h))
    return _cell_hash(cell, mask)


@njit(cache=True, nogil=True)
def _grid_link(u, bk, head, nxt, prv, bucket):
    bucket[u] = bk
    first = head[bk]
    nxt[u] = first
    prv[u] = -1
    if first >= 0:
        prv[first] = u
    head[bk] = u


@njit(cache=True, nogil=True)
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
def _grid_move(u, pos, h, head, nxt, prv, bucket, cell):
    mask = head.shape[0] - 1
    bk = _bucket_of(pos[u], h, mask, cell)
    if bk != bucket[u]:
        _grid_unlink(u, head, nxt, prv, bucket)
        _grid_link(u, bk, head, nxt, prv, bucket)


@njit(cache=True, nogil=True)
def grid_rebuild(pos, alive, hiwater, h, head, nxt, prv, bucket):
    """Re-insert every live unit into an empty grid of cell side ``h``."""
    head[:] = -1
    nxt[:] = -1
    prv[:] = -1
    bucket[:] = -1
    mask = head.shape[0] - 1
    cell = np.zeros(pos.shape[1], dtype=np.int64)
    for u in range(hiwater):
        if alive[u]:
            bk = _bucket_of(pos[u], h, mask, cell)
            _grid_link(u, bk, head, nxt, prv, bucket)


@njit(cache=True, nogil=True)
def _consider(u, dd, best_i, best_d, k):
    # insert (u, dd) into the sorted top-k lists, ignoring duplicates of u
    for a in range(k):
        if best_i[a] == u:
            return
    if dd >= best_d[k - 1]:
        return
    a = k - 1
    while a > 0 and best_d[a - 1] > dd:
        best_d[a] = best_d[a - 1]
        best_i[a] = best_i[a - 1]
        a -= 1
    best_d[a] = dd
    best_i[a] = u


@njit(cache=True, nogil=True)
def _sqdist(x, pos, u):
    s = 0.0
    for i in range(x.shape[0]):
        t = x[i] - pos[u, i]
        s += t * t
    return s


@njit(cache=True, nogil=True)
def _compatible(u, nx, unrm, min_cos):
    # a signal competes only among units whose normal is within the angle
    # arccos(min_cos) of its own (units or signals without a normal: always)
    if min_cos <= -1.0:
        return True
    s = 0.0
    a = 0.0
    b = 0.0
    for i in range(nx.shape[0]):
        s += nx[i] * unrm[u, i]
        a += nx[i] * nx[i]
        b += unrm[u, i] * unrm[u, i]
    if a == 0.0 or b == 0.0:
        return True
    return s >= min_cos * np.sqrt(a * b)


@njit(cache=True, nogil=True)
def _nearest_brute(x, pos, alive, hiwater, best_i, best_d, k, nx, unrm, use_nrm):
    for a in range(k):
        best_i[a] = -1
        best_d[a] = np.inf
    for u in range(hiwater):
        if alive[u]:
            dd = _sqdist(x, pos, u)
            if dd < best_d[k - 1] and _compatible(u, nx, unrm, use_nrm):
                _consider(u, dd, best_i, best_d, k)


@njit(cache=True, nogil=True, inline="always")
def _scan_cell(cell, mask, x, pos, head, nxt, best_i, best_d, k, nx, unrm, use_nrm):
    u = head[_cell_hash(cell, mask)]
    while u >= 0:
        dd = _sqdist(x, pos, u)
        if dd < best_d[k - 1] and _compatible(u, nx, unrm, use_nrm):
            _consider(u, dd, best_i, best_d, k)
        u = nxt[u]


@njit(cache=True, nogil=True, inline="always")
def _reach(x, lo, width, h):
    """Distance from ``x`` to the faces of the block of cells ``lo .. lo + width - 1``:
    every unit outside the block is at least this far."""
    lim = np.inf
    for i in range(x.shape[0]):
        a = x[i] - lo[i] * h
        b = (lo[i] + width) * h - x[i]
        if a < lim:
            lim = a
        if b < lim:
            lim = b
    return lim


@njit(cache=True, nogil=True)
def nearest_k(x, pos, alive, hiwater, nalive, h, head, nxt, brute, best_i, best_d, k,
              cell, qcell, off, nx, unrm, use_nrm):
    """The ``k`` nearest live units of ``x`` (squared distances, ascending).

    With ``use_nrm`` > -1, only units whose normal ``unrm[u]`` makes an angle
    of cosine at least ``use_nrm`` with the signal's normal ``nx`` compete.
    """
    d = x.shape[0]
    if brute != 0 or nalive <= 16:
        _nearest_brute(x, pos, alive, hiwater, best_i, best_d, k, nx, unrm, use_nrm)
        return
    for a in range(k):
        best_i[a] = -1
        best_d[a] = np.inf
    mask = head.shape[0] - 1
    # phase 1: the 2^d cells around the cell corner nearest to x; they reach at
    # least h/2 beyond x on every side, which usually holds the k nearest
    for i in range(d):
        q = x[i] / h
        c = np.int64(np.floor(q))
        qcell[i] = c
        off[i] = c - 1 if q - c < 0.5 else c
        cell[i] = off[i]
    while True:
        _scan_cell(cell, mask, x, pos, head, nxt, best_i, best_d, k, nx, unrm, use_nrm)
        i = 0
        while i < d:  # odometer over the block
            cell[i] += 1
            if cell[i] <= off[i] + 1:
                break
            cell[i] = off[i]
            i += 1
        if i == d:
            break
    lim = _reach(x, off, 2, h)
    if best_i[k - 1] >= 0 and best_d[k - 1] <= lim * lim:
        return
    # phase 2: rings |offset|_inf == r around x's own cell, until nothing
    # unvisited can be closer (cells of phase 1 may be seen again: harmless)
    r = 1
    while True:
        n_cells = 1
        for i in range(d):
            n_cells *= 2 * r + 1
        if n_cells > 4 * nalive + 64:
            _nearest_brute(x, pos, alive, hiwater, best_i, best_d, k, nx, unrm, use_nrm)
            return
        for i in range(d):
            off[i] = -r
        while True:
            on_ring = False
            for i in range(d):
                if off[i] == r or off[i] == -r:
                    on_ring = True
                    break
            if on_ring:
                for i in range(d):
                    cell[i] = qcell[i] + off[i]
                _scan_cell(cell, mask, x, pos, head, nxt, best_i, best_d, k, nx, unrm, use_nrm)
            i = 0
            while i < d:  # odometer over [-r, r]^d
                off[i] += 1
                if off[i] <= r:
                    break
                off[i] = -r
                i += 1
            if i == d:
                break
        for i in range(d):
            off[i] = qcell[i] - r
        lim = _reach(x, off, 2 * r + 1, h)
        if best_i[k - 1] >= 0 and best_d[k - 1] <= lim * lim:
            return
        r += 1


# =============================================================================== edges
@njit(cache=True, nogil=True)
def _slot(nbr, deg, i, j):
    for a in range(deg[i]):
        if nbr[i, a] == j:
            return a
    return -1


@njit(cache=True, nogil=True)
def _add_edge(nbr, age, deg, i, j):
    a = deg[i]
    nbr[i, a] = j
    age[i, a] = 0
    deg[i] = a + 1
    b = deg[j]
    nbr[j, b] = i
    age[j, b] = 0
    deg[j] = b + 1


@njit(cache=True, nogil=True)
def _drop_slot(nbr, age, deg, i, a):
    last = deg[i] - 1
    nbr[i, a] = nbr[i, last]
    age[i, a] = age[i, last]
    nbr[i, last] = -1
    age[i, last] = 0
    deg[i] = last


@njit(cache=True, nogil=True)
def _remove_edge(nbr, age, deg, i, j):
    a = _slot(nbr, deg, i, j)
    if a >= 0:
        _drop_slot(nbr, age, deg, i, a)
    b = _slot(nbr, deg, j, i)
    if b >= 0:
        _drop_slot(nbr, age, deg, j, b)


# =============================================================================== links
@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
def _is_regular(s):
    return s == DISK or s == HALF_DISK or s == PATCH or s == BOUNDARY


@njit(cache=True, nogil=True)
def _is_stable(s, bstable):
    return s == PATCH or (bstable != 0 and s == BOUNDARY)


@njit(cache=True, nogil=True)
def next_state(b, state, firing, nbr, deg, dim, T_f, mark, loc, cnt, degl, parent):
    """The state unit ``b`` moves to when it wins (one transition, spec §5.4)."""
    s = state[b]
    if s == ACTIVE:
        if firing[b] < T_f:
            return HABITUATED
        return ACTIVE
    nbr_hab = True
    nbr_reg = True
    for a in range(deg[b]):
        t = state[nbr[b, a]]
        if t == ACTIVE:
            nbr_hab = False
        if not _is_regular(t):
            nbr_reg = False
    if s == HABITUATED:
        if nbr_hab:
            return CONNECTED
        return HABITUATED
    if not nbr_hab:
        return HABITUATED
    lt = link_type(b, nbr, deg, dim, mark, loc, cnt, degl, parent)
    if lt == LINK_SPHERE:
        base = DISK
    elif lt == LINK_HALF_SPHERE:
        base = HALF_DISK
    elif lt == LINK_NONE:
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


# =============================================================================== units
@njit(cache=True, nogil=True)
def _delete_unit(u, alive, state, counts, deg, head, nxt, prv, bucket, free, cnt):
    alive[u] = False
    counts[state[u]] -= 1
    deg[u] = 0
    _grid_unlink(u, head, nxt, prv, bucket)
    free[cnt[C_NFREE]] = u
    cnt[C_NFREE] += 1
    cnt[C_NALIVE] -= 1
    cnt[C_REMOVALS] += 1


@njit(cache=True, nogil=True)
def _new_unit(p, R, pos, firing, thr, state, last_win, alive, counts, deg, h, head, nxt, prv,
              bucket, free, cnt, cell):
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
    bk = _bucket_of(pos[v], h, mask, cell)
    _grid_link(v, bk, head, nxt, prv, bucket)
    cnt[C_NALIVE] += 1
    cnt[C_INSERTIONS] += 1
    return v


@njit(cache=True, nogil=True)
def add_unit(p, R, pos, firing, thr, state, last_win, alive, counts, deg, h, head, nxt, prv,
             bucket, free, cnt):
    """Create an unconnected ACTIVE unit at ``p`` (used for initialisation)."""
    cell = np.zeros(pos.shape[1], dtype=np.int64)
    return _new_unit(p, R, pos, firing, thr, state, last_win, alive, counts, deg, h, head, nxt,
                     prv, bucket, free, cnt, cell)


@njit(cache=True, nogil=True)
def _reap(tick, limit, pos, alive, state, counts, last_win, nbr, age, deg, head, nxt, prv,
          bucket, free, cnt):
    hi = cnt[C_HIWATER]
    for u in range(hi):
        if alive[u] and tick - last_win[u] > limit and cnt[C_NALIVE] > 2:
            while deg[u] > 0:
                j = nbr[u, deg[u] - 1]
                _remove_edge(nbr, age, deg, u, j)
                if deg[j] == 0 and cnt[C_NALIVE] > 2:
                    _delete_unit(j, alive, state, counts, deg, head, nxt, prv, bucket, free, cnt)
            _delete_unit(u, alive, state, counts, deg, head, nxt, prv, bucket, free, cnt)


# =============================================================================== step
@njit(cache=True, nogil=True)
def run_signals(X, L, S, NX, start, stop, fp, ip, pos, firing, thr, state, last_win, alive, counts,
                nbr, age, deg, head, nxt, prv, bucket, free, mark, loc, cnt, unrm):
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
    use_nrm = fp[F_NCOS]

    kq = 3 if (face != 0 and dim == 2) else 2
    best_i = np.full(3, -1, dtype=np.int64)
    best_d = np.full(3, np.inf)
    cell = np.zeros(d, dtype=np.int64)
    qcell = np.zeros(d, dtype=np.int64)
    off = np.zeros(d, dtype=np.int64)
    degl = np.zeros(K, dtype=np.int64)
    parent = np.zeros(K, dtype=np.int64)
    reap_every = inact // 10 if inact >= 10 else 1

    for k in range(start, stop):
        # room for this tick: one new unit and two new edges per winner at most
        if cnt[C_NFREE] == 0 and cnt[C_HIWATER] >= C:
            return k, STATUS_NEED_CAPACITY
        x = X[k]
        nx = NX[k]
        nearest_k(x, pos, alive, cnt[C_HIWATER], cnt[C_NALIVE], h, head, nxt, brute,
                  best_i, best_d, kq, cell, qcell, off, nx, unrm, use_nrm)
        if best_i[kq - 1] < 0:  # too few units on this side yet: everyone competes
            nearest_k(x, pos, alive, cnt[C_HIWATER], cnt[C_NALIVE], h, head, nxt, brute,
                      best_i, best_d, kq, cell, qcell, off, nx, unrm, -1.0)
        b = best_i[0]
        s = best_i[1]
        t = best_i[2] if kq == 3 else -1
        if deg[b] >= K - 2 or deg[s] >= K - 2 or (t >= 0 and deg[t] >= K - 2):
            return k, STATUS_NEED_DEGREE
        cnt[C_TICK] += 1
        tick = cnt[C_TICK]
        sb_old = state[b]

        # 3. competitive Hebbian edge
        a = _slot(nbr, deg, b, s)
        if a >= 0:
            age[b, a] = 0
            age[s, _slot(nbr, deg, s, b)] = 0
        else:
            _add_edge(nbr, age, deg, b, s)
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
                    _add_edge(nbr, age, deg, b, t)
                elif bt and not stt:
                    _add_edge(nbr, age, deg, s, t)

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
                c = _slot(nbr, deg, j, b)
                age[j, c] = age[b, a]
                if age[b, a] > T_age:
                    _drop_slot(nbr, age, deg, b, a)
                    _drop_slot(nbr, age, deg, j, c)
                    if deg[j] == 0 and cnt[C_NALIVE] > 2:
                        _delete_unit(j, alive, state, counts, deg, head, nxt, prv, bucket,
                                     free, cnt)
                a -= 1

        # 5. insertion (habituation read before this tick's firing update)
        dist = np.sqrt(best_d[0])
        rb = thr[b]
        if firing[b] < T_f and dist > rb and cnt[C_NALIVE] < maxunits:
            mid = np.empty(d)
            for i in range(d):
                mid[i] = 0.5 * (pos[b, i] + x[i])
            v = _new_unit(mid, R, pos, firing, thr, state, last_win, alive, counts, deg, h,
                          head, nxt, prv, bucket, free, cnt, cell)
            for i in range(d):
                unrm[v, i] = nx[i]
            if alive[s] and _slot(nbr, deg, b, s) >= 0:
                _remove_edge(nbr, age, deg, b, s)
            _add_edge(nbr, age, deg, b, v)
            if alive[s]:
                _add_edge(nbr, age, deg, v, s)

        # 6. firing counters
        firing[b] += (alpha_h * (1.0 - firing[b]) - 1.0) / tau_f
        for a in range(deg[b]):
            j = nbr[b, a]
            firing[j] += (alpha_h * (1.0 - firing[j]) - 1.0) / tau_fn

        # 7. state of the winner (one transition)
        ns = next_state(b, state, firing, nbr, deg, dim, T_f, mark, loc, cnt, degl, parent)
        if ns != state[b]:
            counts[state[b]] -= 1
            counts[ns] += 1
            state[b] = ns

        # 8. insertion threshold
        if (ns == SINGULAR or (adapt_conn != 0 and ns == CONNECTED)
                or (adapt_half != 0 and (ns == HALF_DISK or ns == BOUNDARY))):
            thr[b] += (alpha_r * (R - thr[b]) - 1.0) / tau_hab
        elif (recovery == 0 and _is_regular(ns)) or (ns == DISK or ns == PATCH):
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

        # 9. landmarks
        if _is_stable(ns, bstable):
            g = eta_s * firing[b]
            if g != 0.0:
                for i in range(d):
                    pos[b, i] += g * (x[i] - pos[b, i])
                _grid_move(b, pos, h, head, nxt, prv, bucket, cell)
        else:
            g = eta_b * firing[b]
            for i in range(d):
                pos[b, i] += g * (x[i] - pos[b, i])
            _grid_move(b, pos, h, head, nxt, prv, bucket, cell)
            if eta_n != 0.0:
                for a in range(deg[b]):
                    j = nbr[b, a]
                    g = eta_n * firing[j]
                    for i in range(d):
                        pos[j, i] += g * (x[i] - pos[j, i])
                    _grid_move(j, pos, h, head, nxt, prv, bucket, cell)
        last_win[b] = tick
        if use_nrm > -1.0:
            for i in range(d):
                unrm[b, i] += 0.2 * (nx[i] - unrm[b, i])

        # inactivity reaper (spec A13)
        if inact > 0 and tick - cnt[C_LASTREAP] >= reap_every:
            cnt[C_LASTREAP] = tick
            _reap(tick, inact, pos, alive, state, counts, last_win, nbr, age, deg, head, nxt,
                  prv, bucket, free, cnt)

        # 10. convergence
        nst = counts[PATCH]
        if bstable != 0:
            nst += counts[BOUNDARY]
        if nst == cnt[C_NALIVE]:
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
