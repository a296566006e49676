"""Streaming a running SOAM: snapshots on a time budget, parameters sent in.

:func:`run_stream` is a plain generator (no threads, no Qt).  It feeds the
network bounded batches of signals and yields an immutable
:class:`~soam_core.snapshot.Snapshot` whenever enough wall-clock time has
passed, so a consumer (the viewer's worker thread, a notebook, a test) sees
the newest state without a backlog.  New parameters go in with
``gen.send(new_params)``; they are applied before the next batch::

    gen = run_stream(model, source, seed=0, batch=2000, min_interval_s=1 / 30)
    snap = next(gen)                         # runs batches until one is due
    snap = gen.send(snap.params.replace(R=12.0))   # applied from the next batch

The generator returns (``StopIteration``) after yielding the final snapshot,
when the network has converged (``stop_on_convergence``) or ``max_signals``
have been fed.
"""

from __future__ import annotations

import time
from typing import Callable, Generator

import numpy as np

from .model import SOAM
from .params import SOAMParams
from .runner import feed
from .snapshot import Snapshot
from .sources import Source

__all__ = ["run_stream"]


def run_stream(model: SOAM, source: Source, *, seed=0, batch: int = 2000,
               min_interval_s: float = 1 / 30, max_signals: int | None = None,
               stop_on_convergence: bool = True, max_overhead: float = 0.1,
               triangles: bool = True, ready: Callable[[], bool] | None = None,
               ) -> Generator[Snapshot, SOAMParams | None, None]:
    """Run ``model`` on ``source``, yielding snapshots on a time budget.

    Parameters
    ----------
    model : SOAM
        The network, e.g. from :func:`soam_core.runner.make_model`; it may
        already have seen signals (the stream continues it).
    source : Source
        Where the signals come from (``source.sample(n, rng)``).
    seed : int or numpy Generator
        Seed of the signal generator.  Pass a ``Generator`` to continue a
        random sequence across several streams on the same model.
    batch : int
        Signals per ``partial_fit`` call.  Parameters sent in, and the
        consumer's pause/stop, take effect between batches, so keep one
        batch short (about 10-50 ms of kernel time).
    min_interval_s : float
        Least wall-clock time between two yields.  0 yields after every
        batch (deterministic stepping: one snapshot per ``batch`` signals).
    max_signals : int or None
        Total signal budget of the model (counting signals it saw before the
        stream started); None for no budget.
    stop_on_convergence : bool
        Stop when every unit is stable (held ``params.convergence_hold``).
    max_overhead : float
        With ``min_interval_s > 0``, the interval is stretched so that taking
        snapshots costs at most this fraction of the run time (large networks
        are snapshotted less often, so streaming does not slow the core).
    triangles : bool
        Include the 3-cliques in each snapshot (surfaces).
    ready : callable or None
        Back-pressure: if given, a snapshot (other than the final one) is
        taken only when ``ready()`` is true, e.g. once the consumer has taken
        the previous one; until then batches keep running.

    Yields
    ------
    Snapshot
        Immutable; safe to hand to another thread.

    Receives
    --------
    SOAMParams or None
        Via ``send``: new parameters, applied before the next batch (their
        ``dim`` must equal the running network's).
    """
    if batch < 1:
        raise ValueError(f"batch must be at least 1, got {batch}")
    if min_interval_s < 0:
        raise ValueError(f"min_interval_s must be >= 0, got {min_interval_s}")
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    last_yield = time.perf_counter()
    snap_cost = 0.0

    def fed() -> int:
        try:
            return model.n_signals_
        except Exception:  # NotFittedError: nothing fed yet
            return 0

    while True:
        done = fed()
        if max_signals is not None and done >= max_signals:
            finished = True
        else:
            n = batch if max_signals is None else min(batch, max_signals - done)
            feed(model, source, n, rng, stop_on_convergence=stop_on_convergence)
            finished = bool((stop_on_convergence and model.converged_) or
                            (max_signals is not None and fed() >= max_signals))
        now = time.perf_counter()
        interval = min_interval_s
        if min_interval_s > 0 and max_overhead > 0:
            interval = max(interval, snap_cost / max_overhead)
        # ready() is asked after every batch, even within the interval (a consumer may
        # sample the model there, as the viewer's chart does)
        is_ready = ready is None or bool(ready())
        if not finished and (now - last_yield < interval or not is_ready):
            continue
        t0 = time.perf_counter()
        snap = model.snapshot(triangles=triangles)
        snap_cost = time.perf_counter() - t0
        incoming = yield snap
        last_yield = time.perf_counter()
        if finished:
            return
        if incoming is not None:
            if not isinstance(incoming, SOAMParams):
                raise TypeError(f"run_stream accepts SOAMParams via send(), got "
                                f"{type(incoming).__name__}")
            model.set_params(params=incoming)
