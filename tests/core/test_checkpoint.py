"""Interrupts keep the result; checkpoints continue a run bit for bit (soam run --resume)."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

import soam_core as sc
from soam_core import checkpoint as ck
from soam_core.cli import main
from soam_core.runner import advance, finish_run, start_run

DATA = Path(__file__).resolve().parents[1] / "data"
REPO = Path(__file__).resolve().parents[2]


def _same_network(a: sc.SOAM, b: sc.SOAM):
    """Every array of the two networks equal, bit for bit (not just close)."""
    sa, sb = a.state_dict(), b.state_dict()
    assert sa["meta"] == sb["meta"]
    for k, x in sa["arrays"].items():
        y = sb["arrays"][k]
        assert x.dtype == y.dtype and x.shape == y.shape, k
        assert x.tobytes() == y.tobytes(), f"{k} differs"
    pa, pb = a.snapshot(), b.snapshot()
    for k in ("positions", "edges", "triangles", "states", "firing", "thresholds", "last_win"):
        assert getattr(pa, k).tobytes() == getattr(pb, k).tobytes(), k
    assert pa.signals == pb.signals and pa.first_convergence == pb.first_convergence


def _cloud(tmp_path) -> str:
    # a sparse noisy sphere: jitter draws three random streams per batch
    P = np.random.default_rng(3).normal(size=(1500, 3))
    P /= np.linalg.norm(P, axis=1)[:, None]
    path = tmp_path / "cloud.npy"
    np.save(path, P)
    return str(path)


@pytest.mark.parametrize("kind", ["mesh", "cloud"])
def test_resumed_run_is_bit_identical(tmp_path, kind):
    spec = str(DATA / "torus.ply") if kind == "mesh" else _cloud(tmp_path)
    src = sc.load_input(spec, lfs=False)
    p = sc.preset("default").replace(dim=2)
    M = 200_000
    # small batches: the torus from its vertices converges within 30,000 signals, and
    # the run must be interrupted well before that
    whole = advance(start_run(src, p, seed=7, max_signals=M, batch=5_000))

    part = start_run(src, p, seed=7, max_signals=M, batch=5_000)
    batches = []
    advance(part, stop=lambda: len(batches) >= 2, after_batch=lambda s: batches.append(1))
    assert part.interrupted and part.signals < 11_000
    cp = tmp_path / "run.npz"
    ck.save_checkpoint(cp, part, ck.input_identity(spec))
    resumed, header = ck.load_checkpoint(cp)  # its source rebuilt from the file
    assert header["signals"] == part.signals and resumed.signals == part.signals
    advance(resumed)
    assert not resumed.interrupted
    _same_network(whole.model, resumed.model)
    assert [s for s, _ in whole.history] == [s for s, _ in resumed.history]
    assert all((a == b).all() for (_, a), (_, b) in zip(whole.history, resumed.history))
    ra, rb = finish_run(whole).report(), finish_run(resumed).report()
    for k in ("converged", "signals", "first_convergence", "units", "edges", "euler", "counts"):
        assert ra[k] == rb[k], k


def _wait_for(path: Path, proc, timeout=120.0):
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, "no checkpoint written"
        time.sleep(0.02)


def test_interrupt_writes_result_and_resume_matches_uninterrupted_run(tmp_path):
    """SIGTERM then a second signal (SIGINT) while it saves: exit 130, a valid
    report, network and checkpoint, nothing half-written; the resumed run's
    network is byte for byte the uninterrupted run's."""
    env = dict(os.environ, PYTHONPATH=str(REPO))
    out, rep, cp = tmp_path / "net.ply", tmp_path / "rep.json", tmp_path / "run.npz"
    cmd = [sys.executable, "-m", "soam_core", "run", "klein3d", "--seed", "2", "--max-signals",
           "1e9", "--checkpoint", str(cp), "--checkpoint-every", "50000", "--out", str(out),
           "--report", str(rep)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=tmp_path)
    _wait_for(cp, proc)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert time.monotonic() - t0 < 30
    assert "Traceback" not in stderr and "interrupted" in stdout
    assert "--resume" in stdout
    r = json.loads(rep.read_text())
    assert r["interrupted"] is True and r["converged"] is False
    assert 50_000 <= r["signals"] < 1e9 and r["units"] > 2 and r["diagnosis"]
    net = out.read_bytes()
    assert net.startswith(b"ply\n") and f"element vertex {r['units']}\n".encode() in net
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".part")]
    header, _ = ck.read_checkpoint(cp)
    assert header["signals"] == r["signals"]

    # continue it to M signals; its network must be the uninterrupted run's to M
    M = r["signals"] + 60_000
    out2, rep2 = tmp_path / "resumed.ply", tmp_path / "resumed.json"
    res = subprocess.run([sys.executable, "-m", "soam_core", "run", "--resume", str(cp),
                          "--max-signals", str(M), "--out", str(out2), "--report", str(rep2)],
                         capture_output=True, text=True, env=env, cwd=tmp_path, timeout=300)
    assert res.returncode == 1, res.stderr  # the budget ran out: not converged
    r2 = json.loads(rep2.read_text())
    assert r2["signals"] == M and r2["interrupted"] is False
    src = sc.load_input("klein3d")
    whole = sc.run(src, sc.preset("default").replace(dim=2), seed=2, max_signals=M)
    whole.save_network(tmp_path / "whole.ply")
    assert (tmp_path / "whole.ply").read_bytes() == out2.read_bytes()
    assert whole.report()["counts"] == r2["counts"]


