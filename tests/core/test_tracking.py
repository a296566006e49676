"""Tracking a moving, deforming input (issue 13): sources, the tracking loop, ``soam track``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from soam_core import load_input, preset
from soam_core.cli import main
from soam_core.topology import analyse
from soam_core.tracking import TrackSource, load_sequence, make_morph, marching_tetrahedra, track


def test_marching_tetrahedra_meshes_a_closed_sphere_and_torus():
    V, F = marching_tetrahedra(lambda P: (P * P).sum(-1) - 1.0, (-1.3,) * 3, (1.3,) * 3, 0.1)
    t = analyse(len(V), np.zeros((0, 2), np.int64), F, 2)
    assert (t.euler, t.n_components, t.closed, t.orientable) == (2, 1, True, True)
    assert np.allclose(np.linalg.norm(V, axis=1), 1.0, atol=0.02)
    # faces point outward (the field grows outward)
    c = V[F].mean(axis=1)
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    assert ((n * c).sum(1) > 0).all()
    torus = lambda P: ((P * P).sum(-1) + 0.84) ** 2 - 4 * (P[:, 0] ** 2 + P[:, 1] ** 2)
    V, F = marching_tetrahedra(torus, (-1.5, -1.5, -0.5), (1.5, 1.5, 0.5), 0.08)
    t = analyse(len(V), np.zeros((0, 2), np.int64), F, 2)
    assert (t.euler, t.n_components, t.closed) == (0, 1, True)


@pytest.fixture(scope="module")
def torus_fill():
    return make_morph("torus-fill", frames=4)


@pytest.fixture(scope="module")
def spheres_merge():
    return make_morph("spheres-merge", frames=3)


def test_morph_references_come_from_each_frames_mesh(torus_fill, spheres_merge):
    assert [f.reference.euler for f in torus_fill.frames] == [0, 0, 2, 2]
    assert [f.reference.n_components for f in spheres_merge.frames] == [2, 2, 1]
    assert all(f.reference.closed for f in torus_fill.frames + spheres_merge.frames)
    # one working frame: every frame's signals fall in the 256 box of the sequence
    rng = np.random.default_rng(0)
    for s in (torus_fill, spheres_merge):
        X = np.concatenate([f.sample(5000, rng)[0] for f in s.frames])
        assert X.min() > -1.0 and X.max() < 257.0 and X.max(axis=0).max() > 250
    # signals lie on the exact level set, with unit normals
    f = torus_fill.frames[1]
    X, _, _, N = f.sample_full(2000, rng)
    P = X / f.scale + f.offset
    assert np.abs(f.fn(P)).max() < 1e-6
    assert np.allclose(np.linalg.norm(N, axis=1), 1.0)


def test_rigid_morph_moves_by_the_step_in_the_shared_box():
    src = make_morph("rigid", load_input("sphere"), frames=3, step=12.5)
    rng = np.random.default_rng(0)
    means = [f.sample(20000, np.random.default_rng(1))[0].mean(axis=0) for f in src.frames]
    assert means[1][0] - means[0][0] == pytest.approx(12.5, abs=0.5)
    assert means[2][0] - means[1][0] == pytest.approx(12.5, abs=0.5)
    assert abs(means[1][1] - means[0][1]) < 0.5
    X = np.concatenate([f.sample(5000, rng)[0] for f in src.frames])
    assert X[:, 0].max() - X[:, 0].min() == pytest.approx(256, abs=1.0)
    assert [f.reference.euler for f in src.frames] == [2, 2, 2]


def test_rigid_morph_turns_about_z_through_the_centre():
    src = make_morph("rigid", load_input("torus"), frames=2, step=0.0, turn=90.0)
    X0, _ = src.frames[0].sample(3000, np.random.default_rng(7))
    X1, _ = src.frames[1].sample(3000, np.random.default_rng(7))  # the same draws, turned
    c = np.array([128.0, 128.0])  # the torus's centre in the shared box (a square in x, y)
    turned = np.stack([c[0] - (X0[:, 1] - c[1]), c[1] + (X0[:, 0] - c[0])], axis=1)
    assert np.allclose(X1[:, :2], turned, atol=1e-6)
    assert np.allclose(X1[:, 2], X0[:, 2])


FAST = preset("default").replace(R=35)


def test_rigid_translation_reconverges_homeomorphic_in_every_frame():
    src = make_morph("rigid", load_input("sphere"), frames=3, step=0.5 * FAST.R)
    res = track(src, FAST, seed=2, signals_per_frame=300_000)
    assert len(res.frames) == 3
    for r in res.frames:
        assert r.reconverged is not None, r
        assert r.stable and r.homeomorphic, r
    assert res.all_reconverged
    # the network followed: its units sit on the moved sphere
    assert res.frames[-1].lag_median < 0.25 * FAST.R


def test_stable_units_follow_a_moving_surface():
    """With η_stable = 0 a stable network moves only where edge flips break it: after
    a shift of R/2 its units lag; tracking's η_stable brings them onto the surface."""
    from soam_core.tracking import follow_rate, frame_params

    # the paper's threshold recovery and η_stable rule: with the default wait, or with
    # DISK winners still too, the still sphere re-converges before the second frame's end
    # (16,100 signals), and the two runs are then not read at the same signal
    p = preset("default").replace(recovery_wait=0, eta_stable_on="stable", eta_stable=0.0)
    q = frame_params(p, 300, follow=0.05)
    assert (q.eta_stable, q.inactivity_limit) == (0.05, 12_000)
    assert frame_params(p, 300, reaper="fixed", follow=0.0) == p

    def run(follow):
        src = make_morph("rigid", load_input("sphere"), frames=2, step=0.5 * p.R)
        res = track(src, p, seed=3, signals_per_frame=30_000, follow=follow)
        assert res.frames[0].reconverged is not None
        assert res.frames[1].readout_at == 30_000  # measured at the same signal
        return res

    still, follows = run(0.0), run(0.05)
    assert follows.frames[1].lag_median < 0.1 * p.R < still.frames[1].lag_median
    # the network saw the surface move (its signals landed farther from their units)
    assert follows.frames[1].followed and not still.frames[1].followed
    assert follows.frames[1].gap > 0.04 * p.R
    # a frame that did not move: no gap, no following
    src = follows.source
    gap, rate = follow_rate(follows.final.snapshot.positions, src.frames[1], src.frames[1], p,
                            np.random.default_rng(0))
    assert abs(gap) < 0.04 * p.R and rate == 0.0


