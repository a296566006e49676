"""Small helpers shared by the viewer tests."""


def frame_of(w):
    return w.controller.take_latest()


def wait_result(qtbot, w, timeout=60000):
    qtbot.waitUntil(lambda: w.controller.result is not None, timeout=timeout)
    return w.controller.result

