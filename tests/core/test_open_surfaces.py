"""Surfaces with boundary as inputs: recognised, run with BOUNDARY units as an
end state, and certified by χ, orientability and boundary loops.

The open meshes are development meshes from ``tests/data`` cut by a plane;
their χ and loops are counted from the cut faces (``euler_and_loops``), not
typed in.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from soam_core import bench
from soam_core.cli import main as soam
from soam_core.io import load_input
from soam_core.params import PRESETS, SOAMParams, preset
from soam_core.runner import make_model, run
from soam_core.sources import SHAPES, make_shape

from open_meshes import cut_mesh, euler_and_loops

OPEN_SHAPES = {"hemisphere": (1, True, 1), "cylinder": (0, True, 2),
               "annulus": (0, True, 2), "moebius": (0, False, 1)}


@pytest.fixture(scope="module")
def cut_torus(tmp_path_factory):
    m = trimesh.load(Path(__file__).parents[1] / "data" / "torus.ply", process=False)
    V, F = cut_mesh(np.asarray(m.vertices), np.asarray(m.faces), (0, 0, 1))
    path = tmp_path_factory.mktemp("cut") / "torus_cut.ply"
    trimesh.Trimesh(V, F, process=False).export(path)
    return path, euler_and_loops(F)


def test_a_cut_mesh_is_recognised_as_open(cut_torus, data_dir):
    path, (chi, loops) = cut_torus
    src = load_input(str(path))
    assert src.has_boundary and loops > 0
    ref = src.reference
    assert (ref.euler, ref.boundary_loops) == (chi, loops)
    assert ref.n_components == 1 and ref.manifold and not ref.closed
    closed = load_input(str(data_dir / "torus.ply"))
    assert not closed.has_boundary and closed.reference.boundary_loops == 0


@pytest.mark.parametrize("name", sorted(OPEN_SHAPES))
def test_open_shapes_know_their_class_and_sample_afresh(name):
    src = make_shape(name)
    assert src.has_boundary
    assert [c.key() for c in src.reference.components] == [OPEN_SHAPES[name]]
    rng = np.random.default_rng(3)
    a, _ = src.sample(2000, rng)
    b, _ = src.sample(2000, rng)
    assert a.shape == (2000, 3) and not np.allclose(a, b)


def test_hemisphere_is_sampled_by_area():
    # Archimedes: on a sphere, area is uniform in the height z
    src = make_shape("hemisphere")
    X, _ = src.sample(200_000, np.random.default_rng(0))
    z = X[:, 2] / X[:, 2].max()
    hist, _ = np.histogram(z, bins=10, range=(0, 1))
    assert np.abs(hist / hist.mean() - 1).max() < 0.03


def test_moebius_strip_is_sampled_by_area():
    # the strip's area element is |1 + v cos(u/2)| to first order: near-uniform in
    # the angle u round the circle, and its points lie on the strip
    src = make_shape("moebius")
    X, _ = src.sample(100_000, np.random.default_rng(1))
    P = X / src.scale + src.offset
    u = np.arctan2(P[:, 1], P[:, 0])
    hist, _ = np.histogram(u, bins=8, range=(-np.pi, np.pi))
    assert np.abs(hist / hist.mean() - 1).max() < 0.03
    w = np.hypot(P[:, 0], P[:, 1]) - 1.0  # = v cos(u/2), and z = v sin(u/2)
    v = np.hypot(w, P[:, 2])
    assert v.max() <= 0.35 + 1e-9 and v.max() > 0.34


def test_shapes_command_lists_the_open_shapes(capsys):
    assert soam(["shapes"]) == 0
    out = capsys.readouterr().out
    for name in OPEN_SHAPES:
        line = next(x for x in out.splitlines() if x.startswith(name + " "))
        assert "open surface" in line
    assert "open" not in next(x for x in out.splitlines() if x.startswith("torus "))


def test_auto_boundary_stable_follows_the_input(cut_torus, data_dir):
    path, _ = cut_torus
    for name in ("default", "paper", "jsoam"):
        p = preset(name)
        assert p.boundary_stable == "auto"
        assert p.boundary_stable_for(False) is False and p.boundary_stable_for(True) is True
        assert p.replace(boundary_stable=False).boundary_stable_for(True) is False
        assert make_model(load_input(str(path)), p).boundary_stable_ is True
        assert make_model(load_input(str(data_dir / "torus.ply")), p).boundary_stable_ is False
    # a point cloud is taken as closed unless told
    pts = load_input(str(path)).points
    from soam_core.sources import PointSetSource

    cloud = PointSetSource(pts)
    assert make_model(cloud, SOAMParams()).boundary_stable_ is False
    assert make_model(cloud, SOAMParams(), has_boundary=True).boundary_stable_ is True
    info = SOAMParams.field_info()["boundary_stable"]
    assert info["default"] == "auto" and "auto" in info["choices"]


@pytest.mark.parametrize("name", ["paper", "jsoam", "default"])
def test_presets_run_closed_inputs_exactly_as_with_false(name, data_dir):
    src = load_input(str(data_dir / "torus.ply"))
    p = PRESETS[name].replace(dim=2)
    a = run(src, p, seed=1, max_signals=60_000).snapshot
    b = run(src, p.replace(boundary_stable=False), seed=1, max_signals=60_000).snapshot
    assert not a.boundary_stable and a.signals == b.signals
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.edges, b.edges)
    assert np.array_equal(a.states, b.states)


def test_moebius_strip_converges_and_is_certified_non_orientable():
    src = make_shape("moebius")
    r = run(src, SOAMParams(), seed=0, max_signals=400_000)
    assert r.snapshot.boundary_stable
    assert r.converged, r.verdict()
    # count the result's χ and loops from its own triangles, independently
    chi, loops = euler_and_loops(r.triangles)
    assert (chi, loops) == (r.topology.euler, r.topology.boundary_loops)
    assert not r.topology.orientable
    assert r.homeomorphic is ((chi, loops) == (0, 1))
    rep = r.report()
    assert rep["reference"]["boundary_loops"] == 1 and rep["boundary_stable"] is True
    assert "non-orientable" in r.verdict() and "boundary loop" in r.verdict()


def test_a_result_with_extra_holes_is_not_homeomorphic():
    # without the short-loop rule the hemisphere often ends with holes (each one an
    # extra boundary loop); whatever this run ends with, the certificate must say yes
    # exactly for one disk
    r = run(make_shape("hemisphere"), SOAMParams(hole_loop=0), seed=0, max_signals=300_000)
    chi, loops = euler_and_loops(r.triangles)
    assert (chi, loops) == (r.topology.euler, r.topology.boundary_loops)
    disk = r.topology.n_components == 1 and (chi, loops) == (1, 1) and r.topology.manifold
    assert r.homeomorphic is (r.converged and disk)
    if r.converged and not disk:
        assert "homeomorphic to the input: NO" in r.verdict()
        assert "input χ = 1, orientable, 1 boundary loop" in r.verdict()


def test_open_option_on_a_point_cloud(tmp_path, capsys):
    X, _ = make_shape("annulus").sample(3000, np.random.default_rng(0))
    path = tmp_path / "annulus.xyz"
    np.savetxt(path, X)
    reports = {}
    for flag in ([], ["--open"]):
        rep = tmp_path / f"r{len(flag)}.json"
        soam(["run", str(path), "--max-signals", "150000", "--report", str(rep), *flag])
        reports[bool(flag)] = json.loads(rep.read_text())
    assert reports[True]["boundary_stable"] is True
    assert reports[False]["boundary_stable"] is False
    assert reports[True]["input"]["has_boundary"] is False  # the cloud itself knows nothing


def test_bench_rows_and_summary_count_loops(cut_torus, tmp_path):
    path, (chi, loops) = cut_torus
    p = argparse.ArgumentParser()
    bench.add_arguments(p)
    out = tmp_path / "b"
    rc = bench.main(p.parse_args([str(path), "moebius", "--seeds", "1", "--max-signals",
                                  "200000", "--workers", "1", "--out", str(out), "--quiet"]))
    assert rc == 0
    with open(out / "results.csv", newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["ref_boundary_loops"]) for r in rows] == [loops, 1]
    assert int(rows[0]["ref_euler"]) == chi
    for r in rows:
        net = trimesh.load(out / r["mesh"], process=False)
        if len(net.faces):
            assert (int(r["euler"]), int(r["boundary_loops"])) == euler_and_loops(net.faces)
        same = (r["euler"], r["boundary_loops"], r["orientable"]) == (
            r["ref_euler"], r["ref_boundary_loops"], r["ref_orientable"])
        assert r["homeomorphic"] == ("true" if r["converged"] == "true" and same else "false")
    summary = (out / "summary.md").read_text()
    assert "| input | vertices | genus | χ | loops |" in summary
    genus = (2 - chi - loops) // 2
    assert (f"| torus_cut.ply | {len(load_input(str(path)).points):,} | {genus} | {chi} | "
            f"{loops} |") in summary
    wrong = [r for r in rows if r["converged"] == "true" and r["homeomorphic"] == "false"]
    assert ("## Converged but not homeomorphic" in summary) == bool(wrong)


def test_diagnosis_does_not_call_an_open_surfaces_border_a_hole():
    import dataclasses

    from soam_core.runner import diagnose
    from soam_core.states import UnitState

    # a hold longer than the budget: the run cannot converge, whatever its state
    r = run(make_shape("hemisphere"), SOAMParams(convergence_hold=10**8), seed=0,
            max_signals=400_000)
    s = r.snapshot
    n_boundary = int(s.counts[UnitState.BOUNDARY])
    assert not r.converged and s.boundary_stable and n_boundary > 0
    assert "boundary" not in r.diagnosis["persistent_states"]
    closed_view = diagnose(dataclasses.replace(s, boundary_stable=False), r.history)
    assert closed_view["persistent_states"].get("boundary") == n_boundary
    assert closed_view["unstable_units"] == r.diagnosis["unstable_units"] + n_boundary


def test_bench_open_option_reaches_the_run(tmp_path):
    X, _ = make_shape("annulus").sample(2000, np.random.default_rng(0))
    path = tmp_path / "annulus.xyz"
    np.savetxt(path, X)
    p = argparse.ArgumentParser()
    bench.add_arguments(p)
    used = {}
    for flag in ([], ["--open"]):
        out = tmp_path / f"b{len(flag)}"
        assert bench.main(p.parse_args([str(path), "--seeds", "1", "--max-signals", "50000",
                                        "--workers", "1", "--out", str(out), "--quiet",
                                        *flag])) == 0
        doc = json.loads((out / "results.json").read_text())
        used[bool(flag)] = doc["jobs"][0]["boundary_stable"]
        assert doc["open"] is bool(flag)
    assert used == {False: False, True: True}


def _disk_with_quad_hole():
    """A 4 × 4 grid of squares, each split by a diagonal, with the middle
    square's diagonal removed: a disk whose border has 16 edges, pierced by a
    hole of 4 edges (the quad of the paper's Fig. 5)."""
    n = 5
    idx = lambda i, j: i * n + j  # noqa: E731
    E = set()
    for i in range(n):
        for j in range(n):
            if i + 1 < n:
                E.add((idx(i, j), idx(i + 1, j)))
            if j + 1 < n:
                E.add((idx(i, j), idx(i, j + 1)))
            if i + 1 < n and j + 1 < n and (i, j) != (1, 1):
                E.add((idx(i, j), idx(i + 1, j + 1)))
    return n * n, np.array(sorted(E)), [idx(1, 1), idx(2, 1), idx(1, 2), idx(2, 2)]


def test_short_boundary_loops_are_the_holes_not_the_border():
    from soam_core.topology import short_boundary_loops

    n, E, quad = _disk_with_quad_hole()
    flags = short_boundary_loops(n, E, 6)
    assert sorted(np.nonzero(flags)[0].tolist()) == sorted(quad)
    assert not short_boundary_loops(n, E, 3).any()  # a loop of 4 is longer than 3
    assert short_boundary_loops(n, E, 16).sum() == 16 + 4  # now the border too


def test_a_small_hole_on_an_open_input_keeps_the_run_going_until_it_closes():
    """hemisphere, seed 1: without the rule the run stops on a network with small
    holes (a disk with holes: one with the defaults, two before quad flips and the bridge
    guard, and with the paper's η_stable rule; not homeomorphic); with it (hole_loop = 6,
    the default) the holes' units refine and the run ends as one disk."""
    src = make_shape("hemisphere")
    r0 = run(src, SOAMParams(hole_loop=0), seed=1, max_signals=3_000_000)
    assert r0.converged and not r0.homeomorphic
    loops = r0.topology.boundary_loops
    assert loops >= 2 and r0.topology.euler == 2 - loops  # a disk with loops - 1 holes
    r = run(src, SOAMParams(), seed=1, max_signals=3_000_000)
    assert r.converged and r.homeomorphic, r.verdict()
    assert (r.topology.euler, r.topology.boundary_loops) == (1, 1)
    assert r.snapshot.signals > r0.snapshot.signals
