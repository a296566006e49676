"""A closed cloud's unsampled flat faces are found and filled (soam_core.caps), and nothing else is."""

import re

import numpy as np
import pytest

from soam_core import SOAMParams
from soam_core.caps import cap_points, find_caps
from soam_core.runner import run
from soam_core.sources import PointSetSource


def cylinder(radius=1.0, height=3.0, h=0.1, caps="rims"):
    """A closed cylinder's samples at spacing ``h``: its side on staggered rings, and its two
    flat ends either only on their rims (``"rims"``: a CAD mesh's vertices, whose end faces
    are large triangles) or on a grid over the whole disk (``"full"``)."""
    m = int(round(2 * np.pi * radius / h))
    rows = int(round(height / h))
    pts = []
    for j in range(rows + 1):
        a = (np.arange(m) + 0.5 * (j % 2)) * 2 * np.pi / m
        pts.append(np.stack([radius * np.cos(a), radius * np.sin(a), np.full(m, j * height / rows)], 1))
    if caps == "full":
        g = np.arange(-radius, radius + 1e-9, h)
        X, Y = np.meshgrid(g, g)
        inner = X ** 2 + Y ** 2 < (radius - 0.7 * h) ** 2
        for z in (0.0, height):
            pts.append(np.stack([X[inner], Y[inner], np.full(inner.sum(), z)], 1))
    return np.vstack(pts)


def torus(R=2.0, r=0.6, h=0.03, gap=0.4):
    """A torus sampled on rings round its tube, ``h`` apart along a ring and ``gap`` between
    rings (as the heptoroid's mesh is made): every sample is at an edge of its own ring."""
    nu, nv = int(2 * np.pi * R / gap), int(2 * np.pi * r / h)
    u, v = np.meshgrid(np.arange(nu) * 2 * np.pi / nu, np.arange(nv) * 2 * np.pi / nv)
    u, v = u.ravel(), v.ravel()
    return np.stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u),
                     r * np.sin(v)], 1)


def test_the_two_unsampled_ends_of_a_cylinder_are_found_and_filled_on_their_planes():
    src = PointSetSource(cylinder(), name="cyl", estimate_normals=True)
    caps = find_caps(src.points, src.tree, src.local_spacing)
    assert len(caps) == 2
    z = src.points[:, 2]
    for cap in caps:
        assert abs(cap.normal[2]) > 0.99                       # the ends' planes
        assert min(abs(cap.centre[2] - z.min()), abs(cap.centre[2] - z.max())) < 1e-6
        side = np.hypot(*(src.points[cap.members, :2] - cap.centre[:2]).T)
        assert np.allclose(side, cap.radius, rtol=0.02)        # the rim, whole
        assert cap.radius > 4 * cap.spacing                    # 10 sample steps, 5.6 spacings
    fill = cap_points(src.points, caps)
    rad = caps[0].radius
    on_end = np.minimum(abs(fill[:, 2] - z.min()), abs(fill[:, 2] - z.max()))
    assert on_end.max() < 1e-6
    assert np.hypot(fill[:, 0] - caps[0].centre[0], fill[:, 1] - caps[0].centre[1]).max() < rad
    # about the ends' area at the rim's spacing (a hexagonal grid of that spacing)
    from soam_core.caps import FILL_CLEAR_SPACINGS as c

    per_end = 2 * np.pi * (rad - c * caps[0].spacing) ** 2 / (np.sqrt(3) * caps[0].spacing ** 2)
    assert 1.5 * per_end < len(fill) < 2.5 * per_end
    capped = src.capped()
    assert capped.n_points == src.n_points + len(fill) and capped.normals_estimated
    assert src.describe()["caps"] == {"loops": 2, "points": len(fill)}
    # the fill's estimated normals are the ends' normals (tilted a little next to the rim,
    # a 90° crease, as any sample there)
    nz = np.abs(capped.normals[src.n_points:, 2])
    assert np.median(nz) > 0.99 and nz.min() > 0.8


def prism(outline, height=3.0, h=0.1):
    """A closed prism over the polygon ``outline`` (its 2-D corners), sampled at spacing ``h``
    on its side only: its two flat ends, rims and nothing inside."""
    O = np.asarray(outline, dtype=float)
    ring = []
    for a, b in zip(O, np.roll(O, -1, axis=0)):
        n = max(1, int(round(np.linalg.norm(b - a) / h)))
        ring.append(a + (np.arange(n) / n)[:, None] * (b - a))
    ring = np.vstack(ring)
    rows = int(round(height / h))
    return np.vstack([np.hstack([ring, np.full((len(ring), 1), j * height / rows)])
                      for j in range(rows + 1)])


