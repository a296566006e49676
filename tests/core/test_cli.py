"""The command line's success paths: ``soam run`` (exit 0/1, the verdict, the
report, --params, --preset, --sampling, --out OBJ), ``soam shapes`` and the
``soam bench`` options --strict, --sampling and a two-``--set`` sweep."""

import argparse
import json
import re

import numpy as np
import pytest
import trimesh

from soam_core import STATE_NAMES, SOAMParams, bench, preset
from soam_core.cli import main
from soam_core.params import ParameterError
from soam_core.sources import SHAPES

REPORT_KEYS = {
    "converged", "verified", "signals", "first_convergence", "seconds", "signals_per_second",
    "units", "edges", "triangles", "counts", "euler", "orientable", "components", "genus",
    "closed", "reference", "homeomorphic", "params", "r_min_used", "normal_lift_used",
    "diagnosis",
}


def _cli(args, capsys):
    rc = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return rc, out, err


@pytest.fixture(scope="module")
def sphere_run(tmp_path_factory):
    """``soam run sphere`` to convergence, with a report and an OBJ."""
    d = tmp_path_factory.mktemp("run")
    import contextlib
    import io

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(["run", "sphere", "--seed", "1", "--report", str(d / "r.json"),
                   "--out", str(d / "net.obj")])
    return rc, out.getvalue(), err.getvalue(), d


def test_converged_run_exits_0_with_its_verdict_and_report(sphere_run):
    rc, out, err, d = sphere_run
    assert rc == 0, err
    rep = json.loads((d / "r.json").read_text())
    assert REPORT_KEYS <= set(rep)
    assert rep["converged"] is True and rep["verified"] is True
    assert rep["homeomorphic"] is True and rep["diagnosis"] is None
    assert (rep["euler"], rep["orientable"], rep["components"], rep["genus"], rep["closed"]) \
        == (2, True, 1, 0, True)
    assert rep["reference"] == {"euler": 2, "orientable": True, "components": 1, "genus": 0,
                                "boundary_loops": 0, "classes": [[2, True, 0]]}
    assert set(rep["counts"]) == set(STATE_NAMES)
    assert rep["counts"]["patch"] == rep["units"] and sum(rep["counts"].values()) == rep["units"]
    assert rep["first_convergence"] == rep["signals"]
    assert rep["edges"] == 3 * (rep["units"] - 2) and rep["triangles"] == 2 * (rep["units"] - 2)
    assert rep["params"] == preset("default").to_dict()
    assert rep["r_min_used"] == 0.5
    assert rep["output"] == str(d / "net.obj")
    assert out.splitlines() == [
        f"sphere: converged after {rep['signals']:,} signals, {rep['units']} units, χ = 2, "
        "orientable, genus 0, homeomorphic to the input: yes"]


def test_out_obj_holds_the_oriented_surface(sphere_run):
    _, _, _, d = sphere_run
    rep = json.loads((d / "r.json").read_text())
    text = (d / "net.obj").read_text()
    assert len(re.findall(r"^v ", text, re.M)) == rep["units"]
    assert len(re.findall(r"^f ", text, re.M)) == rep["triangles"]
    m = trimesh.load(d / "net.obj", process=False)
    assert m.is_winding_consistent and m.euler_number == 2 and m.is_watertight


def test_budget_spent_exits_1_with_a_transient_diagnosis(tmp_path, capsys):
    rc, out, err = _cli(["run", "torus", "--max-signals", "20000", "--report",
                         tmp_path / "r.json"], capsys)
    assert rc == 1, err
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["converged"] is False and rep["homeomorphic"] is False
    lines = out.splitlines()
    assert lines[0].startswith(f"torus: NOT converged after {rep['signals']:,} signals")
    # one batch of a growing network: nothing has persisted yet, it is still changing
    d = rep["diagnosis"]
    assert d["symptom"] == "transient"
    assert d["where"]["units"] == rep["units"] - rep["counts"]["patch"] > 0
    assert lines[1].startswith(f"  diagnosis: {d['explanation']} ({d['where']['units']} units")
    assert "remedy" not in d and len(lines) == 2


