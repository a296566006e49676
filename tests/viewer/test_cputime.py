"""The flat-out frame pacing counts the software rasterizer's threads too."""

import os
import time

import pytest

from soam_viewer._cputime import DrawClock, _read_ns
from soam_viewer.controller import MAX_SPEED

from viewer_helpers import frame_of


def _comm(tid: str) -> str:
    try:
        with open(f"/proc/self/task/{tid}/comm") as fh:
            return fh.read()
    except OSError:
        return ""


def _llvmpipe_threads() -> int:
    n = 0
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/comm") as fh:
                n += fh.read().startswith("llvmpipe")
        except OSError:
            pass
    return n


def test_draw_clock_includes_the_gui_thread_and_never_runs_back():
    c = DrawClock(rescan=0.0)
    t0 = time.thread_time()
    a = c.clock()
    assert a >= t0
    sum(i * i for i in range(200_000))  # burn some CPU in this thread
    t1 = time.thread_time()
    b = c.clock()
    assert b - a >= t1 - t0 - 1e-3  # at least the GUI thread's own CPU time
    # the rasterizer's share is what /proc says its threads used (none yet: 0.0)
    tids = [t for t in os.listdir("/proc/self/task") if _comm(t).startswith("llvmpipe")]
    assert c.gl_threads_time() == pytest.approx(sum(_read_ns(t) for t in tids), abs=0.05)
    if not tids:
        assert c.gl_threads_time() == 0.0


@pytest.mark.gui
@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="Linux /proc only")
def test_draw_clock_counts_llvmpipe_threads(make_window, qtbot):
    w = make_window("sphere", speed=MAX_SPEED)
    qtbot.waitUntil(lambda: frame_of(w) is not None and w.scene.frames_drawn > 0,
                    timeout=30000)
    if _llvmpipe_threads() == 0:
        pytest.skip("no llvmpipe rasterizer threads (LP_NUM_THREADS=0 or hardware GL)")
    for _ in range(5):
        w.scene.render()
    assert w._draw_clock.gl_threads_time() > 0.0
