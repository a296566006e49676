"""Bad inputs get one clear line naming the file and the problem, and exit status 2."""

import os
import subprocess
import sys

import numpy as np
import pytest

from soam_core import InputError, load_input
from soam_core.cli import main


def _cli(args, capsys):
    rc = main(args)
    out, err = capsys.readouterr()
    return rc, out, err


def write(path, text):
    path.write_text(text)
    return str(path)


@pytest.mark.parametrize("case", [
    "missing", "folder", "unknown_ext", "empty", "too_few", "nan", "identical", "bad_number",
    "ragged", "one_coordinate", "corrupt_ply", "corrupt_obj", "npy_1d", "npy_text",
    "dim_does_not_fit", "unknown_shape",
])
def test_bad_input_reports_file_and_problem(case, tmp_path, capsys):
    p = tmp_path
    expected = {
        "missing": (str(p / "nope.ply"), "no such file"),
        "folder": (str(p), "folder"),
        "unknown_ext": (write(p / "a.dat", "1 2 3\n"), "unknown format"),
        "empty": (write(p / "e.xyz", ""), "empty"),
        "too_few": (write(p / "few.xyz", "0 0 0\n1 0 0\n"), "too few points"),
        "nan": (write(p / "nan.xyz", "0 0 0\n1 0 0\nnan 1 0\n0 1 1\n1 1 1\n"), "line 3"),
        "identical": (write(p / "same.csv", "1,2,3\n" * 10), "identical"),
        "bad_number": (write(p / "bad.txt", "0 0 0\n1 0 0\n0 1 x\n"), "line 3: 'x'"),
        "ragged": (write(p / "rag.xyz", "0 0 0\n1 0 0\n0 1\n"), "line 3"),
        "one_coordinate": (write(p / "one.xyz", "1\n2\n3\n4\n5\n"), "at least 2 coordinates"),
        "corrupt_ply": (write(p / "c.ply", "ply\nformat ascii 1.0\nelement vertex 5\n"
                              "property float x\nend_header\n1\n2\n"), "c.ply"),
        "corrupt_obj": (write(p / "c.obj", "v 1 2\nf 1 2 9\n"), "c.obj"),
        "npy_1d": (None, "shape"),
        "npy_text": (None, "not numeric"),
        "dim_does_not_fit": (None, "does not fit"),
        "unknown_shape": ("doughnut", "no such file"),
    }
    spec, fragment = expected[case]
    extra = []
    if case == "npy_1d":
        spec = str(p / "v.npy")
        np.save(spec, np.arange(10.0))
    if case == "npy_text":
        spec = str(p / "s.npy")
        np.save(spec, np.array([["a", "b"], ["c", "d"]] * 3))
    if case == "dim_does_not_fit":
        spec = write(p / "plane.xyz", "\n".join(f"{x} {y}" for x in range(4) for y in range(4)))
        extra = ["--dim", "2"]
    rc, out, err = _cli(["run", spec, "--max-signals", "1000"] + extra, capsys)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert fragment in lines[0], lines[0]
    if case not in ("unknown_shape",):
        assert os.path.basename(spec.rstrip("/")) in lines[0]


def test_bad_parameter_value_is_one_line(capsys):
    rc, _, err = _cli(["run", "sphere", "--set", "eta_b=2"], capsys)
    assert rc == 2 and "eta_b" in err and len(err.strip().splitlines()) == 1
    rc, _, err = _cli(["run", "sphere", "--set", "nonsense=1"], capsys)
    assert rc == 2 and "unknown parameter" in err