@pytest.fixture
def mesh_checkpoint(tmp_path):
    mesh = tmp_path / "torus.ply"
    shutil.copy(DATA / "torus.ply", mesh)
    cp = tmp_path / "run.npz"
    # a hold longer than any budget here: the run is unfinished however fast it converges
    assert main(["run", str(mesh), "--max-signals", "20000", "--checkpoint", str(cp),
                 "--set", "convergence_hold=1000000000"]) == 1
    return mesh, cp


def _bad(cp, capsys, *extra):
    capsys.readouterr()
    rc = main(["run", "--resume", str(cp), *extra])
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and str(cp) in err
    return err


def _rewrite_header(cp, **changes):
    with np.load(cp) as z:
        arrays = {k: z[k] for k in z.files}
    h = json.loads(arrays["header"].tobytes())
    h.update(changes)
    arrays["header"] = np.frombuffer(json.dumps(h).encode(), np.uint8)
    np.savez(cp, **arrays)


def test_good_checkpoint_resumes(mesh_checkpoint, capsys):
    mesh, cp = mesh_checkpoint
    assert main(["run", "--resume", str(cp), "--max-signals", "40000"]) == 1
    assert ck.read_checkpoint(cp)[0]["signals"] == 40000  # it goes on checkpointing there


def test_other_version_is_one_line(mesh_checkpoint, capsys):
    _, cp = mesh_checkpoint
    _rewrite_header(cp, version=99)
    assert "version 99" in _bad(cp, capsys)


def test_corrupt_checkpoint_is_one_line(mesh_checkpoint, capsys):
    _, cp = mesh_checkpoint
    b = bytearray(cp.read_bytes())
    mid = len(b) // 2
    b[mid:mid + 64] = bytes(64)  # inside an array: the zip's CRC no longer matches
    cp.write_bytes(bytes(b))
    assert "corrupt" in _bad(cp, capsys)
    cp.write_bytes(b"not a zip at all\n")
    assert "corrupt" in _bad(cp, capsys)


