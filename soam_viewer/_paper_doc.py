"""docs/PAPER.md, written from the summary of ``soam-figures`` (``soam-figures doc``).

The paper's side (its words and numbers) is fixed text here; every number on our side
is read from ``summary.json``, so the page says what the last run of the figures got.
"""

from __future__ import annotations

from pathlib import Path

from soam_core.export import atomic_write_text
from soam_core.params import preset

__all__ = ["write_paper_doc", "paper_doc"]


def _n(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        return f"{v:,.4g}"
    return str(v)


def _topo(r: dict) -> str:
    return f"χ = {r['euler']}, {'orientable' if r['orientable'] else 'non-orientable'}"


def _run_line(r: dict) -> str:
    head = "converged" if r["converged"] else "did not converge"
    s = f"{head} after {_n(r['signals'])} signals, {_n(r['units'])} units, {_topo(r)}"
    if r.get("homeomorphic") is not None:
        s += f", homeomorphic: {_n(r['homeomorphic'])}"
    if not r["converged"] and r.get("symptom"):
        s += f" (diagnosis: {r['symptom']})"
    return s


def _img(images: str, name: str, alt: str) -> str:
    return f"![{alt}]({images}/{name})"


def _skipped(f: dict | None, name: str) -> str | None:
    if f is None:
        return f"Not run yet: `soam-figures {name}`."
    if "skipped" in f:
        return f"Skipped in the last run: {f['skipped']}."
    return None


def _opening(w, F: dict, name: str, why_missing: str = "") -> dict | None:
    """A section's first lines: the command that made figure ``name``, and its
    summary entry; or why it is missing (then None)."""
    f = F.get(name)
    msg = _skipped(f, name)
    if msg:
        w(msg + why_missing)
        return None
    w(f"**Command:** `{f['command']}`")
    w("")
    return f


def paper_doc(summary: dict, images: str = "paper") -> str:
    F = summary.get("figures", {})
    out: list[str] = []
    w = out.append
    last = summary.get("last_run") or {}
    w("# The paper, reproduced")
    w("")
    w("Each figure and claim of [P09] (M. Piastra, *A Growing Self-Organizing Network for "
      "Reconstructing Curves and Surfaces*, IJCNN 2009) beside what this implementation "
      "does, from its own runs with fixed seeds. The pictures and every number on our side "
      "come from `soam-figures` (`soam_viewer/figures.py`): it writes the PNGs and "
      "`summary.json` into a folder, and `soam-figures doc` writes this page from that "
      "summary. Do not edit the numbers here by hand; run")
    w("")
    w("```bash")
    w("soam-figures all --out docs/paper --doc docs/PAPER.md   # every figure, then this page")
    w("soam-figures fig1 --out docs/paper --doc docs/PAPER.md  # one figure (the others are kept)")
    w("```")
    w("")
    times = {k: v.get("wall_seconds") for k, v in F.items() if isinstance(v, dict)}
    if times:
        total = sum(t for t in times.values() if t)
        w(f"The figures took {total:,.0f} s in all on the 2-core development machine "
          "(software rendering, run with `nice -n 10` beside other jobs): "
          + ", ".join(f"{k} {v:,.0f} s" for k, v in times.items() if v is not None) + ".")
        if last:
            w(f"The last invocation ran {', '.join(last.get('figures', []))} in "
              f"{last.get('wall_seconds', 0):,.0f} s.")
        w("")
    w("Rendering is off screen (pyvista, EGL or OSMesa, or an X server such as Xvfb), in the "
      "viewer's state colours (the paper's Fig. 7 hues, spread in lightness; the legend is "
      "the viewer's); the charts use the paper's own colours. Inputs are the built-in shapes "
      "(`soam shapes`), `tests/data`, and for Fig. 10 and the test set the development "
      "meshes (`--meshes`, default `../shared/meshes`), which are skipped with a message "
      "where they are missing.")
    w("")
    # ------------------------------------------------------------------ overview
    w("## At a glance")
    w("")
    w("| | the paper | here |")
    w("|---|---|---|")
    f = F.get("fig1")
    if f and "runs" in f:
        a, b = f["runs"]["dim1"], f["runs"]["dim2"]
        w(f"| Fig. 1 | one helix sample: a closed curve (dim 1) or the torus (dim 2) | "
          f"{f['windings']} windings, {_n(f['points'])} points: dim 1 "
          f"{'closed curve, every unit degree 2' if a['all_degree_2'] and a['converged'] else 'not a closed curve'}"
          f" ({_n(a['units'])} units); dim 2 {_topo(b)}, "
          f"{'converged' if b['converged'] else 'not converged'} ({_n(b['units'])} units) |")
    f = F.get("fig8")
    if f and "r_end" in f:
        w(f"| Fig. 8 | r decays to r_min while singular, recovers to R when regular | "
          f"from the kernel: ×{f['factor_per_singular_win']} per singular win, "
          f"×{f['factor_per_regular_win']} (of R − r) per regular win |")
    f = F.get("fig9")
    if f and "runs" in f:
        r = f["runs"]["default"]
        w(f"| Fig. 9 | bunny (72,027 vertices): all 435 units stable | bunny "
          f"({_n(f['vertices'])} vertices): {_n(r['units'])} units, "
          f"{r['stable_fraction'] * 100:.0f} % stable, {_topo(r)} |")
        w(f"| Fig. 11 | stable units grow to an equilibrium, singular ones die out | "
          f"the same run's chart: all {_n(r['units'])} stable after {_n(r['signals'])} signals |")
    f = F.get("fig10")
    if f and "run" in f:
        r = f["run"]
        st = f["settings"]
        w(f"| Fig. 10 | heptoroid, genus 22: 10,103 units after some 8 M signals | "
          f"{_n(r['units'])} units after {_n(r['signals'])} signals, genus {r['genus']}, "
          f"homeomorphic: {_n(r['homeomorphic'])} ({st['sampling']} samples, R = {st['R']:g}) |")
    elif f:
        w(f"| Fig. 10 | heptoroid, genus 22: 10,103 units after some 8 M signals | skipped |")
    f = F.get("fig12")
    if f and "quad" in f:
        w(f"| Fig. 12 | edge flipping among stable units | caught at signal "
          f"{_n(f['signals_before'])}–{_n(f['signals_after'])}, "
          f"{' '.join(f['states_before'])} → {' '.join(f['states_after'])} |")
    f = F.get("fig13")
    if f and "klein3d" in f:
        a, b = f["klein3d"], f["klein4d"]
        w(f"| Fig. 13 | Klein bottle: singular units on the self-intersection in R^3; "
          f"reconstructed in R^4 | R^3: {a['singular']} singular units, median "
          f"{a['singular_median_distance']} from the self-intersection (all units "
          f"{a['all_median_distance']}); R^4: {_topo(b)}, "
          f"{'converged' if b['converged'] else 'not converged'} |")
    f = F.get("noise")
    if f and "table" in f:
        t = f["table"]
        zero = [x for x in t if x["sigma"] == min(f["sigmas"])]
        top = [x for x in t if x["sigma"] == max(f["sigmas"])]
        w(f"| §V.D noise | 'on-off': low bounded noise converges, slower; more gives singular "
          f"units | σ = {min(f['sigmas']):g}: {sum(x['homeomorphic'] for x in zero)}/"
          f"{sum(x['runs'] for x in zero)} homeomorphic; σ = {max(f['sigmas']):g}: "
          f"{sum(x['homeomorphic'] for x in top)}/{sum(x['runs'] for x in top)} |")
    f = F.get("testset")
    if f and "runs" in f:
        w(f"| §V test set | 32 AIM@SHAPE meshes, genus 0–65: all stable and homeomorphic | "
          f"{f['meshes']} meshes, genus 0–22: {f['homeomorphic']} of {f['runs']} runs "
          f"homeomorphic ({f['meshes_homeomorphic']} meshes), "
          f"{f['false_certificates']} false certificates |")
    w("")
    # ------------------------------------------------------------------ Fig. 1
    w("## Fig. 1: one helix sample, a curve or a surface")
    w("")
    w("**The paper:** \"Depending on the expected input manifold dimension, from the same "
      "point sample of an helical curve running on a torus, a SOAM will either converge to a "
      "curve or to a surface.\" It gives no windings or sample size.")
    w("")
    f = _opening(w, F, "fig1")
    if f:
        sp = f["spacing"]
        w(f"**Here:** one sample of {_n(f['points'])} points of a helix winding "
          f"{f['windings']} times round the built-in torus (R = 1, r = 0.4), at uniformly "
          f"drawn parameters, given as a point cloud (the default preset, seed {f['seed']}):")
        w("")
        w("| dim | converged | signals | units | χ | orientable | every unit degree 2 |")
        w("|---|---|---:|---:|---:|---|---|")
        for d in ("dim1", "dim2"):
            r = f["runs"][d]
            w(f"| {d[-1]} | {_n(r['converged'])} | {_n(r['signals'])} | {_n(r['units'])} | "
              f"{r['euler']} | {_n(r['orientable'])} | {_n(r['all_degree_2'])} |")
        w("")
        w(_img(images, f["image"], "Fig. 1: the sample, the curve, the torus"))
        w("")
        c = f.get("contrast_8_windings")
        w("**Why these windings.** A SOAM of dimension 2 reaches a disk at every unit only if "
          "every edge of the triangulation it is growing has witnesses: signals whose two "
          "nearest units are its ends. On a curve the only signals are on the curve, so the "
          "windings must pass closer to each other than the network's spacing: then every "
          "triangle between two neighbouring windings is crossed by the curve and its edges "
          "are witnessed, and the network cannot tell the sample from the surface. With "
          f"{f['windings']} windings they are {sp['windings_inner']}–{sp['windings_outer']} "
          "working units apart (inner and outer equator of the torus), below the default "
          "R = 25 at which the surface's units settle. The curve, on the other hand, needs "
          "units closer than the windings' spacing, so that no unit links two windings; "
          "its singular units refine the network there, and the sample must be dense enough "
          "for that refinement: the local floor `r_min_local` "
          f"({preset('default').r_min_local:g} times the sample's local "
          f"spacing, here {sp['along_curve_median']} between neighbours along the curve) "
          "must stay below the windings' spacing.")
        sparse = f.get("contrast_sparse")
        if sparse:
            r = sparse["dim1"]
            w(f"With {sparse['windings']} windings ({sparse['spacing']['windings_inner']}–"
              f"{sparse['spacing']['windings_outer']} apart) and only {_n(sparse['points'])} "
              f"points ({sparse['spacing']['along_curve_median']} apart) the surface still "
              f"forms ({_run_line(sparse['dim2'])}), but the curve "
              f"{'does too' if r['converged'] and r['all_degree_2'] else 'does not'}: "
              f"{_run_line(r)}.")
        if c:
            a, b = c["dim1"], c["dim2"]
            sp8 = c.get("spacing", {})
            w("")
            w(f"The built-in `helix` winds only 8 times ({sp8.get('windings_inner')}–"
              f"{sp8.get('windings_outer')} working units apart). A sample of it "
              f"({_n(c.get('points'))} points) gives the curve ({_run_line(a)}) but not the "
              f"surface: {_run_line(b)}, i.e. holes between the windings, which no signal "
              "witnesses (this is the issue's `soam run helix --dim 2`).")
    w("")
    # ------------------------------------------------------------------ Fig. 8
    w("## Fig. 8: habituation and dishabituation of the insertion threshold")
    w("")
    w("**The paper:** \"the value of r_i for singular units decays exponentially to a value "
      "r_min, while the state persists, whereas the value of r_i of regular units grows "
      "asymptotically to the initial value R\" (τ_r,hab = 3, τ_r,dis = 9, R = 25, "
      "r_min = 0.5).")
    w("")
    f = _opening(w, F, "fig8")
    if f:
        w("**Here:** the chart is not a formula: a unit inside a real network is made the "
          "winner, signal after signal, and its threshold is read back from the kernel "
          "(`run_signals`, step 8). First its link is a star (singular; edge aging is "
          f"switched off so that the star stays) for {_n(f['wins_singular'])} wins, then it "
          f"is a pole of an octahedron of stable units for {_n(f['wins_regular'])} wins. "
          f"It stayed singular: {_n(f['stayed_singular'])}; stayed stable: "
          f"{_n(f['stayed_patch'])}. Per singular win r − r_min shrank by the factor "
          f"{f['factor_per_singular_win']} (1 − α_r/τ_r,hab = {f['expected_factors'][0]}), "
          f"down to r = {f['r_after_singular']}; "
          + (f"for the first {f['recovery_wait']} regular wins it waited (the flat step, "
             f"`recovery_wait`: r = {f['r_after_wait']}), then " if f.get("recovery_wait")
             else "")
          + f"per regular win R − r shrank by "
          f"{f['factor_per_regular_win']} (1 − α_r/τ_r,dis = {f['expected_factors'][1]}), "
          f"back up to r = {f['r_end']}.")
        w("")
        w(_img(images, f["image"], "Fig. 8: the threshold over the wins of one unit"))
    w("")
    # ------------------------------------------------------------------ Figs. 9, 11
    w("## Figs. 9 and 11: the bunny")
    w("")
    w("**The paper:** \"In the final structure, all 435 units are in the stable state\"; the "
      "input mesh has 72,027 vertices. Fig. 11: \"the number of stable units (dark red "
      "line) grows progressively until a level of equilibrium is reached and maintained from "
      "that point on. In contrast, singular units (blue line) tend to disappear, although "
      "occasional onsets may continue for a while.\"")
    w("")
    f = _opening(w, F, "fig9")
    if f:
        w(f"**Here:** `{f['input']}`, {_n(f['vertices'])} vertices as the signals, seed "
          f"{f['seed']}, signals drawn in batches of {_n(f['batch'])} (one point of the chart "
          "each):")
        w("")
        w("| preset | converged | signals | units | stable | χ | homeomorphic |")
        w("|---|---|---:|---:|---:|---:|---|")
        for name, r in f["runs"].items():
            w(f"| {name} | {_n(r['converged'])} | {_n(r['signals'])} | {_n(r['units'])} | "
              f"{r['stable_fraction'] * 100:.1f} % | {r['euler']} | {_n(r['homeomorphic'])} |")
        w("")
        w(_img(images, f["image"], "Fig. 9: the bunny, every unit stable"))
        w("")
        w(_img(images, f["chart"], "Fig. 11: units per state against signals"))
        w("")
        r = f["runs"]["default"]
        p = f["runs"].get("paper")
        para = (f"**Where we differ.** {_n(r['units'])} units where the paper has 435. Our "
                f"bunny is a different mesh of the same model ({_n(f['vertices'])} vertices "
                "against 72,027), and the default preset is not the paper's parameters: it "
                "adds normal-aware competition in position-and-normal space and a floor on r "
                "from the sample's spacing (README, *The algorithm and its defaults*), which "
                "reach a coarser network that is already homeomorphic.")
        if p:
            closer = abs(p["units"] - 435) < abs(r["units"] - 435)
            para += (f" With the `paper` preset (§V.C's parameters exactly) the same bunny "
                     f"{_run_line(p)}: {p['stable_fraction'] * 100:.1f} % of the units stable "
                     f"at the end{' of the budget' if not p['converged'] else ''}"
                     f"{', closer to the paper' + chr(39) + 's unit count' if closer else ''}"
                     f"{', but not all stable' if p['stable_fraction'] < 1 else ''}.")
        w(para + " The chart has the paper's shape: stable (patch) units rise to a plateau "
          "and singular ones die out, with occasional onsets on the way.")
    w("")
    # ------------------------------------------------------------------ Fig. 10
    w("## Fig. 10: the heptoroid (genus 22)")
    w("")
    w("**The paper:** \"The final structure includes 10,103 units and has been obtained after "
      "some 8M input signals.\"")
    w("")
    f = _opening(w, F, "fig10",
                 " It needs `heptoroid.ply` of the development meshes (`--meshes DIR`).")
    if f:
        st = f["settings"]
        r = f["run"]
        w(f"**Here:** `heptoroid.ply` ({_n(f['vertices'])} vertices, χ = "
          f"{f['reference']['euler']}, genus {f['reference']['genus']}), with **stated "
          f"settings**: `--sampling {st['sampling']}` and R = {st['R']:g}, otherwise the "
          f"default preset, seed {st['seed']}, budget {_n(st['budget'])}: {_run_line(r)}, "
          f"genus {r['genus']}.")
        w("")
        w(_img(images, f["image"], "Fig. 10: the heptoroid"))
        w("")
        if st["R"] == 25 and st["sampling"] == "surface":
            w("**Where we differ.** The default preset on surface samples, which converges the "
              "heptoroid in all six seeds of the development benchmark (882–914 units, "
              "0.43–1.08 M signals, session 16; README, *Thresholds wait to recover* and "
              "*Edges that no disk can hold are settled at once*). From its vertices (the "
              "default sampling) it converges in all six seeds too since session 14, with "
              "825–882 units after 0.38–0.89 M signals (session 16; README, *A finite sample "
              "bounds the resolution*; `docs/dev_meshes_table.md`). "
              f"{_n(r['units'])} units where the paper has 10,103: the unit count follows the "
              "settings (R = 25 is the coarsest spacing; the floor `r_min_local` and the "
              "competition in position-and-normal space stop refinement early; with R = 12, "
              "before the wait, it converged with 3,043 units after 10.1 M signals), not the "
              "topology, and the paper does not say which settings gave its 10,103.")
        else:
            w(f"**Where we differ.** Stated settings (R = {st['R']:g}, {st['sampling']} "
              "samples); the default is R = 25 on surface samples, which converges the "
              f"heptoroid in all six seeds of the development benchmark. {_n(r['units'])} "
              "units where the paper has 10,103: the unit count follows the settings, not the "
              "topology, and the paper does not say which settings gave its 10,103.")
    w("")
    # ------------------------------------------------------------------ Fig. 12
    w("## Fig. 12: edge flipping")
    w("")
    w("**The paper (§V.B):** aging stops for connections between stable units; \"any "
      "individual witness for an extra connection will turn a set of stable units into a "
      "singular configuration, also resuming the aging mechanism and eventually "
      "re-establishing a stable configuration. The overall effect, depicted in Fig. 12, is "
      "very similar to the edge flipping method.\"")
    w("")
    f = _opening(w, F, "fig12")
    if f:
        w(f"**Here:** a run on `{f['input']}` ({f['preset']} preset, seed {f['seed']}) is "
          "watched every 1,000 signals; the first time an edge between two triangles of "
          "stable units is replaced by the quad's other diagonal, the two looks are drawn "
          f"(the edge in orange). Between signals {_n(f['signals_before'])} and "
          f"{_n(f['signals_after'])} the edge of units {f['gone'][0]}–{f['gone'][1]} gave way "
          f"to {f['new'][0]}–{f['new'][1]}; the four units were "
          f"{', '.join(f['states_before'])} before and {', '.join(f['states_after'])} after.")
        w("")
        btw = f.get("between") or []
        if btw:
            def look(x):
                edges = " and ".join(e for e, on in (("old edge", x["old_edge"]),
                                                     ("new edge", x["new_edge"])) if on) \
                    or "neither edge"
                return f"at {_n(x['signals'])}: {', '.join(x['states'])} ({edges})"
            w("")
            w("The looks in between: " + "; ".join(look(x) for x in btw) + ".")
        w("")
        w(_img(images, f["image"], "Fig. 12: two triangles before and after an edge flip"))
        if f.get("first_convergence") is None:
            w("")
            eta = preset(f["preset"]).eta_stable
            moving = ("stable units do not move" if eta == 0 else
                      f"stable units move by {eta:g} · f_b of the way to each signal")
            w("The flip came while the network as a whole was still growing (elsewhere). "
              "The paper says such flips go on after the first convergence \"unless the "
              f"parameter η_stable is zero\"; with the {f['preset']} preset's η_stable = "
              f"{eta:g}, {moving}.")
    w("")
    # ------------------------------------------------------------------ Fig. 13
    w("## Fig. 13: the Klein bottle")
    w("")
    w("**The paper:** \"The Klein bottle is not a manifold in R^3: singular units in the SOAM "
      "mark the self-intersections. The same surface is a manifold in R^4 and could be "
      "correctly reconstructed.\"")
    w("")
    f = _opening(w, F, "fig13")
    if f:
        a, b = f["klein3d"], f["klein4d"]
        w(f"**Here:** the built-in shapes `klein3d` (the figure-8 immersion, which crosses "
          f"itself along a circle) and `klein4d`, default preset, seed {f['seed']}, budget "
          f"{_n(f['budget'])}:")
        w("")
        w(f"- R^3: {_run_line(a)}. {a['singular']} units are singular; their median distance "
          f"from the self-intersection circle is {a['singular_median_distance']} working "
          f"units, against {a['all_median_distance']} for all units, and "
          f"{a['singular_within_10'] * 100:.0f} % of them lie within 10 of it (of all units: "
          f"{a['all_within_10'] * 100:.0f} %).")
        w(f"- R^4: {_run_line(b)}. It is drawn by a projection onto the three principal axes "
          "of the input, which cannot show the non-orientability: that is the certificate's "
          "(the orientation of the triangles cannot be made consistent).")
        w("")
        w(_img(images, f["image"], "Fig. 13: Klein bottle in R^3 (half, cut open) and in R^4"))
        w("")
        w(_img(images, f["chart"], "Fig. 13: distance of singular units from the "
                                   "self-intersection"))
    w("")
    # ------------------------------------------------------------------ noise
    w("## §V.D: noise is 'on-off'")
    w("")
    w("**The paper:** \"the effect of noise is 'on-off': if the input data set is δ-noisy, "
      "i.e. the noise is bounded and low, the SOAM continues to converge albeit at a much "
      "slower speed; beyond that point, symptom b) [persistent singular and connected "
      "units] will almost surely occur.\" It gives no noise levels.")
    w("")
    f = _opening(w, F, "noise")
    if f:
        w("**Here:** `--noise σ` (`soam run`, `soam bench`, the viewer; the parameter "
          "`noise`) adds Gaussian noise of standard deviation σ working units (the 256 box; "
          "R = 25) to every signal, drawn from the run's seeded generator. Default preset, "
          f"the meshes' vertices, {len(f['seeds'])} seeds, at most {_n(f['budget'])} signals "
          "a run:")
        w("")
        w("| mesh | σ | homeomorphic | median signals (homeomorphic runs) | median units | "
          "median singular units at the end |")
        w("|---|---:|---:|---:|---:|---:|")
        for x in f["table"]:
            w(f"| {x['mesh']} | {x['sigma']:g} | {x['homeomorphic']}/{x['runs']} | "
              f"{_n(x['median_signals'])} | {_n(x['median_units'])} | "
              f"{_n(x['median_singular'])} |")
        w("")
        w(_img(images, f["image"], "homeomorphic rate against σ"))
        w("")
        lines = []
        for mesh in f["meshes"]:
            t = sorted((x for x in f["table"] if x["mesh"] == mesh), key=lambda x: x["sigma"])
            allok = [x for x in t if x["homeomorphic"] == x["runs"]]
            none = [x for x in t if x["homeomorphic"] == 0]
            base = next((x for x in t if x["sigma"] == 0 and x["median_signals"]), None)
            top = allok[-1] if allok else None
            txt = f"**{mesh}**: every run homeomorphic up to σ = {top['sigma']:g}" if top \
                else f"**{mesh}**: no σ with every run homeomorphic"
            if top and base and top["sigma"] > 0:
                txt += (f" ({_n(top['median_signals'])} median signals, "
                        f"{top['median_signals'] / base['median_signals']:.1f} × the "
                        "noiseless run's)")
            if none:
                txt += (f"; none from σ = {none[0]['sigma']:g} (median "
                        f"{_n(none[0]['median_singular'])} singular units left of "
                        f"{_n(none[0]['median_units'])})")
            else:
                txt += "; some run converged at every σ tried"
            lines.append(txt)
        w("**The threshold:** " + "; ".join(lines) + ".")
        w("")
        from collections import Counter

        sym = Counter(r["symptom"] for r in f["rows"] if not r["homeomorphic"])
        w("So the effect is on-off, as the paper says: below the threshold the runs converge "
          "as without noise, only later; above it the network never settles and singular "
          "units pile up (symptom b), and the unit count keeps growing as they refine "
          "towards r_min. The failed runs' diagnoses: "
          + (", ".join(f"{k} {v}" for k, v in sym.most_common()) or "none")
          + " (`refining` names the persistent singular units too). **Where we differ:** the paper's "
          "δ-noise is bounded, Gaussian noise is not, so a few signals always land far off "
          "the surface; and where the threshold lies depends on the mesh (on its thinnest "
          "parts against σ), which the paper also says (\"the actual noise threshold "
          "depends on\" the input).")
    w("")
    # ------------------------------------------------------------------ test set
    w("## §V: the test set")
    w("")
    w("**The paper:** 32 triangulated meshes from AIM@SHAPE, genus 0 to 65, vertices as "
      "the signals: \"For the whole test set of triangulated meshes and in the absence of "
      "noise, it has been possible to make the SOAM reach a condition where all units were "
      "stable and the resulting structure was homeomorphic to the input mesh.\" (With "
      "parameters tuned per mesh, as \"it has been possible\" suggests; §V.C gives one set.)")
    w("")
    f = _opening(w, F, "testset", " It needs the development meshes (`--meshes DIR`).")
    if f:
        w(f"**Here:** the {f['meshes']} development meshes (genus 0 to 22), one parameter set "
          f"for all (the default preset), {f['sampling']} as the signals, "
          f"{f['seeds']} seed{'s' if f['seeds'] != 1 else ''}, at most {_n(f['budget'])} "
          f"signals a run (through `soam bench`'s job code): **{f['homeomorphic']} of "
          f"{f['runs']} runs homeomorphic** ({f['meshes_homeomorphic']} of {f['meshes']} "
          f"meshes), and {f['false_certificates']} runs that converged to a different "
          "topology (a false certificate).")
        w("")
        w(_img(images, f["image"], "homeomorphic runs per mesh"))
        w("")
        fails = sorted({r["mesh"] for r in f["rows"] if not r["homeomorphic"]})
        if fails:
            w(f"Not homeomorphic within the budget: {', '.join(fails)}.")
            w("")
        w("**Where we differ.** One setting for every mesh instead of a per-mesh effort; the "
          "meshes are not the paper's. The failures (neptune and the boot in every mode, "
          "chassis from its vertices, which converges on surface samples, and more of the "
          "meshes as bare clouds) are measured over 6 seeds and three sampling modes in "
          "[docs/dev_meshes_table.md](dev_meshes_table.md) and discussed in the README "
          "(*Defaults that read the input*, *Known limitations*).")
    w("")
    return "\n".join(out)


def write_paper_doc(summary: dict, path, images: str = "paper") -> None:
    """Write the page to ``path`` atomically; ``images`` is the PNG folder relative to it."""
    atomic_write_text(Path(path), paper_doc(summary, images=images) + "\n")
