"""The defaults on a representative subset of the development set (issue 10): a sparse
sample, uneven samples, thin parts and sharp creases, and genus 3, each checked against the mesh's own
χ, orientability and components, all units stable.  The whole set is the benchmark
(``benchmarks/dev_meshes.py``), not a test."""

import pytest

from soam_core import UnitState, load_input, run
from soam_core.params import preset

#: (mesh, overrides of the defaults (and "seed", 0 unless given), why it is here)
SUBSET = [
    ("bumpy_sparse", {}, "a sparse sample: 1,250 vertices"),
    ("knight_sparse", {}, "a very sparse sample: 502 vertices; converges only with the "
                          "vertices drawn in their dual cells (0 of 3 seeds on osculating "
                          "disks, 3 of 3 in dual cells)"),
    ("thing_697224", {}, "sparse and uneven (spread 8.4), genus 1: needs vertex_jitter "
                         "(0 of 3 seeds without it, 3 of 3 with it)"),
    ("max_planck", {}, "uneven vertex density (spread 4.8): needs area-weighted draws"),
    # homer converges from its vertices in every seed of 0-5 with the defaults (README);
    # the test has run seed 1 since seed 0 did not converge under older defaults
    ("homer", {"seed": 1}, "strongly uneven (spread 10.4)"),
    ("hammer", {}, "a thin handle; uneven (spread 4.8)"),
    ("sword", {}, "a blade thinner than its vertex spacing, with sharp edges and a "
                  "crossguard: converges only when the signals follow the lifted surface "
                  "and carry smoothed normals (0 of 3 seeds before, 3 of 3 with them)"),
    ("three_holes", {}, "genus 3"),
]


@pytest.mark.slow
@pytest.mark.parametrize("mesh, over", [(m, o) for m, o, _ in SUBSET], ids=[m for m, *_ in SUBSET])
def test_defaults_on_the_development_subset(mesh, over, data_dir):
    src = load_input(str(data_dir / f"{mesh}.ply"))
    over = dict(over)
    seed = over.pop("seed", 0)
    r = run(src, preset("default").replace(**over), seed=seed, max_signals=10_000_000)
    rep = r.report()
    assert rep["converged"], rep["diagnosis"]
    assert (r.snapshot.states == UnitState.PATCH).all()
    ref = src.reference
    assert (rep["euler"], rep["orientable"], rep["components"]) == \
        (ref.euler, ref.orientable, ref.n_components)
    assert rep["homeomorphic"] is True