def test_params_file_and_a_report_as_params_file(tmp_path, capsys):
    f = tmp_path / "p.json"
    f.write_text(json.dumps({"R": 20, "T_age": 40, "face_completion": False}))
    rc, _, err = _cli(["run", "sphere", "--params", f, "--max-signals", "3000", "--report",
                       tmp_path / "r.json"], capsys)
    assert rc == 1, err
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["params"] == preset("default").replace(R=20.0, T_age=40).to_dict()
    # a report is a valid params file (its "params"), and "preset" names the base
    rc, _, err = _cli(["run", "sphere", "--params", tmp_path / "r.json", "--max-signals",
                       "3000", "--report", tmp_path / "r2.json"], capsys)
    assert rc == 1, err
    assert json.loads((tmp_path / "r2.json").read_text())["params"] == rep["params"]
    f.write_text(json.dumps({"preset": "paper", "R": 30}))
    rc, _, err = _cli(["run", "sphere", "--params", f, "--max-signals", "3000", "--report",
                       tmp_path / "r3.json", "--set", "T_age=50"], capsys)
    assert json.loads((tmp_path / "r3.json").read_text())["params"] == \
        preset("paper").replace(R=30.0, T_age=50).to_dict()


@pytest.mark.parametrize("content, fragment", [
    (None, "no such file"),
    ('{"face_completion": 1}', "face_completion = 1 is not a boolean"),
    ('{"boundary_stable": 1}', "boundary_stable = 1 is not a boolean"),
    ('{"boundary_stable": "yes"}', "boundary_stable = 'yes' is not one of 'auto', False, True"),
    ('{"R": true}', "R = True is not a number"),
    ('{"R": 20,\n "T_age": }', "line 2"),
    ('[1, 2]', "expected a JSON object"),
    ('{"params": 3}', "must be a JSON object"),
    ('{"preset": "fast"}', "unknown preset"),
    ('{"nonsense": 1}', "unknown parameter"),
])
def test_bad_params_file_is_one_line_naming_the_file(content, fragment, tmp_path, capsys):
    f = tmp_path / "missing.json"
    if content is not None:
        f.write_text(content)
    rc, out, err = _cli(["run", "sphere", "--params", f, "--max-signals", "1000"], capsys)
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert str(f) in lines[0] and fragment in lines[0], lines[0]


def test_switches_are_booleans():
    assert SOAMParams(face_completion=True).face_completion is True
    assert SOAMParams(boundary_stable=np.bool_(True)).boundary_stable is True
    assert type(SOAMParams(boundary_stable=np.bool_(True)).boundary_stable) is bool
    for name in ("face_completion", "boundary_stable", "adapt_connected", "adapt_half_disk"):
        for bad in (1, 0, 1.0, "true", np.int64(1)):
            with pytest.raises(ParameterError, match=f"{name} = .* is not"):
                SOAMParams(**{name: bad})
    assert SOAMParams(boundary_stable="auto").boundary_stable == "auto"
    p = SOAMParams.from_dict({"face_completion": True, "adapt_connected": False})
    assert p.face_completion is True and p.adapt_connected is False


@pytest.mark.parametrize("name", ["jsoam", "paper"])
def test_preset_reaches_the_run(name, tmp_path, capsys):
    rc, _, err = _cli(["run", "sphere", "--preset", name, "--max-signals", "3000", "--report",
                       tmp_path / "r.json"], capsys)
    assert rc == 1, err
    assert json.loads((tmp_path / "r.json").read_text())["params"] == preset(name).to_dict()


def test_jsoam_preset_converges_on_the_sphere(tmp_path, capsys):
    """The lab's defaults (face completion on, recovery on disk/patch only, r_min 4)."""
    rc, out, err = _cli(["run", "sphere", "--preset", "jsoam", "--seed", "1", "--report",
                         tmp_path / "r.json"], capsys)
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["params"]["face_completion"] is True
    assert rc == 0 and rep["homeomorphic"] is True, out
    assert rep["r_min_used"] == 4.0


def test_sampling_surface_draws_points_between_the_vertices(data_dir, tmp_path, capsys):
    mesh = str(data_dir / "torus.ply")
    reps = {}
    for sampling in ("vertices", "surface"):
        rc, out, err = _cli(["run", mesh, "--sampling", sampling, "--max-signals", "4000",
                             "--report", tmp_path / f"{sampling}.json"], capsys)
        assert rc == 1, err
        reps[sampling] = json.loads((tmp_path / f"{sampling}.json").read_text())
    assert reps["surface"]["input"]["sampling"] == "surface"
    assert reps["vertices"]["input"]["sampling"] == "vertices"
    assert reps["surface"]["input"]["spacing"] is None
    assert reps["vertices"]["input"]["spacing"] > 0
    assert reps["surface"]["reference"] == reps["vertices"]["reference"] == \
        {"euler": 0, "orientable": True, "components": 1, "genus": 1, "boundary_loops": 0,
         "classes": [[0, True, 0]]}


