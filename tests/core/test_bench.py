"""``soam bench``: files, reproducibility, failing jobs, worker death, Ctrl-C and Dask.

No expected result is hard-coded: a converged row is checked against its
input's own topology (from trimesh for generated meshes, from the source for
built-in shapes) and against a second run with the same seeds.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import trimesh

from soam_core import bench
from soam_core.bench import BenchUsageError, DETERMINISTIC_COLUMNS, Job

MAX_SIGNALS = "300000"
PY = sys.executable


def _bench(argv: list[str]) -> int:
    p = argparse.ArgumentParser()
    bench.add_arguments(p)
    args = p.parse_args(argv)
    return bench.main(args)


def _rows(out: Path) -> list[dict]:
    with open(out / "results.csv", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _table(rows: list[dict]) -> list[tuple]:
    return [tuple(r[c] for c in DETERMINISTIC_COLUMNS) for r in rows]


def _ply_header(path: Path) -> str:
    data = path.read_bytes()
    return data[:data.index(b"end_header")].decode("ascii")


@pytest.fixture(scope="module")
def meshes(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("meshes")
    trimesh.creation.icosphere(subdivisions=4).export(d / "ico.ply")
    trimesh.creation.torus(major_radius=1.0, minor_radius=0.4, major_sections=96,
                           minor_sections=48).export(d / "ring.off")
    return d


@pytest.fixture(scope="module")
def inputs(meshes) -> list[str]:
    return ["sphere", "torus", str(meshes / "ico.ply"), str(meshes / "ring.off")]


@pytest.fixture(scope="module")
def local_runs(inputs, tmp_path_factory):
    """The same bench twice on the local pool (2 workers, 2 seeds)."""
    outs = []
    for k in range(2):
        out = tmp_path_factory.mktemp(f"local{k}")
        rc = _bench([*inputs, "--seeds", "2", "--max-signals", MAX_SIGNALS, "--workers", "2",
                     "--out", str(out), "--quiet"])
        outs.append((rc, out))
    return outs


# ----------------------------------------------------------------------------- parsing
def test_parse_sets_is_a_cartesian_product_of_typed_values():
    base = bench.preset("default")
    ps = bench.parse_sets(["tau_r_hab=2,3", "T_age=20,40", "face_completion=true"], base)
    assert ps == [(("tau_r_hab", 2.0), ("T_age", 20), ("face_completion", True)),
                  (("tau_r_hab", 2.0), ("T_age", 40), ("face_completion", True)),
                  (("tau_r_hab", 3.0), ("T_age", 20), ("face_completion", True)),
                  (("tau_r_hab", 3.0), ("T_age", 40), ("face_completion", True))]
    assert isinstance(ps[0][1][1], int) and isinstance(ps[0][0][1], float)
    assert bench.parse_sets([], base) == [()]
    for bad in (["nope=1"], ["T_age=2.5"], ["R=abc"], ["tau_r_hab"], ["R=1", "R=2"],
                ["aging_exemption=sometimes"], ["r_min=500"]):
        with pytest.raises(BenchUsageError):
            bench.parse_sets(bad, base)


def test_parse_seeds():
    assert bench.parse_seeds("3") == [0, 1, 2]
    assert bench.parse_seeds("4,9") == [4, 9]
    for bad in ("0", "-1", "x", "1,1"):
        with pytest.raises(BenchUsageError):
            bench.parse_seeds(bad)
    with pytest.raises(BenchUsageError, match="repeated"):
        bench.parse_seeds("3,4,3")


def test_expand_inputs_takes_folders_sorted_and_shapes(tmp_path):
    for name in ("b.ply", "a.off", "notes.md", ".hidden.ply"):
        (tmp_path / name).write_text("x")
    got = bench.expand_inputs([str(tmp_path), "torus", str(tmp_path / "a.off")])
    assert got == [str(tmp_path / "a.off"), str(tmp_path / "b.ply"), "torus"]
    with pytest.raises(BenchUsageError):
        bench.expand_inputs([str(tmp_path / "missing.ply")])
    with pytest.raises(BenchUsageError):
        bench.expand_inputs([str(tmp_path / "notes.md")])


def test_bad_usage_exits_2(tmp_path, capsys):
    assert _bench(["no-such-shape", "--out", str(tmp_path)]) == 2
    assert "no-such-shape" in capsys.readouterr().err
    assert _bench(["torus", "--set", "bogus=1", "--out", str(tmp_path)]) == 2
    assert _bench(["torus", "--seeds", "0", "--out", str(tmp_path)]) == 2
    assert not (tmp_path / "results.csv").exists()


# ----------------------------------------------------------------------------- the bench
def test_bench_writes_every_file_with_the_inputs_own_chi_and_repeats(local_runs, inputs):
    (rc1, out1), (rc2, out2) = local_runs
    assert rc1 == 0 and rc2 == 0
    for name in ("results.csv", "results.json", "summary.md"):
        assert (out1 / name).is_file()
    rows = _rows(out1)
    assert len(rows) == len(inputs) * 2
    assert [(r["path"], r["seed"]) for r in rows] == [(i, s) for i in inputs for s in "01"]
    doc = json.loads((out1 / "results.json").read_text())
    assert doc["complete"] and len(doc["jobs"]) == len(rows)

    converged = [r for r in rows if r["converged"] == "true"]
    assert converged, "no run converged: the χ check below would test nothing"
    for r in rows:
        assert r["status"] == "ok", r["reason"]
        png, ply = out1 / r["chart"], out1 / r["mesh"]
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert "property uchar state" in _ply_header(ply)
        if r["path"].endswith((".ply", ".off")):
            own = trimesh.load(r["path"], process=True)
            assert int(r["ref_euler"]) == own.euler_number
            assert int(r["vertices"]) == len(own.vertices)
        if r["converged"] == "true":
            assert r["euler"] == r["ref_euler"] and r["orientable"] == r["ref_orientable"]
            assert r["homeomorphic"] == "true"
            net = trimesh.load(ply, process=False)
            assert net.euler_number == int(r["ref_euler"])
            assert len(net.vertices) == int(r["units"])
    summary = (out1 / "summary.md").read_text()
    for name in ("sphere", "torus", "ico.ply", "ring.off"):
        assert f"| {name} |" in summary
    assert "homeomorphic in" in summary

    # the same seeds give the same table
    assert _table(_rows(out2)) == _table(rows)


def test_a_corrupt_file_fails_its_row_and_the_others_finish(meshes, tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "broken.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\n"
                                        b"element vertex 100\nproperty float x\nend_header\n\x01")
    (folder / "ico.ply").write_bytes((meshes / "ico.ply").read_bytes())
    (folder / "README.md").write_text("not an input")
    out = tmp_path / "out"
    rc = _bench([str(folder), "--seeds", "1", "--max-signals", MAX_SIGNALS, "--workers", "2",
                 "--out", str(out), "--quiet"])
    assert rc == 1
    rows = {r["input"]: r for r in _rows(out)}
    assert set(rows) == {"broken.ply", "ico.ply"}
    bad = rows["broken.ply"]
    assert bad["status"] == "failed" and "broken.ply" in bad["reason"]
    assert bad["chart"] == "" and bad["mesh"] == ""
    assert rows["ico.ply"]["status"] == "ok" and rows["ico.ply"]["reason"] == ""
    assert (out / rows["ico.ply"]["chart"]).is_file()
    summary = (out / "summary.md").read_text()
    assert "## Failed jobs" in summary and "broken.ply" in summary


def _dies_on_seed_1(job: Job) -> dict:
    """A stand-in for run_job whose worker process dies on seed 1."""
    if job.seed == 1:
        os._exit(3)
    time.sleep(0.2)
    res = bench.failed_result(job, "", status="ok")
    return res


def test_a_dying_worker_fails_only_its_own_job():
    jobs = bench.make_jobs(["torus"], [0, 1, 2, 3], [()], preset_name="default",
                           max_signals=10)
    got = {}
    bench.run_local(jobs, workers=2, fn=_dies_on_seed_1,
                    on_result=lambda res: got.__setitem__(res["row"]["seed"], res["row"]))
    assert sorted(got) == [0, 1, 2, 3]
    assert got[1]["status"] == "failed" and "died" in got[1]["reason"]
    assert all(got[s]["status"] == "ok" for s in (0, 2, 3))


def test_ctrl_c_keeps_the_finished_jobs(tmp_path):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    # each job runs its whole budget (a hold longer than it: no stop on convergence), so
    # the bench is still busy when the interrupt comes, however fast the runs converge
    proc = subprocess.Popen([PY, "-m", "soam_core.bench", "torus", "--seeds", "12",
                             "--max-signals", "600000", "--set", "convergence_hold=1000000000",
                             "--workers", "1", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                            # a test run started in the background by a non-interactive
                            # shell has SIGINT ignored, and a child inherits that: give the
                            # bench the default disposition, as a terminal's Ctrl-C finds it
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if (out / "results.csv").exists() and any(
                    r["status"] == "ok" for r in _rows(out)):
                break
            if proc.poll() is not None:
                break
            time.sleep(0.2)
        assert proc.poll() is None, "the bench ended before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err.decode()
    rows = _rows(out)
    assert len(rows) == 12
    done = [r for r in rows if r["status"] == "ok"]
    assert done and any(r["status"] == "cancelled" for r in rows)
    for r in done:
        assert (out / r["chart"]).is_file() and (out / r["mesh"]).is_file()
    assert "Interrupted" in (out / "summary.md").read_text()
    assert not json.loads((out / "results.json").read_text())["complete"]


def test_dask_gives_the_same_rows_as_the_local_pool(local_runs, inputs, tmp_path):
    distributed = pytest.importorskip("distributed")
    (_, out_local), _ = local_runs
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        out = tmp_path / "dask"
        rc = _bench([*inputs, "--seeds", "2", "--max-signals", MAX_SIGNALS,
                     "--scheduler", cluster.scheduler_address, "--out", str(out), "--quiet"])
    assert rc == 0
    assert _table(_rows(out)) == _table(_rows(out_local))
    assert len(list((out / "runs").glob("*.png"))) == len(_rows(out))


def test_dask_unreachable_scheduler_is_a_usage_error(tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed")
    monkeypatch.setattr(bench, "CONNECT_TIMEOUT", 2.0)
    rc = _bench(["torus", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path)])
    assert rc == 2
    assert "scheduler" in capsys.readouterr().err


class _Terminal:
    def __init__(self, tty: bool):
        self.text, self._tty = "", tty

    def isatty(self):
        return self._tty

    def write(self, s):
        self.text += s

    def flush(self):
        pass


@pytest.mark.parametrize("tty", [True, False])
def test_progress_shows_done_running_failed(tty):
    jobs = bench.make_jobs(["torus"], [0, 1], [()], preset_name="default", max_signals=10)
    term = _Terminal(tty)
    p = bench.Progress(2, term)
    p.tick(2)
    p.job_done(bench.failed_result(jobs[0], "boom")["row"])
    p.tick(1)
    p.close()
    assert "boom" in term.text and "1 failed" in term.text
    if tty:
        assert "\r" in term.text and "2 running" in term.text and "1/2 done" in term.text
    else:
        assert "\r" not in term.text and "[1/2]" in term.text
