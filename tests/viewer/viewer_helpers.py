"""Small helpers shared by the viewer tests."""


def frame_of(w):
    return w.controller.take_latest()


def wait_result(qtbot, w, timeout=60000):
    """Wait until the run ended and the GUI has handled it (banner shown)."""
    qtbot.waitUntil(lambda: w.controller.result is not None and w.banner.isVisible(),
                    timeout=timeout)
    return w.controller.result