def test_torus_fill_reports_chi_0_then_2_all_stable(torus_fill):
    res = track(torus_fill, preset("default"), seed=1, signals_per_frame=500_000)
    assert [r.reference["euler"] for r in res.frames] == [0, 0, 2, 2]
    assert all(r.stable for r in res.frames)
    assert [r.euler for r in res.frames] == [0, 0, 2, 2]
    assert all(r.homeomorphic for r in res.frames)


def test_two_spheres_merge_from_two_components_to_one(spheres_merge):
    res = track(spheres_merge, preset("default"), seed=1, signals_per_frame=400_000)
    first, last = res.frames[0], res.frames[-1]
    assert first.stable and first.components == 2 and first.euler == 4
    assert last.stable and last.components == 1 and last.euler == 2
    assert last.homeomorphic


def test_same_seed_same_run():
    def once(seed):
        src = make_morph("rigid", load_input("sphere"), frames=2)
        res = track(src, FAST, seed=seed, signals_per_frame=30_000, first_frame_signals=60_000)
        return res.table(), res.final.snapshot.positions

    (t1, p1), (t2, p2), (t3, p3) = once(4), once(4), once(5)
    assert t1 == t2 and np.array_equal(p1, p2)
    assert not (len(p1) == len(p3) and np.array_equal(p1, p3))


# ---------------------------------------------------------------- files and the command line
def _cloud(path, P):
    np.savetxt(path, P, fmt="%.6f")


