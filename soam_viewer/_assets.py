"""Sample inputs bundled in the repository's ``assets/`` folder.

Read the folder only through this module.  ``SAMPLES`` lists every file
(provenance and licences in ``assets/SOURCES.md``):

- ``torus.ply``   torus mesh, genus 1 (CC BY 4.0, Oded Stein) — the default sample
- ``spot.ply``    Spot the cow, genus 0 (public domain, Keenan Crane)
- ``boot.ply``    work boot, genus 12 (CC BY 4.0, inciprocal)
- ``trefoil.xyz`` 3,000 points on a trefoil knot, a curve (generated)
- ``klein4d.npy`` 6,000 points on a Klein bottle in R^4 (generated)
"""

from __future__ import annotations

from pathlib import Path

ASSETS_DIR = Path(__file__).resolve().parent.parent / "assets"

#: file name -> (menu label, suggested manifold dimension)
SAMPLES: dict[str, tuple[str, int]] = {
    "torus.ply": ("Torus mesh (genus 1)", 2),
    "spot.ply": ("Spot the cow (genus 0)", 2),
    "boot.ply": ("Work boot (genus 12)", 2),
    "trefoil.xyz": ("Trefoil knot points (curve)", 1),
    "klein4d.npy": ("Klein bottle in R⁴ (points)", 2),
}

DEFAULT_SAMPLE = "torus.ply"


def asset_path(name: str) -> Path:
    """Path of a bundled sample; raises FileNotFoundError naming the folder."""
    p = ASSETS_DIR / name
    if not p.is_file():
        raise FileNotFoundError(f"bundled sample {name!r} not found in {ASSETS_DIR}")
    return p


def available_samples() -> dict[str, tuple[str, int]]:
    return {k: v for k, v in SAMPLES.items() if (ASSETS_DIR / k).is_file()}


def default_input() -> str:
    """The bundled default sample, or the built-in torus if the folder is missing."""
    p = ASSETS_DIR / DEFAULT_SAMPLE
    return str(p) if p.is_file() else "torus"