def test_truncated_checkpoint_is_one_line(mesh_checkpoint, capsys):
    _, cp = mesh_checkpoint
    cp.write_bytes(cp.read_bytes()[: cp.stat().st_size * 2 // 3])
    assert "truncated" in _bad(cp, capsys)


def test_changed_input_is_one_line(mesh_checkpoint, capsys):
    mesh, cp = mesh_checkpoint
    with open(mesh, "ab") as fh:
        fh.write(b"\n")
    assert "changed" in _bad(cp, capsys)
    mesh.unlink()
    assert "missing" in _bad(cp, capsys)


def test_not_a_checkpoint_and_inconsistent_ones(mesh_checkpoint, capsys, tmp_path):
    _, cp = mesh_checkpoint
    other = tmp_path / "plain.npz"
    np.savez(other, x=np.arange(3))
    assert "not a soam checkpoint" in _bad(other, capsys)
    with zipfile.ZipFile(cp) as z:
        assert "net_pos.npy" in z.namelist() and "header.npy" in z.namelist()
    _rewrite_header(cp, signals=5)
    assert "inconsistent" in _bad(cp, capsys)


def test_resume_refuses_to_change_the_run(mesh_checkpoint, capsys):
    _, cp = mesh_checkpoint
    assert "--seed" in _bad(cp, capsys, "--seed", "5")
    assert "--set" in _bad(cp, capsys, "--set", "R=20")


def test_resume_refuses_a_seed_that_is_not_the_runs_even_the_default(tmp_path, capsys):
    """--seed 0 spelled out on a run saved with seed 2 is a different run, not the
    default: refused, naming the checkpoint's seed; its own seed is accepted."""
    cp = tmp_path / "run.npz"
    assert main(["run", "sphere", "--seed", "2", "--max-signals", "3000",
                 "--checkpoint", str(cp)]) == 1
    err = _bad(cp, capsys, "--seed", "0")
    assert "--seed" in err and "seed 2" in err
    capsys.readouterr()
    assert main(["run", "--resume", str(cp), "--seed", "2", "--max-signals", "4000"]) in (0, 1)
    assert "Traceback" not in capsys.readouterr().err


def test_run_without_input_is_one_line(capsys):
    assert main(["run"]) == 2
    assert "INPUT" in capsys.readouterr().err


def test_checkpoint_folder_must_exist(tmp_path, capsys):
    cp = tmp_path / "nowhere" / "run.npz"
    assert main(["run", "torus", "--max-signals", "1000", "--checkpoint", str(cp)]) == 2
    err = capsys.readouterr().err
    assert "nowhere" in err and len(err.strip().splitlines()) == 1


def test_failed_checkpoint_keeps_the_result(tmp_path, capsys):
    cp = tmp_path / "adir"
    cp.mkdir()  # a checkpoint cannot be renamed over a folder
    rep, out = tmp_path / "rep.json", tmp_path / "net.ply"
    rc = main(["run", "torus", "--max-signals", "30000", "--checkpoint", str(cp),
               "--checkpoint-every", "10000", "--report", str(rep), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2 and "warning: checkpoint not written" in err and "Traceback" not in err
    assert json.loads(rep.read_text())["signals"] == 30000 and out.exists()
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".part")]


def test_signals_while_saving_are_deferred(tmp_path, capsys):
    """Inside the run's signal guard, SIGINT and SIGTERM raise nothing (a write in
    progress finishes); they are counted, and the old handlers come back after."""
    from soam_core.cli import _Interrupts
    from soam_core.export import atomic_write_text

    before = signal.getsignal(signal.SIGINT)
    with _Interrupts() as stop:
        assert not stop()
        os.kill(os.getpid(), signal.SIGINT)
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.01)  # the handlers run here, in the main thread
        atomic_write_text(tmp_path / "r.json", "{}\n")
        assert stop() and stop.count == 2
    assert signal.getsignal(signal.SIGINT) is before
    assert (tmp_path / "r.json").read_text() == "{}\n"
    assert os.listdir(tmp_path) == ["r.json"]
    err = capsys.readouterr().err
    assert "stopping after this batch" in err and "still saving" in err


def test_a_signal_after_the_save_does_not_kill_an_interrupted_command(capsys):
    """The console command (``process=True``), once interrupted, keeps deferring signals
    after its guard: a second Ctrl-C that lands after the save, on the way out, is counted
    instead of raising KeyboardInterrupt past main() (which killed the process by SIGINT,
    status -2, instead of exiting 130).  Not interrupted, or called in-process, it gives the
    old handlers back."""
    from soam_core.cli import _Interrupts

    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        with _Interrupts(process=True):
            pass
        assert signal.getsignal(signal.SIGINT) is before[signal.SIGINT]
        with _Interrupts(process=True) as stop:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
        assert stop.count == 1
        os.kill(os.getpid(), signal.SIGINT)  # after the guard: no KeyboardInterrupt
        time.sleep(0.01)
        assert stop.count == 2
    finally:
        for s, h in before.items():
            signal.signal(s, h)
    with _Interrupts() as stop:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.01)
    assert signal.getsignal(signal.SIGTERM) is before[signal.SIGTERM]
    capsys.readouterr()
