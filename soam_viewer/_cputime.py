"""CPU time spent drawing: the GUI thread's, plus Mesa's software rasterizer threads'.

With software OpenGL (Mesa llvmpipe) the rasterizer runs in threads of its own
(``llvmpipe-0``, ``llvmpipe-1``, ...; one per core unless ``LP_NUM_THREADS``
says otherwise).  The flat-out frame pacing must count their CPU time too, or
a frame would look cheaper to the GUI than it is to the core.  Linux only
(``/proc``); elsewhere (and with hardware OpenGL, which has no such threads)
this is the GUI thread's own CPU time.
"""

from __future__ import annotations

import os
import time

__all__ = ["DrawClock"]

_TASKS = "/proc/self/task"


def _read_ns(tid: str) -> float:
    """CPU seconds used so far by thread ``tid`` of this process (0 if it is gone)."""
    try:
        with open(f"{_TASKS}/{tid}/schedstat") as fh:  # nanoseconds on the CPU
            return int(fh.read().split()[0]) * 1e-9
    except (OSError, ValueError, IndexError):
        pass
    try:  # clock ticks (10 ms): coarser, but pacing looks at sums over many frames
        with open(f"{_TASKS}/{tid}/stat") as fh:
            raw = fh.read()
        f = raw[raw.rindex(")") + 2:].split()
        return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return 0.0


class DrawClock:
    """``clock()`` = CPU seconds of the calling (GUI) thread + llvmpipe's threads.

    The list of llvmpipe threads is looked up again at most every ``rescan``
    seconds (they appear with the first GL context).  A thread that ends keeps
    its last reading, so the clock never runs backwards.
    """

    def __init__(self, rescan: float = 2.0):
        self.rescan = rescan
        self._tids: list[str] = []
        self._last: dict[str, float] = {}
        self._scanned = -1e9
        self._proc = os.path.isdir(_TASKS)

    def _scan(self) -> None:
        tids = []
        try:
            for tid in os.listdir(_TASKS):
                try:
                    with open(f"{_TASKS}/{tid}/comm") as fh:
                        if fh.read().startswith("llvmpipe"):
                            tids.append(tid)
                except OSError:
                    continue
        except OSError:
            self._proc = False
        self._tids = tids

    def gl_threads_time(self) -> float:
        if not self._proc:
            return 0.0
        now = time.monotonic()
        if now - self._scanned > self.rescan:
            self._scanned = now
            self._scan()
        for tid in self._tids:
            t = _read_ns(tid)
            if t > self._last.get(tid, 0.0):
                self._last[tid] = t
        return sum(self._last.values())

    def clock(self) -> float:
        return time.thread_time() + self.gl_threads_time()