def test_bad_usage_exits_2():
    r = subprocess.run([sys.executable, "-m", "soam_core", "run"], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_failed_export_leaves_no_file_and_keeps_report(tmp_path, capsys):
    out = tmp_path / "missing_dir" / "net.ply"
    rc, _, err = _cli(["run", "torus", "--out", str(out), "--max-signals", "20000"], capsys)
    assert rc == 2 and "missing_dir" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_load_input_kinds(tmp_path, data_dir):
    pts = np.random.default_rng(0).normal(size=(200, 3))
    np.save(tmp_path / "c.npy", pts)
    np.savetxt(tmp_path / "c.csv", pts, delimiter=",", header="x,y,z", comments="")
    np.savetxt(tmp_path / "c.xyz", pts)
    for name in ("c.npy", "c.csv", "c.xyz"):
        s = load_input(str(tmp_path / name))
        assert s.n_points == 200 and s.reference is None
        # rescaled as in the paper: the bounding box's major side is 256, its corner at 0
        side = (pts.max(0) - pts.min(0)).max()
        assert s.scale == pytest.approx(256 / side, rel=1e-9)
        np.testing.assert_allclose(s.offset, pts.min(0), atol=1e-9)
        np.testing.assert_allclose(s.points, (pts - pts.min(0)) * 256 / side, atol=1e-6)
        assert (s.points.max(0) - s.points.min(0)).max() == pytest.approx(256, abs=1e-6)
        np.testing.assert_allclose(s.points.min(0), 0, atol=1e-6)
        # sample() draws the points themselves, seeded
        X, L = s.sample(10, np.random.default_rng(0))
        idx = np.random.default_rng(0).integers(0, 200, size=10)
        np.testing.assert_array_equal(X, s.points[idx])
        assert np.all(np.isinf(L))
    m = load_input(str(data_dir / "torus.ply"))
    assert m.reference.euler == 0 and m.reference.orientable and m.reference.genus == 1
    surf = load_input(str(data_dir / "torus.ply"), sampling="surface")
    assert surf.spacing is None
    with pytest.raises(InputError):
        load_input(str(tmp_path / "c.npy"), sampling="surface")


@pytest.mark.parametrize("fmt", ["obj", "off", "stl"])
def test_mesh_formats_give_the_reference(fmt, tmp_path, data_dir):
    import trimesh

    mesh = trimesh.load(data_dir / "torus.ply")
    path = tmp_path / f"t.{fmt}"
    mesh.export(path)
    src = load_input(str(path))
    assert src.reference.euler == 0 and src.reference.genus == 1


def _sphere_cloud(n, seed=0):
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_jitter_moves_samples_in_their_tangent_plane():
    from soam_core.sources import PointSetSource

    src = PointSetSource(_sphere_cloud(4000), name="sphere")
    c = -src.offset * src.scale  # the unit sphere in working coordinates
    rad = src.scale
    X0, _, S0, _ = src.sample_full(5000, np.random.default_rng(3))
    X1, _, S1, _ = src.sample_full(5000, np.random.default_rng(3), jitter=1.0)
    # the same samples; jittered signals carry no spacing (they are fresh points of
    # each sample's disk, so r_min_local does not bound them)
    assert (S0 > 0).all() and (S1 == 0).all()
    off = X1 - X0
    r0 = np.linalg.norm(X0 - c, axis=1)
    assert np.allclose(r0, rad)
    # within the disk of radius c_j * local spacing, and not a no-op
    assert np.all(np.linalg.norm(off, axis=1) <= S0 * (1 + 1e-9))
    assert np.median(np.linalg.norm(off, axis=1)) > 0.5 * np.median(S0)
    # tangent: the offset is nearly orthogonal to the sphere's normal at the sample
    nrm = (X0 - c) / r0[:, None]
    cos = np.abs((off * nrm).sum(1)) / np.maximum(np.linalg.norm(off, axis=1), 1e-12)
    assert np.median(cos) < 0.05
    # so the jittered signal stays near the surface: far closer than the offset
    dev = np.abs(np.linalg.norm(X1 - c, axis=1) - rad)
    assert np.median(dev) < 0.1 * np.median(np.linalg.norm(off, axis=1))


def test_jitter_on_a_curve_follows_the_curve():
    from soam_core.sources import PointSetSource

    t = np.random.default_rng(1).uniform(0, 2 * np.pi, 2000)
    circle = np.c_[np.cos(t), np.sin(t)]
    src = PointSetSource(circle, name="circle", dim_hint=1)
    X0, _, S, _ = src.sample_full(3000, np.random.default_rng(2))
    X1, _, _, _ = src.sample_full(3000, np.random.default_rng(2), jitter=1.0)
    off = X1 - X0
    c = -src.offset * src.scale
    radial = (X0 - c) / np.linalg.norm(X0 - c, axis=1, keepdims=True)
    cos = np.abs((off * radial).sum(1)) / np.maximum(np.linalg.norm(off, axis=1), 1e-12)
    assert np.median(cos) < 0.05
    assert np.all(np.linalg.norm(off, axis=1) <= S * (1 + 1e-9))


def test_mesh_vertices_are_drawn_as_they_are_whatever_the_jitter(data_dir):
    m = load_input(str(data_dir / "torus.ply"))
    X0, *_ = m.sample_full(1000, np.random.default_rng(5))
    X1, *_ = m.sample_full(1000, np.random.default_rng(5), jitter=1.0)
    np.testing.assert_array_equal(X0, X1)
    assert set(map(tuple, X0)) <= set(map(tuple, m.points))


def test_same_seed_same_jittered_run():
    from soam_core import run
    from soam_core.params import preset
    from soam_core.sources import PointSetSource

    src = PointSetSource(_sphere_cloud(3000), name="sphere")
    a = run(src, preset("default"), seed=7, max_signals=60_000)
    b = run(src, preset("default"), seed=7, max_signals=60_000)
    np.testing.assert_array_equal(a.snapshot.positions, b.snapshot.positions)
    assert a.report()["params"]["sample_jitter"] == 1.0


def test_fit_uses_the_parameters_set_after_a_reset():
    from soam_core import SOAM
    from soam_core.params import preset

    X = _sphere_cloud(2000)
    m = SOAM(preset("default"), random_state=0).fit(X, max_signals=20_000)
    assert m.params_.sample_jitter == 1.0
    m.reset()
    m.set_params(params=preset("paper"))
    assert m.params_.sample_jitter == 0.0
    m.fit(X, max_signals=20_000)
    assert m.params_ == preset("paper")


# --- a PLY point cloud with its own normals (nx, ny, nz) -------------------------------

def _write_ply_cloud(path, P, N=None):
    props = ["x", "y", "z"] + (["nx", "ny", "nz"] if N is not None else [])
    rows = P if N is None else np.hstack([P, N])
    head = ["ply", "format ascii 1.0", f"element vertex {len(P)}",
            *[f"property double {p}" for p in props], "end_header"]
    path.write_text("\n".join(head + [" ".join(repr(float(v)) for v in r) for r in rows]) + "\n")
    return str(path)


def test_a_ply_cloud_keeps_the_normals_it_comes_with(tmp_path, data_dir):
    """A scan's normals (nx, ny, nz in the PLY) are used as they are, each with its own
    point: thing_697224's vertices as a cloud with its mesh's normals converge to its
    torus, which its estimated normals do not (cloud_ablation, README)."""
    from soam_core import SOAMParams
    from soam_core.runner import run
    from soam_core.topology import homeomorphic

    mesh = load_input(str(data_dir / "thing_697224.ply"))
    P = mesh.points / mesh.scale + mesh.offset  # back to the file's coordinates
    rng = np.random.default_rng(0)
    order = rng.permutation(len(P))  # rows in another order: each normal stays with its point
    N = mesh.normals[order] * rng.uniform(0.5, 3.0, (len(P), 1))  # not unit length
    src = load_input(_write_ply_cloud(tmp_path / "scan.ply", P[order], N))
    assert src.normals_given and not src.normals_estimated
    assert src.describe()["normals"] == "given"
    assert np.allclose(src.normals, mesh.normals[order], atol=1e-9)
    res = run(src, SOAMParams(), seed=0, max_signals=2_000_000)
    assert res.converged and homeomorphic(res.topology, mesh.reference)
    # without them the points are a bare cloud again, with estimated normals
    bare = load_input(_write_ply_cloud(tmp_path / "bare.ply", P))
    assert bare.normals_estimated and not bare.normals_given
    assert bare.describe()["normals"] == "estimated"


def test_cloud_normals_none_drops_given_normals_too(tmp_path, data_dir):
    from soam_core import SOAM, preset
    from soam_core.runner import feed

    mesh = load_input(str(data_dir / "torus.ply"))
    src = load_input(_write_ply_cloud(tmp_path / "t.ply", mesh.points, mesh.normals))
    seen = {}

    class Spy(SOAM):
        def partial_fit(self, X, *a, normals=None, **k):
            seen["normals"] = normals
            return super().partial_fit(X, *a, normals=normals, **k)

    for mode in ("estimate", "none"):
        feed(Spy(preset("default").replace(cloud_normals=mode), random_state=0), src, 200,
             np.random.default_rng(0))
        used = np.abs(seen["normals"]).sum(1) > 0
        assert used.all() if mode == "estimate" else not used.any()


def test_a_ply_cloud_with_a_bad_normal_names_the_vertex(tmp_path, capsys):
    P = np.random.default_rng(0).random((30, 3))
    N = np.tile([0.0, 0.0, 1.0], (30, 1))
    N[7] = 0.0
    path = _write_ply_cloud(tmp_path / "bad.ply", P, N)
    with pytest.raises(InputError, match=r"bad\.ply: vertex 7 has a normal of zero length"):
        load_input(path)
    rc, _, err = _cli(["run", path], capsys)
    assert rc == 2 and "vertex 7" in err and len(err.strip().splitlines()) == 1
