"""Exports: PLY with a state property, OBJ; atomic writes."""

import os

import numpy as np
import pytest
import trimesh

from soam_core import load_input, run
from soam_core.export import ExportError, atomic_open, save_network


@pytest.fixture(scope="module")
def torus_result():
    return run(load_input("torus"), seed=1, max_signals=2_000_000)


def test_ply_round_trip_with_state(torus_result, tmp_path):
    r = torus_result
    path = tmp_path / "net.ply"
    r.save_network(path)
    m = trimesh.load(path, process=False)
    assert len(m.vertices) == r.snapshot.n_units
    assert len(m.faces) == len(r.triangles)
    state = m.metadata["_ply_raw"]["vertex"]["data"]["state"]
    np.testing.assert_array_equal(state, r.snapshot.states)
    # positions are in the input's own coordinates
    np.testing.assert_allclose(m.vertices, r.snapshot.original_positions(), atol=1e-9)
    assert m.is_winding_consistent and abs(m.euler_number) == abs(r.topology.euler)


def test_obj_and_curves(torus_result, tmp_path):
    torus_result.save_network(tmp_path / "net.obj")
    m = trimesh.load(tmp_path / "net.obj", process=False)
    assert len(m.faces) == len(torus_result.triangles)
    curve = run(load_input("helix"), seed=1, max_signals=500_000)
    curve.save_network(tmp_path / "c.obj")
    text = (tmp_path / "c.obj").read_text()
    assert text.count("\nl ") == len(curve.snapshot.edges) and "\nf " not in text
    curve.save_network(tmp_path / "c.ply")
    assert b"element edge" in (tmp_path / "c.ply").read_bytes()[:400]


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "x.ply"
    with pytest.raises(RuntimeError):
        with atomic_open(target) as fh:
            fh.write(b"partial")
            raise RuntimeError("disk full")
    assert not target.exists()
    assert os.listdir(tmp_path) == []
    # an existing file is kept intact by a failed rewrite
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        with atomic_open(target) as fh:
            fh.write(b"new")
            raise RuntimeError("boom")
    assert target.read_bytes() == b"old"


def test_unknown_export_format(tmp_path):
    with pytest.raises(ExportError, match="unknown format"):
        save_network(tmp_path / "x.stl", np.zeros((3, 3)), np.zeros((0, 2)), None,
                     np.zeros(3), 2)
