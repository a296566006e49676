"""Exports: PLY with a state property, OBJ; atomic writes."""

import os

import numpy as np
import pytest
import trimesh

from soam_core import load_input, preset, run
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
    assert r.converged and r.topology.euler == 0  # the torus, reconstructed
    assert m.is_winding_consistent and m.is_watertight and m.euler_number == 0


_PLY_TYPES = {"double": "<f8", "float": "<f4", "uchar": "u1", "int": "<i4"}


def read_ply(path):
    """The elements of a binary little-endian PLY as numpy arrays (a list
    property is read as 3 values: triangles)."""
    data = path.read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    elements = []
    for line in data[:end].decode("ascii").splitlines():
        w = line.split()
        if w[0] == "format":
            assert w[1] == "binary_little_endian"
        elif w[0] == "element":
            elements.append((w[1], int(w[2]), []))
        elif w[0] == "property" and w[1] == "list":
            elements[-1][2].append(("n", _PLY_TYPES[w[2]]))
            elements[-1][2].append((w[4], _PLY_TYPES[w[3]], (3,)))
        elif w[0] == "property":
            elements[-1][2].append((w[2], _PLY_TYPES[w[1]]))
    out, at = {}, end
    for name, n, fields in elements:
        dt = np.dtype(fields)
        out[name] = np.frombuffer(data, dtype=dt, count=n, offset=at)
        at += n * dt.itemsize
    assert at == len(data)  # nothing left over
    return out


def test_obj_and_curves(torus_result, tmp_path):
    torus_result.save_network(tmp_path / "net.obj")
    m = trimesh.load(tmp_path / "net.obj", process=False)
    assert len(m.faces) == len(torus_result.triangles)
    curve = run(load_input("helix"), preset("default").replace(dim=1), seed=1,
                max_signals=500_000)
    curve.save_network(tmp_path / "c.obj")
    text = (tmp_path / "c.obj").read_text()
    assert text.count("\nl ") == len(curve.snapshot.edges) and "\nf " not in text
    assert curve.converged
    curve.save_network(tmp_path / "c.ply")
    ply = read_ply(tmp_path / "c.ply")
    assert "face" not in ply
    snap = curve.snapshot
    v = ply["vertex"]
    np.testing.assert_allclose(np.c_[v["x"], v["y"], v["z"]], snap.original_positions(),
                               atol=1e-12)
    np.testing.assert_array_equal(v["state"], snap.states)
    np.testing.assert_array_equal(v["firing"], snap.firing)
    np.testing.assert_array_equal(v["threshold"], snap.thresholds)
    np.testing.assert_array_equal(np.c_[ply["edge"]["vertex1"], ply["edge"]["vertex2"]],
                                  snap.edges)
    deg = np.bincount(snap.edges.ravel(), minlength=snap.n_units)
    assert np.all(deg == 2)  # a closed curve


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