def test_dim_1_on_a_curve(tmp_path, capsys):
    rc, out, err = _cli(["run", "helix", "--dim", "1", "--seed", "1", "--report",
                         tmp_path / "r.json"], capsys)
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rc == 0 and rep["params"]["dim"] == 1 and rep["triangles"] == 0
    assert rep["edges"] == rep["units"] and rep["genus"] is None
    assert out.startswith("helix: converged") and "genus -" in out


def test_a_sweep_is_refused_by_run(capsys):
    rc, _, err = _cli(["run", "sphere", "--set", "R=20,30"], capsys)
    assert rc == 2 and "soam bench" in err and len(err.strip().splitlines()) == 1


def test_shapes_lists_every_built_in_shape(capsys):
    rc, out, _ = _cli(["shapes"], capsys)
    assert rc == 0
    lines = out.splitlines()
    assert len(lines) == len(SHAPES)
    for line, (name, spec) in zip(lines, SHAPES.items()):
        kind = "curve" if spec.dim == 1 else (
            "open surface" if any(len(x) > 2 and x[2] for x in spec.reference) else "surface")
        assert re.fullmatch(rf"{name} +{kind} +R\^{spec.ambient} +{re.escape(spec.description)}",
                            line), line
    assert "moebius" in SHAPES and "open surface" in lines[list(SHAPES).index("moebius")]


# ------------------------------------------------------------------ soam bench options
@pytest.fixture
def inline_bench(monkeypatch):
    """``soam bench`` with its jobs run in this process, one after the other (the
    pool itself is tested in test_bench.py); records the jobs it was given."""
    seen = []

    def run_local(jobs, *, workers, on_result, on_tick=None, fn=bench.run_job):
        for job in jobs:
            seen.append(job)
            on_result(fn(job))

    monkeypatch.setattr(bench, "run_local", run_local)

    def go(argv):
        p = argparse.ArgumentParser()
        bench.add_arguments(p)
        return bench.main(p.parse_args([str(a) for a in argv] + ["--quiet"]))
    go.jobs = seen
    return go


def _rows(out):
    import csv

    with open(out / "results.csv", newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def test_bench_strict_fails_on_a_run_that_did_not_converge(inline_bench, tmp_path, capsys):
    args = ["helix", "--seeds", "1", "--max-signals", "3000"]
    assert inline_bench(args + ["--out", tmp_path / "a"]) == 0
    assert _rows(tmp_path / "a")[0]["converged"] == "false"
    assert inline_bench(args + ["--out", tmp_path / "b", "--strict"]) == 1
    # converged and homeomorphic: strict passes
    assert inline_bench(["helix", "--seeds", "1", "--max-signals", "200000", "--strict",
                         "--out", tmp_path / "c"]) == 0
    assert _rows(tmp_path / "c")[0]["homeomorphic"] == "true"


def test_bench_sampling_surface_reaches_the_jobs(inline_bench, tmp_path, data_dir):
    mesh = str(data_dir / "torus.ply")
    tables = {}
    for sampling in ("vertices", "surface"):
        out = tmp_path / sampling
        assert inline_bench([mesh, "--seeds", "1", "--max-signals", "4000", "--sampling",
                             sampling, "--out", out]) == 0
        assert json.loads((out / "results.json").read_text())["sampling"] == sampling
        tables[sampling] = [(r["units"], r["edges"], r["signals"]) for r in _rows(out)]
    assert [j.sampling for j in inline_bench.jobs] == ["vertices", "surface"]
    assert tables["vertices"] != tables["surface"]  # other signals, another network


def test_bench_two_sets_sweep_their_product(inline_bench, tmp_path):
    out = tmp_path / "sweep"
    assert inline_bench(["helix", "--seeds", "2", "--max-signals", "2000", "--set",
                         "T_age=20,40", "--set", "face_completion=false,true",
                         "--out", out]) == 0
    rows = _rows(out)
    assert len(rows) == 2 * 2 * 2
    got = sorted((r["T_age"], r["face_completion"], r["seed"]) for r in rows)
    assert got == sorted((t, f, s) for t in ("20", "40") for f in ("false", "true")
                         for s in ("0", "1"))
    doc = json.loads((out / "results.json").read_text())
    for job in doc["jobs"]:
        used = job["params_used"]
        assert (used["T_age"], used["face_completion"]) == \
            (job["overrides"]["T_age"], job["overrides"]["face_completion"])