def _sphere_points(n=400, d=3, seed=0, shift=0.0):
    X = np.random.default_rng(seed).normal(size=(n, d))
    X /= np.linalg.norm(X, axis=1, keepdims=True)
    X[:, 0] += shift
    return X


def test_sequence_folder_in_name_order_shares_one_box(tmp_path):
    P = _sphere_points()
    for name, shift in (("b.xyz", 1.0), ("a.xyz", 0.0), ("c.xyz", 2.0)):
        _cloud(tmp_path / name, P + [shift, 0, 0])
    seq = load_sequence([str(tmp_path)])
    assert [f.name for f in seq.frames] == ["a.xyz", "b.xyz", "c.xyz"]
    side = np.ptp(P[:, 0]) + 2.0  # the x extent of the whole sequence
    means = [f.sample(4000, np.random.default_rng(0))[0].mean(axis=0) for f in seq.frames]
    # the same points, one unit further per frame, in the sequence's one 256 box
    assert means[1][0] - means[0][0] == pytest.approx(256 / side, rel=1e-6)
    assert means[2][0] - means[1][0] == pytest.approx(256 / side, rel=1e-6)
    assert means[1][1] == pytest.approx(means[0][1], abs=1e-9)
    glob = load_sequence([str(tmp_path / "*.xyz")])
    assert [f.name for f in glob.frames] == ["a.xyz", "b.xyz", "c.xyz"]


def _one_line_error(capsys, argv, *words):
    rc = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert len(err) == 1 and err[0].startswith("soam: error:"), err
    for w in words:
        assert w in err[0], err[0]


def test_bad_sequences_give_one_line_and_exit_2(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "notes.md").write_text("no frames here\n")
    _one_line_error(capsys, ["track", str(empty)], str(empty), "holds no mesh")
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    _cloud(mixed / "f1.xyz", _sphere_points())
    _cloud(mixed / "f2.xyz", _sphere_points(d=4))
    _one_line_error(capsys, ["track", str(mixed)], "f2.xyz", "R^4", "R^3", "frame 2")
    bad = tmp_path / "bad"
    bad.mkdir()
    _cloud(bad / "f1.xyz", _sphere_points())
    (bad / "f2.xyz").write_text("1 2 3\n4 five 6\n")
    _one_line_error(capsys, ["track", str(bad)], "f2.xyz", "line 2", "'five'")
    _one_line_error(capsys, ["track", str(tmp_path / "nothing*.ply")], "no file matches")
    _one_line_error(capsys, ["track", "--morph", "wobble"], "wobble")
    _one_line_error(capsys, ["track", "--morph", "rigid"], "exactly one INPUT")
    _one_line_error(capsys, ["track", "torus", "--morph", "torus-fill"], "takes no INPUT")
    _one_line_error(capsys, ["track", "--morph", "torus-fill", "--signals-per-frame", "0"],
                    "--signals-per-frame")
    _one_line_error(capsys, ["track"], "--morph")


def test_cli_track_writes_the_table_and_the_network(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["track", "sphere", "--morph", "rigid", "--frames", "2", "--set", "R=35",
               "--signals-per-frame", "10000", "--first-frame-signals", "20000", "--seed", "3",
               "--out", str(out)])
    text = capsys.readouterr().out
    assert rc == 1  # 20,000 signals are too few to converge on the first frame
    assert "re-converged in 0 of 2 frames" in text
    rows = (out / "frames.csv").read_text().splitlines()
    assert rows[0].startswith("frame,name,time,start,signals,reconverged")
    assert len(rows) == 3
    rep = json.loads((out / "frames.json").read_text())
    assert [f["signals"] for f in rep["frames"]] == [20000, 10000]
    assert rep["frames"][1]["ref_euler"] == 2 and rep["all_reconverged"] is False
    assert (out / "network.ply").stat().st_size > 0
    assert not list(out.glob(".*.part"))


