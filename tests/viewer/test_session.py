"""File › Save session / Open session: the run continues where it stopped, with its chart."""

import numpy as np
import pytest
from qtpy import QtWidgets

from soam_core import checkpoint as ck
from soam_viewer.controller import MAX_SPEED

pytestmark = pytest.mark.gui


def _signals(w):
    m = getattr(w.controller.worker, "model", None)
    try:
        return m.n_signals_
    except Exception:
        return 0


def test_save_and_open_session_continues_the_run(make_window, qtbot, tmp_path, monkeypatch):
    path = tmp_path / "run.npz"
    monkeypatch.setattr(QtWidgets.QFileDialog, "getSaveFileName",
                        staticmethod(lambda *a, **k: (str(tmp_path / "run"), "")))
    monkeypatch.setattr(QtWidgets.QFileDialog, "getOpenFileName",
                        staticmethod(lambda *a, **k: (str(path), "")))
    errors = []
    w = make_window("klein3d", speed=MAX_SPEED, budget=None)  # klein3d never converges
    monkeypatch.setattr(w, "show_error", lambda *a, **k: errors.append(a))
    qtbot.waitUntil(lambda: _signals(w) >= 60_000 and len(w.chart.signals) >= 3, timeout=60000)

    w.actions_["save_session"].trigger()  # while it runs (".npz" is added to the name)
    assert not errors and path.exists()
    header, arrays = ck.read_checkpoint(path)
    saved = header["signals"]
    assert saved >= 60_000 and len(arrays["history_signals"]) >= 3
    assert arrays["history_signals"][-1] == saved
    qtbot.waitUntil(lambda: w.controller.playing and _signals(w) > saved, timeout=30000)

    # a new network, then the session: the saved run comes back, paused, with its chart
    w.controller.pause()
    w.reset()
    qtbot.waitUntil(lambda: len(w.chart.signals) == 0 or w.chart.signals[-1] < saved,
                    timeout=10000)
    w.actions_["open_session"].trigger()
    assert not errors
    c = w.controller
    assert not c.playing and c.worker._initial is not None
    m = c.worker.model if hasattr(c.worker, "model") else c.worker._initial.model
    assert m.n_signals_ == saved
    st = m.state_dict()["arrays"]
    for k, v in arrays.items():
        if k.startswith("net_"):
            assert st[k[4:]].tobytes() == v.tobytes(), k
    qtbot.waitUntil(lambda: len(w.chart.signals) >= len(arrays["history_signals"]),
                    timeout=10000)
    hist = arrays["history_signals"]
    assert w.chart.signals[:len(hist)].tolist() == hist.tolist()
    assert np.array_equal(w.chart.counts[len(hist) - 1], arrays["history_counts"][-1])

    w.toggle_play()
    qtbot.waitUntil(lambda: _signals(w) > saved + 50_000, timeout=60000)
    qtbot.waitUntil(lambda: w.chart.signals[-1] > saved + 20_000, timeout=10000)
    assert w.chart.signals[:len(hist)].tolist() == hist.tolist()  # continued, not restarted
    assert c.worker.model is m  # the restored network is the one running
    w.controller.pause()


def test_save_session_without_a_run_says_so(qtbot, tmp_path):
    from soam_core.export import ExportError
    from soam_viewer.controller import RunController
    from soam_viewer.session import save_session

    with pytest.raises(ExportError, match="no run"):
        save_session(RunController(), tmp_path / "x.npz")
    assert not (tmp_path / "x.npz").exists()


def test_bad_session_file_shows_one_error_and_keeps_the_run(make_window, tmp_path, monkeypatch):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"PK\x03\x04 truncated")
    monkeypatch.setattr(QtWidgets.QFileDialog, "getOpenFileName",
                        staticmethod(lambda *a, **k: (str(bad), "")))
    w = make_window("torus")
    worker = w.controller.worker
    errors = []
    monkeypatch.setattr(w, "show_error", lambda *a, **k: errors.append(a))
    w.actions_["open_session"].trigger()
    assert len(errors) == 1 and str(bad) in errors[0][1] and "corrupt" in errors[0][1]
    assert w.controller.worker is worker and w.controller.source.name == "torus"


def test_opens_a_soam_run_checkpoint(make_window, qtbot, tmp_path, monkeypatch):
    from soam_core.cli import main

    cp = tmp_path / "cli.npz"
    assert main(["run", "klein3d", "--seed", "4", "--max-signals", "120000",
                 "--checkpoint", str(cp)]) == 1
    monkeypatch.setattr(QtWidgets.QFileDialog, "getOpenFileName",
                        staticmethod(lambda *a, **k: (str(cp), "")))
    w = make_window("torus")
    w.actions_["open_session"].trigger()
    c = w.controller
    assert c.source.name == "klein3d" and c.seed == 4 and w.seed_box.value() == 4
    assert c.worker._initial.model.n_signals_ == 120_000
    qtbot.waitUntil(lambda: len(w.chart.signals) == 3, timeout=10000)  # 3 batches of 50,000
    assert w.chart.signals[-1] == 120_000
