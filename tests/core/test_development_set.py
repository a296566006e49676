"""The defaults on a representative subset of the development set (issue 10): a sparse
sample, uneven samples, a thin part and genus 3, each checked against the mesh's own
χ, orientability and components, all units stable.  The whole set is the benchmark
(``benchmarks/dev_meshes.py``), not a test."""

import pytest

from soam_core import UnitState, load_input, run
from soam_core.params import preset

#: (mesh, why it is here)
SUBSET = [
    ("bumpy_sparse", "a sparse sample: 1,250 vertices"),
    ("max_planck", "uneven vertex density (spread 4.8): needs area-weighted draws"),
    ("homer", "strongly uneven (spread 10.4)"),
    ("hammer", "a thin handle; uneven (spread 4.8)"),
    ("three_holes", "genus 3"),
]


@pytest.mark.slow
@pytest.mark.parametrize("mesh", [m for m, _ in SUBSET])
def test_defaults_on_the_development_subset(mesh, data_dir):
    src = load_input(str(data_dir / f"{mesh}.ply"))
    r = run(src, preset("default"), seed=0, max_signals=10_000_000)
    rep = r.report()
    assert rep["converged"], rep["diagnosis"]
    assert (r.snapshot.states == UnitState.PATCH).all()
    ref = src.reference
    assert (rep["euler"], rep["orientable"], rep["components"]) == \
        (ref.euler, ref.orientable, ref.n_components)
    assert rep["homeomorphic"] is True
