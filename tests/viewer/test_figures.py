"""``soam-figures``: one cheap figure end to end (runs, off-screen rendering, summary,
the page written from it), and the figures that need the development meshes skipped
cleanly without them (as on CI)."""

import json

import numpy as np
import pytest

pytest.importorskip("pyvista")
iio = pytest.importorskip("imageio.v3")

from soam_core import UnitState  # noqa: E402
from soam_viewer import figures  # noqa: E402
from soam_viewer.style import STATE_RGB  # noqa: E402


def _near(img, rgb, tol=12):
    """Pixels within ``tol`` of ``rgb`` in every channel."""
    d = np.abs(img[..., :3].astype(np.int16) - np.array(rgb, dtype=np.int16))
    return int((d <= tol).all(axis=-1).sum())


def test_fig1_writes_a_picture_in_the_state_colours_and_the_page(tmp_path):
    out = tmp_path / "figs"
    doc = tmp_path / "PAPER.md"
    code = figures.main(["fig1", "--quick", "--quiet", "--out", str(out), "--doc", str(doc)])
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    f = summary["figures"]["fig1"]
    d1, d2 = f["runs"]["dim1"], f["runs"]["dim2"]
    # the claim of Fig. 1 holds on the one sample: a closed curve and a torus
    assert d1["converged"] and d1["all_degree_2"] and d1["euler"] == 0
    assert d2["converged"] and d2["homeomorphic"] and d2["euler"] == 0 and d2["orientable"]
    img = iio.imread(out / f["image"])
    h, w = img.shape[:2]
    assert (h, w) == (figures.PANEL[1], 3 * figures.PANEL[0])
    pw = w // 3
    patch = STATE_RGB[UnitState.PATCH]
    # panel 1 is the input sample alone: no unit colours there
    assert _near(img[:, :pw], patch) == 0
    # panels 2 and 3 show converged networks: stable units, in the viewer's patch colour
    # (the legend, top right of panel 3, is left out of the count)
    assert _near(img[:, pw:2 * pw], patch) > 300
    assert _near(img[h // 3:, 2 * pw:], patch) > 100
    # no unit of another state was drawn (every unit is stable)
    for s in (UnitState.SINGULAR, UnitState.CONNECTED, UnitState.ACTIVE):
        assert _near(img[:, pw:2 * pw], STATE_RGB[s]) == 0, s
    # the page quotes the run's numbers, from the summary
    text = doc.read_text()
    assert f"| 1 | yes | {d1['signals']:,} | {d1['units']:,} | 0 |" in text
    assert "](figs/fig1.png)" in text


def test_figures_that_need_the_development_meshes_are_skipped_without_them(tmp_path):
    out = tmp_path / "figs"
    code = figures.main(["fig10", "testset", "--quiet", "--out", str(out),
                         "--meshes", str(tmp_path / "nowhere")])
    assert code == 0
    f = json.loads((out / "summary.json").read_text())["figures"]
    assert "nowhere" in f["fig10"]["skipped"] and "nowhere" in f["testset"]["skipped"]
    assert not (out / "fig10.png").exists()


def test_an_unknown_figure_is_one_line_and_status_2(capsys):
    assert figures.main(["fig99"]) == 2
    err = capsys.readouterr().err
    assert "fig99" in err and len(err.strip().splitlines()) == 1


def test_fig8_with_too_few_wins_for_its_factors_is_one_line_and_status_2(capsys, tmp_path):
    """Fig. 8 reads the 2nd habituating win and the first recovering one after the wait:
    fewer wins than that is refused up front, not an IndexError, and nothing is written."""
    wait = figures.sc.preset("default").recovery_wait
    out = tmp_path / "f8"
    assert figures.main(["fig8", "--fig8-wins", "2", str(wait + 1), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--fig8-wins" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()
    assert figures.main(["fig8", "--fig8-wins", "2", str(wait + 2), "--quiet",
                         "--out", str(out)]) == 0
    assert (out / "fig8.png").exists()


def test_the_committed_page_is_the_committed_summary_written_out():
    """docs/PAPER.md is generated from docs/paper/summary.json, never edited by hand, and
    every picture it shows is committed."""
    import re
    from pathlib import Path

    from soam_viewer._paper_doc import paper_doc

    root = Path(figures.__file__).resolve().parents[1]
    summary = json.loads((root / "docs" / "paper" / "summary.json").read_text())
    text = (root / "docs" / "PAPER.md").read_text()
    assert text == paper_doc(summary, images="paper") + "\n"
    pictures = re.findall(r"\]\(paper/([^)]+\.png)\)", text)
    assert len(pictures) >= 9
    for name in pictures:
        assert (root / "docs" / "paper" / name).is_file(), name