U_OUTLINE = [(0, 0), (3, 0), (3, 3), (2, 3), (2, 1), (1, 1), (1, 3), (0, 3)]


def test_a_square_prisms_unsampled_ends_are_filled():
    src = PointSetSource(prism([(0, 0), (2, 0), (2, 2), (0, 2)]), estimate_normals=True)
    caps = find_caps(src.points, src.tree, src.local_spacing)
    assert len(caps) == 2 and all(abs(c.normal[2]) > 0.99 for c in caps)
    fill = cap_points(src.points, caps)
    lo, hi = src.points[:, :2].min(0), src.points[:, :2].max(0)
    assert ((fill[:, :2] > lo) & (fill[:, :2] < hi)).all()   # inside the square


def coarse_ends(k=3):
    """The cylinder whose ends are sampled, ``k`` times more sparsely than its side."""
    g = np.arange(-1.0, 1.0 + 1e-9, 0.1 * k)
    X, Y = np.meshgrid(g, g)
    inner = X ** 2 + Y ** 2 < 0.93 ** 2
    ends = [np.stack([X[inner], Y[inner], np.full(inner.sum(), z)], 1) for z in (0.0, 3.0)]
    return np.vstack([cylinder(), *ends])


def plate_with_hole(h=0.1, half=3.0, hole=1.0):
    """A flat square sampled all over but for a round hole: a loop on a flat region, which
    the surface meets from neither side (and the square's border, with the plate inside)."""
    g = np.arange(-half, half + 1e-9, h)
    X, Y = np.meshgrid(g, g)
    X = X + 0.5 * h * (np.round(Y / h) % 2)
    keep = X ** 2 + Y ** 2 > hole ** 2
    return np.stack([X[keep], Y[keep], np.zeros(keep.sum())], 1)


@pytest.mark.parametrize("points", [cylinder(caps="full"), coarse_ends(), torus(), plate_with_hole(),
                                    prism(U_OUTLINE)],
                         ids=["sampled ends", "sparsely sampled ends", "torus of rings",
                              "flat plate with a hole", "U-shaped ends (not star-shaped)"])
def test_a_loop_that_is_not_an_unsampled_face_is_left_alone(points):
    src = PointSetSource(points, estimate_normals=True)
    assert find_caps(src.points, src.tree, src.local_spacing) == []
    assert src.capped() is src
    assert src.describe()["caps"] == {"loops": 0, "points": 0}


def test_a_closed_clouds_run_fills_the_ends_and_converges_and_an_open_one_keeps_them():
    pts = cylinder()
    src = PointSetSource(pts, name="cyl", estimate_normals=True)
    res = run(src, SOAMParams(), seed=0, max_signals=3_000_000)
    assert res.converged and res.topology.euler == 2 and res.topology.orientable
    assert res.report()["input"]["caps"]["loops"] == 2
    # without the fill the same cloud keeps its two ends open
    bare = PointSetSource(pts, name="cyl", estimate_normals=True)
    res = run(bare, SOAMParams(cloud_caps=False), seed=0, max_signals=1_000_000)
    assert not res.converged and res.topology.boundary_loops == 2
    assert "caps" not in res.report()["input"]
    # nor with --open (has_boundary): the loops may be the surface's own border
    res = run(PointSetSource(pts, estimate_normals=True), SOAMParams(), seed=0,
              max_signals=1_000_000, has_boundary=True)
    assert res.topology.boundary_loops == 2 and "caps" not in res.report()["input"]


def test_the_paper_presets_do_not_fill():
    from soam_core.params import PRESETS

    assert PRESETS["paper"].cloud_caps is False and PRESETS["jsoam"].cloud_caps is False
    assert SOAMParams().cloud_caps is True


def test_the_command_line_says_what_it_filled_and_open_keeps_the_loops(tmp_path, capsys):
    from soam_core.cli import main

    f = tmp_path / "cylinder.xyz"
    np.savetxt(f, cylinder())
    rc = main(["run", str(f), "--max-signals", "3000000"])
    out = capsys.readouterr().out
    assert rc == 0 and "converged after" in out and "χ = 2" in out
    assert re.search(r"filled: 2 flat faces the cloud left unsampled \(\d[\d,]* points", out)
    rc = main(["run", str(f), "--open", "--max-signals", "300000"])
    out = capsys.readouterr().out
    assert "filled:" not in out and "2 boundary loops" in out