def test_track_checkpoint_resumes_exactly(tmp_path, capsys, monkeypatch):
    """Interrupted in frame 3 of 4, the run continues from its checkpoint after frame 2
    and ends with the uninterrupted run's table and network, byte for byte."""
    import soam_core.cli as cli

    args = ["track", "sphere", "--morph", "rigid", "--frames", "4", "--set", "R=35",
            "--signals-per-frame", "20000", "--seed", "3"]
    whole = tmp_path / "whole"
    rc_whole = main(args + ["--out", str(whole)])
    ck = tmp_path / "track.npz"

    class StopInFrame3(cli._Interrupts):  # "Ctrl-C" 3 batches after the second checkpoint
        calls = 0

        def __call__(self):
            if ck.exists() and _frames_in(ck) == 2:
                StopInFrame3.calls += 1
                if StopInFrame3.calls > 3:
                    self.count = 1
            return self.count > 0

    monkeypatch.setattr(cli, "_Interrupts", StopInFrame3)
    part = tmp_path / "part"
    assert main(args + ["--checkpoint", str(ck), "--out", str(part)]) == 130
    text = capsys.readouterr().out
    assert f"soam track --resume {ck} (from frame 3" in text
    assert len((part / "frames.csv").read_text().splitlines()) == 1 + 3  # 2 done, 1 cut
    monkeypatch.undo()
    resumed = tmp_path / "resumed"
    assert main(["track", "--resume", str(ck), "--out", str(resumed)]) == rc_whole
    assert (resumed / "frames.csv").read_text() == (whole / "frames.csv").read_text()
    assert (resumed / "network.ply").read_bytes() == (whole / "network.ply").read_bytes()
    assert _frames_in(ck) == 4  # it went on checkpointing to the same file
    # a resume takes its frames and parameters from the checkpoint: one line, exit 2
    assert main(["track", "--resume", str(ck), "--set", "R=30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--resume takes the frames and the parameters" in err[0]
    # nor its seed: a different one given is refused (0 too, the default of a new run)
    assert main(["track", "--resume", str(ck), "--seed", "0"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--seed" in err[0] and "seed 3" in err[0]


def _frames_in(ck):
    from soam_core.checkpoint import read_checkpoint

    return read_checkpoint(ck)[0]["extra"]["track"]["next_frame"]


def test_track_resume_of_changed_frames_is_one_line(tmp_path, capsys):
    d = tmp_path / "frames"
    d.mkdir()
    for k in range(2):
        _cloud(d / f"f{k}.xyz", _sphere_points(shift=0.1 * k))
    ck = tmp_path / "seq.npz"
    assert main(["track", str(d), "--signals-per-frame", "5000", "--first-frame-signals",
                 "10000", "--checkpoint", str(ck)]) == 1
    _cloud(d / "f1.xyz", _sphere_points(shift=0.3))
    capsys.readouterr()
    assert main(["track", "--resume", str(ck)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "f1.xyz changed since the checkpoint" in err[0]
    run_ck = tmp_path / "run.npz"
    assert main(["run", "sphere", "--max-signals", "5000", "--checkpoint", str(run_ck)]) == 1
    capsys.readouterr()
    assert main(["track", "--resume", str(run_ck)]) == 2
    assert "not a soam track checkpoint" in capsys.readouterr().err


def test_a_frame_converges_only_on_links_checked_afresh():
    """Stored states can be out of date (a neighbour's edge went since a unit last won):
    soam track and the viewer take a frame as converged only when every link, evaluated
    afresh, is a disk, and every unit has won on the frame."""
    from soam_core import _kernels as K
    from soam_core.runner import advance, start_run
    from soam_core.tracking import frame_converged

    m = advance(start_run(load_input("sphere"), preset("default"), seed=0,
                          max_signals=2_000_000)).model
    assert m.converged_ and frame_converged(m)
    assert not frame_converged(m, start=m.n_signals_)  # no unit has won since
    st = m._st
    b = int(m._alive_index()[0])
    s = int(st["nbr"][b, 0])
    K._remove_edge(st["nbr"], st["age"], st["deg"], b, s, st["lt"])  # states stay PATCH
    assert m.converged_ and not frame_converged(m)
