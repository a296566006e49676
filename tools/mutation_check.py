"""Mutation check: does the fast test suite catch small planted faults?

Each entry of ``MUTANTS`` is one planted fault: (id, file under soam_core/,
the exact original snippet, the mutated snippet, what the fault means).  For
each, a temporary copy of the project (soam_core/, tests/, benchmarks/, pyproject.toml) gets
that one change, and ``pytest tests/core -m "not slow" -x`` runs against the
copy (less the timing-bound ``FLAKY`` tests).  A failing suite *kills* the
mutant; a passing one lets it *survive*.
The working tree is never touched.

    .venv/bin/python tools/mutation_check.py            # every mutant
    .venv/bin/python tools/mutation_check.py K1 T2      # some of them
    .venv/bin/python tools/mutation_check.py --list     # the list only

The fast test files run in a fixed order, the unit-level ones first, so a
killed mutant usually stops within seconds (plus one numba compile of the
mutated module; the other modules' compiled cache is shared).  A survivor runs
the whole fast suite.  A snippet that no longer occurs exactly once in the
source is reported as "stale" (the code moved on: update the entry) and is
not counted.  Exit status: 0 if the score reaches ``--target`` (default 90 %),
1 if not, 2 on bad usage or when the unmutated suite fails.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Unit-level files first: a mutant is usually killed there, in seconds.
ORDER = ["test_kernel_step.py", "test_complexes.py", "test_topology.py", "test_predicates.py",
         "test_options.py", "test_cli.py", "test_dynamics.py", "test_inputs.py", "test_stream.py",
         "test_network_export.py", "test_caps.py", "test_reconstruction.py", "test_bench.py"]

# Left out: it waits at most 60 s for a bench subprocess's first job, which a
# loaded 2-core machine (or a cold compile) can exceed; it tests Ctrl-C, not the
# algorithm.
FLAKY = ["tests/core/test_bench.py::test_ctrl_c_keeps_the_finished_jobs"]

K, T, R, P, S, C = ("_kernels.py", "topology.py", "runner.py", "params.py", "sources.py",
                    "cli.py")
CP = "caps.py"
CR = "crust.py"

MUTANTS = [
    # ---- the seven faults of issue 16 that the suite used to miss
    ("K1", K,
     "                if not _is_regular(w):\n                    nbr_reg = False\n"
     "            if s0 != HABITUATED and nbr_hab:",
     "                pass\n            if s0 != HABITUATED and nbr_hab:",
     "step 7 of run_signals ignores whether the neighbours are regular"),
    ("K2", K,
     "firing[j] += (alpha_h * (1.0 - firing[j]) - 1.0) / tau_fn",
     "firing[j] += (alpha_h * (1.0 - firing[j]) - 1.0) / tau_f",
     "the neighbours' firing counters use τ_f instead of τ_f,n"),
    ("K3", K,
     "(recovery == 0 and _is_regular(ns))",
     "(recovery == 1 and _is_regular(ns))",
     "the threshold_recovery rule flipped"),
    ("K4", K,
     "                    if sd < dk and u != i0 and u != i1 and u != i2:\n"
     "                        ok = True\n                        if use_nrm > -1.0:",
     "                    if sd < dk and u != i0 and u != i1 and u != i2:\n"
     "                        ok = True\n                        if False:",
     "the grid search's normal test replaced by 'always compatible'"),
    ("T1", T,
     "    if orientable:\n        return d // 2 if d >= 0 and d % 2 == 0 else None\n"
     "    return d if d >= 1 else None",
     "    return d // 2 if d >= 0 and d % 2 == 0 else None",
     "the genus of a non-orientable complex computed as if orientable"),
    ("T2", T,
     "    return sorted(c.key() for c in result.components) == ref",
     "    return (sorted((c.euler, c.boundary_loops) for c in result.components)\n"
     "            == sorted((e, b) for e, _, b in ref))",
     "the homeomorphism test ignores orientability"),
    ("R1", R,
     "verified = bool(snap.n_units > 0 and fresh.all() and stable.all())",
     "verified = bool(snap.n_units > 0 and stable.all())",
     "finish() skips the from-scratch link re-check"),
    # ---- the two the suite caught before (by the slow runs, for the second)
    ("K5", K, "                if degl[a] >= 3:", "                if degl[a] > 3:",
     "a link vertex of degree >= 3 made > 3"),
    ("K6", K, "skip = _is_regular(sb_old)", "skip = False",
     "the aging exemption of regular winners removed"),
    # ---- further faults in the kernels
    ("K7", K, "mid[i] = 0.5 * (pos[b, i] + X[k, i])", "mid[i] = X[k, i]",
     "a new unit is placed at the signal, not halfway from the winner"),
    ("K8", K,
     "            if alive[s] and _slot(nbr, deg, b, s) >= 0:\n"
     "                _remove_edge(nbr, age, deg, b, s, lt)",
     "            if False:\n                _remove_edge(nbr, age, deg, b, s, lt)",
     "insertion keeps the edge {b, s}"),
    ("K9", K, "if age[b, a] > T_age:", "if age[b, a] >= T_age:",
     "edges are dropped at age T_age instead of above it"),
    ("K10", K,
     "        if a >= 0:\n            age[b, a] = 0\n",
     "        if a >= 0:\n            age[b, a] = age[b, a]\n",
     "the competitive Hebbian rule does not reset an existing edge's age"),
    ("K11", K,
     "n_move = 0 if (stable_b or eta_n == 0.0) else deg[b]",
     "n_move = 0 if eta_n == 0.0 else deg[b]",
     "a stable winner's neighbours move too"),
    ("K12", K, "            if ok:\n                bt = _slot(nbr, deg, b, t) >= 0",
     "            if True:\n                bt = _slot(nbr, deg, b, t) >= 0",
     "face completion ignores the three units' states"),
    ("K13", K, "        if bstable != 0:\n            nst += counts[BOUNDARY]",
     "        if False:\n            nst += counts[BOUNDARY]",
     "boundary_stable ignored by the convergence test"),
    ("K14", K, "            if cap < rmin:\n                cap = rmin",
     "            if False:\n                cap = rmin",
     "the lfs_factor cap may go below r_min"),
    ("K15", K, "            if lo > 0.5 * R:", "            if False:",
     "the r_min_local floor is no longer capped at R / 2"),
    ("K16", K, "tick - cnt[C_STABLESINCE] >= hold:", "tick - cnt[C_STABLESINCE] >= 0:",
     "convergence_hold ignored"),
    ("K17", K, " and cnt[C_NALIVE] < maxunits:", ":", "max_units ignored"),
    ("K18", K, "(adapt_conn != 0 and ns == CONNECTED)", "(False)", "adapt_connected ignored"),
    ("K19", K,
     "        if base != SINGULAR:\n            return CONNECTED\n        return SINGULAR",
     "        return base",
     "a singular winner jumps straight to its link's state (two transitions in one)"),
    ("K20", K, "            if n == 3:\n                return LINK_CUSP",
     "            if False:\n                return LINK_CUSP",
     "the tetrahedron (cusp) rule removed"),
    ("K21", K, "unrm[b, i] += 0.2 * (NX[k, i] - unrm[b, i])", "unrm[b, i] = NX[k, i]",
     "a unit's normal is its last signal's, not a running mean"),
    ("K22", K, "    return ang < np.pi", "    return ang > np.pi",
     "a quad flip keeps the diagonal that is not Delaunay"),
    ("K23", K, "                if (db and ds) or (bridge == 2 and",
     "                if (db and ds and False) or (bridge == 2 and False and",
     "the bridge guard refuses nothing"),
    ("K24", K, "                    if not (lk == LINK_SPHERE or",
     "                    if False and not (lk == LINK_SPHERE or",
     "all-stable stored states counted without checking the links"),
    # ---- topology
    ("T3", T, "        closed_ok &= _fans_connected(n, t, label, nc)", "        pass",
     "closedness ignores pinched vertices (vertex fans)"),
    ("T4", T, "want = -sign[t] * direction[s] * direction[s2]",
     "want = sign[t] * direction[s] * direction[s2]",
     "orientation propagation with the wrong sign"),
    # (Not "an edge on no triangle does not open a surface": that branch of
    # analyse() is redundant, the vertex-fan check already catches every such edge.)
    ("T5", T, "                orient_ok[label[t[tcomp == k][0, 0]]] = False",
     "                orient_ok[:] = False",
     "one non-orientable component makes every component non-orientable"),
    # ---- runner
    ("R2", R, "    elif sing or conn:", "    elif False:",
     "a run stopped while changing is diagnosed 'none' instead of 'transient'"),
    ("R3", R, "min(p.r_min_spacing * source.spacing, 0.5 * p.R)",
     "p.r_min_spacing * source.spacing", "the derived r_min is not capped at R / 2"),
    ("R4", R, "spacing=S, normals=N,", "spacing=None, normals=N,",
     "feed drops the local sample spacing (r_min_local has no effect)"),
    ("R5", R, "        fresh = fresh | (lt == K.LINK_HALF_SPHERE)", "        pass",
     "finish() rejects boundary units even with boundary_stable"),
    ("R6", R, "return {\"share\": round(share, 3)} if share > UNDERSAMPLED_SHARE else None",
     "return None", "a cloud that is not a 1-sample is never told so"),
    ("S5", S, "            self._thin = self.local_spacing > lfs",
     "            self._thin = self.local_spacing > 10 * lfs",
     "a point is not a 1-sample only where its spacing is ten times the LFS"),
    # ---- a closed cloud's unsampled flat faces (session 18)
    ("CP1", CP, "if min(up, down) >= OTHER_SIDE_MAX or max(up, down) <= ONE_SIDE_MIN:",
     "if False:", "a loop the surface meets from both sides, or neither, is filled"),
    ("CP2", CP, "if _inside(poly, np.stack([Z @ u, Z @ v], axis=1)).any():",
     "if False:", "a loop with samples inside it is filled"),
    ("CP4", CP, "if (step > LINK_SPACINGS * np.maximum(s_o, np.roll(s_o, -1))).any():",
     "if False:", "a loop that is not star-shaped about its centre is filled (its polygon crosses itself)"),
    ("CP3", S, "if params.cloud_caps and not bare and not has_boundary and hasattr(source, \"capped\"):",
     "if params.cloud_caps and not bare and hasattr(source, \"capped\"):",
     "an open surface's cloud (--open) is filled too"),
    # ---- a noisy scan's lone flipped normals (session 20)
    ("SR1", S, "if params.sign_repair and not bare and hasattr(source, \"sign_repaired\"):",
     "if False:", "sign_repair never reaches the signals"),
    ("SR2", S, "                lone = together & (against >= self.LONE_SIGN_VOTES)",
     "                lone = against >= self.LONE_SIGN_VOTES",
     "a normal against neighbours that disagree among themselves (a crease's) is turned too"),
    # ---- the Delaunay crust of a bare cloud (cloud_normals = "crust")
    ("CR1", S, "if params.cloud_normals == \"crust\" and hasattr(source, \"crusted\"):",
     "if False:", "the crust's normals never reach the signals"),
    ("CR2", CR, "        w += [np.clip(((C[h] - P[F[:, 0]]) * fn).sum(1) / r[h], -1.0, 1.0)]",
     "        w += [np.clip(((P[F[:, 0]] - C[h]) * fn).sum(1) / r[h], -1.0, 1.0)]",
     "a hull tetrahedron whose sphere reaches out is taken for an inside one"),
    ("CR3", CR, "        w += [np.clip((r[a] ** 2 + r[b] ** 2 - d2) / (2.0 * r[a] * r[b]), -1.0, 1.0)]",
     "        w += [np.clip((d2 - r[a] ** 2 - r[b] ** 2) / (2.0 * r[a] * r[b]), -1.0, 1.0)]",
     "two tetrahedra whose spheres cross at a small angle are split, not joined"),
    ("CR4", CR, "    bad[F[big].ravel()] = True", "    pass",
     "a point at a crust triangle larger than its spacing allows takes the crust's normal"),
    ("CR5", CR, "    bad[edges[count != 2].ravel()] = True", "    pass",
     "a point at a non-manifold crust edge takes the crust's normal"),
    ("CR6", CR, "    turn = (fitted * N).sum(1) < 0", "    turn = np.zeros(len(fitted), dtype=bool)",
     "a fitted normal kept where the crust is no disk keeps its own sign"),
    ("CR7", S, "            if self.scatter() > CRUST_MAX_SCATTER:", "            if False:",
     "a noisy scan gets a crust"),
    ("CR8", CR, "    if m > MAX_TETS_PER_POINT * len(P):", "    if False:",
     "points along a curve get a crust (and take minutes)"),
    ("CR9", CR, "maxiter=MAX_RESTARTS)", "maxiter=20000)",
     "the labels' eigen-solve runs unbounded again"),
    # ---- params
    ("P1", P,
     "                    if not isinstance(v, bool):\n                        raise",
     "                    if False:\n                        raise",
     "switches accept 1 and 0 again"),
    ("P2", P, "if self.r_min >= self.R:", "if self.r_min > self.R:",
     "r_min = R is accepted (α_r divides by zero)"),
    ("P3", P, "            raise ParameterError(f\"{path}: no such file\") from None",
     "            raise", "a missing --params file is a traceback again"),
    # ---- sources and lfs
    ("S1", S, "keep = rng.random(m) * self._jac_max < self._jacobian(*uv)",
     "keep = np.ones(m, dtype=bool)",
     "built-in shapes sampled uniformly in their parameters, not by area"),
    ("S2", S, "r1 = np.sqrt(rng.random(n))[:, None]", "r1 = rng.random(n)[:, None]",
     "surface samples not uniform within a triangle"),
    ("S3", S, "uv *= (jitter * self.local_spacing[idx])[:, None]", "uv *= jitter",
     "the jitter's radius ignores the local spacing"),
    ("S4", S, "d[:, min(7, self.n_points) - 1]", "d[:, min(2, self.n_points) - 1]",
     "local spacing from the nearest sample, not the six nearest"),
    ("L1", "lfs.py", "return np.minimum(shrinking_ball_radii(P, -N, tree=tree),",
     "return np.maximum(shrinking_ball_radii(P, -N, tree=tree),",
     "the local feature size takes the larger of the two balls"),
    # ---- command line and bench
    ("C1", C, "load_input(args.input, sampling=args.sampling,",
     "load_input(args.input, sampling=\"vertices\",", "soam run ignores --sampling"),
    ("C2", C, "return EXIT_CONVERGED if result.converged else EXIT_BUDGET",
     "return EXIT_CONVERGED", "soam run exits 0 when the budget ran out"),
    ("B1", "bench.py", "if args.strict and any(", "if False and any(",
     "soam bench --strict ignored"),
]


def _copy_project(dst: Path) -> None:
    shutil.copytree(ROOT / "soam_core", dst / "soam_core",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "tests", dst / "tests",
                    ignore=shutil.ignore_patterns("__pycache__", "viewer"))
    # some tests import the benchmark scripts they check (benchmarks/cloud_ablation.py)
    shutil.copytree(ROOT / "benchmarks", dst / "benchmarks",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy2(ROOT / "pyproject.toml", dst / "pyproject.toml")


def _test_files(work: Path) -> list[str]:
    found = sorted(p.name for p in (work / "tests" / "core").glob("test_*.py"))
    ordered = [f for f in ORDER if f in found] + [f for f in found if f not in ORDER]
    return [f"tests/core/{f}" for f in ordered]


def _pytest(work: Path, cache: Path, files: list[str], timeout: float,
            stop_first: bool, deselect=()) -> tuple[str, float, str]:
    env = dict(os.environ, PYTHONPATH=str(work), NUMBA_CACHE_DIR=str(cache),
               PYTHONDONTWRITEBYTECODE="1")
    cmd = [sys.executable, "-m", "pytest", *files, "-m", "not slow", "-q", "-p",
           "no:cacheprovider", "--no-header"]
    for t in [*FLAKY, *deselect]:
        cmd += ["--deselect", t]
    if stop_first:
        cmd.append("-x")
    t0 = time.monotonic()
    try:
        r = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True,
                           timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.monotonic() - t0, ""
    dt = time.monotonic() - t0
    tail = [ln for ln in r.stdout.splitlines() if ln.strip()][-1:] or [""]
    failed = [ln for ln in r.stdout.splitlines() if ln.startswith(("FAILED", "ERROR"))]
    where = ""
    for ln in r.stdout.splitlines():  # the first failing test's name
        if ln.startswith("_") and ln.endswith("_") and " test" in ln:
            where = ln.strip("_ ")
            break
    info = failed[0].split(" - ")[0] if failed else (where or tail[0])
    return ("pass" if r.returncode == 0 else "fail"), dt, info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ids", nargs="*", help="mutant ids to run (default: all)")
    ap.add_argument("--list", action="store_true", help="print the mutants and stop")
    ap.add_argument("--target", type=float, default=90.0, help="score to reach, percent")
    ap.add_argument("--timeout", type=float, default=1200.0,
                    help="seconds per mutant (a timeout counts as killed)")
    ap.add_argument("--deselect", action="append", default=[], metavar="NODEID",
                    help="leave out a test that fails without any mutation (repeatable)")
    ap.add_argument("--skip-baseline", action="store_true",
                    help="do not first check that the unmutated suite passes")
    args = ap.parse_args(argv)
    ids = [m[0] for m in MUTANTS]
    if len(set(ids)) != len(ids):
        print("mutation_check: duplicate mutant ids", file=sys.stderr)
        return 2
    chosen = [m for m in MUTANTS if not args.ids or m[0] in args.ids]
    unknown = set(args.ids) - set(ids)
    if unknown:
        print(f"mutation_check: unknown mutant(s): {', '.join(sorted(unknown))}",
              file=sys.stderr)
        return 2
    if args.list:
        for mid, f, _, _, what in chosen:
            print(f"{mid:<4} {f:<12} {what}")
        return 0

    base = Path(tempfile.mkdtemp(prefix="soam-mutants-"))
    try:
        work, pristine = base / "work", base / "pristine"
        _copy_project(work)
        _copy_project(pristine)
        cache0 = base / "cache0"
        files = _test_files(work)
        env = dict(os.environ, PYTHONPATH=str(work))
        probe = "import soam_core; print(soam_core.__file__)"
        where = subprocess.run([sys.executable, "-c", probe], cwd=work, env=env,
                               capture_output=True, text=True).stdout.strip()
        if not where.startswith(str(work)):
            print(f"mutation_check: the copy is not the package imported ({where})",
                  file=sys.stderr)
            return 2
        print(f"project copy in {work}; {len(chosen)} mutants; test files in this order:\n  "
              + " ".join(Path(f).name for f in files), flush=True)
        if args.skip_baseline:  # still warm the compiled cache on a quick file
            _pytest(work, cache0, files[:1], args.timeout, True, args.deselect)
        else:
            status, dt, info = _pytest(work, cache0, files, args.timeout, True, args.deselect)
            print(f"baseline (no mutation): {status} in {dt:.0f} s", flush=True)
            if status != "pass":
                print(f"mutation_check: the unmutated suite does not pass: {info}",
                      file=sys.stderr)
                return 2
        results = []
        for mid, fname, old, new, what in chosen:
            path = work / "soam_core" / fname
            src = path.read_text(encoding="utf-8")
            n = src.count(old)
            if n != 1:
                results.append((mid, "stale", 0.0, f"snippet found {n} times", what))
                print(f"{mid:<4} stale    ({n} matches)  {what}", flush=True)
                continue
            cache = base / f"cache_{mid}"
            shutil.copytree(cache0, cache)
            path.write_text(src.replace(old, new), encoding="utf-8")
            try:
                status, dt, info = _pytest(work, cache, files, args.timeout, True,
                                           args.deselect)
            finally:
                shutil.copy2(pristine / "soam_core" / fname, path)  # same text and mtime
                shutil.rmtree(cache, ignore_errors=True)
            verdict = "survived" if status == "pass" else "killed"
            results.append((mid, verdict, dt, info, what))
            print(f"{mid:<4} {verdict:<8} {dt:5.0f} s  {what}" +
                  (f"  [{info}]" if verdict == "killed" and info else ""), flush=True)
        counted = [r for r in results if r[1] != "stale"]
        killed = [r for r in counted if r[1] == "killed"]
        score = 100.0 * len(killed) / len(counted) if counted else 0.0
        print(f"\nmutation score: {len(killed)} of {len(counted)} killed ({score:.0f} %)"
              + (f"; {len(results) - len(counted)} stale" if len(results) != len(counted)
                 else ""))
        for r in results:
            if r[1] == "survived":
                print(f"  survived: {r[0]} ({r[4]})")
            elif r[1] == "stale":
                print(f"  stale: {r[0]} ({r[4]}): {r[3]}")
        return 0 if score >= args.target else 1
    finally:
        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
