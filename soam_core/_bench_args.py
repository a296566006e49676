"""soam bench's command-line values: seeds, ``--set`` sweeps, input lists and the jobs
they make.  Split from :mod:`soam_core.bench`, which re-exports these names.
"""

from __future__ import annotations

import itertools
import os
from pathlib import Path
from typing import Any, Iterable

from .io import INPUT_EXTENSIONS
from .params import ParameterError, SOAMParams
from .sources import SHAPES
from ._bench_jobs import Job


class BenchUsageError(ValueError):
    """Bad command-line usage or input list (exit status 2)."""


# ============================================================================ parsing
def parse_seeds(text: str) -> list[int]:
    """``"3"`` → seeds 0, 1, 2; ``"4,9,11"`` → those seeds."""
    text = str(text).strip()
    try:
        if "," in text:
            seeds = [int(s) for s in text.split(",") if s.strip()]
            if not seeds or any(s < 0 for s in seeds):
                raise ValueError
        else:
            n = int(text)
    except ValueError:
        raise BenchUsageError(f"--seeds {text}: give a count (3) or a list of seeds "
                              "(0,4,7) of non-negative integers") from None
    if "," in text:
        # outside the try: BenchUsageError is a ValueError and would be swallowed there
        if len(set(seeds)) != len(seeds):
            raise BenchUsageError(f"--seeds {text}: a seed is repeated")
        return seeds
    if n < 1:
        raise BenchUsageError(f"--seeds {text}: need at least one seed")
    return list(range(n))


_TRUE = {"true", "yes", "on", "1"}
_FALSE = {"false", "no", "off", "0"}


def _parse_value(name: str, text: str, md) -> Any:
    t = text.strip()
    if "choices" in md:
        choices = md["choices"]
        if any(c is True for c in choices):
            if t.lower() in _TRUE:
                return True
            if t.lower() in _FALSE:
                return False
        for c in choices:
            if str(c) == t:
                return c
        raise BenchUsageError(f"--set {name}: {t!r} is not one of "
                              f"{', '.join(str(c).lower() if isinstance(c, bool) else str(c) for c in choices)}")
    try:
        v = float(t)
    except ValueError:
        raise BenchUsageError(f"--set {name}: {t!r} is not a number") from None
    if md.get("integer"):
        if not v.is_integer():
            raise BenchUsageError(f"--set {name}: {t!r} must be an integer")
        return int(v)
    return v


def parse_sets(items: Iterable[str] | None, base: SOAMParams) -> list[tuple]:
    """The parameter sets of a sweep: the cartesian product of every ``NAME=V1,V2``.

    Returns a list of ``((name, value), ...)`` tuples (one empty tuple without
    ``--set``), each validated against ``base``.
    """
    info = SOAMParams.field_info()
    axes: list[list[tuple[str, Any]]] = []
    seen: set[str] = set()
    for item in items or ():
        name, eq, values = str(item).partition("=")
        name = name.strip()
        if not eq or not name or not values.strip():
            raise BenchUsageError(f"--set {item!r}: expected NAME=VALUE or NAME=V1,V2,...")
        if name not in info:
            raise BenchUsageError(f"--set {name}: unknown parameter; the parameters are "
                                  f"{', '.join(info)}")
        if name in seen:
            raise BenchUsageError(f"--set {name}: given twice; list all values in one --set")
        seen.add(name)
        vals = [_parse_value(name, v, info[name]) for v in values.split(",") if v.strip()]
        if len(set(map(repr, vals))) != len(vals):
            raise BenchUsageError(f"--set {name}: a value is repeated")
        axes.append([(name, v) for v in vals])
    combos = [tuple(c) for c in itertools.product(*axes)]
    for c in combos:
        try:
            base.replace(**dict(c))
        except ParameterError as e:
            label = ", ".join(f"{k}={v}" for k, v in c)
            raise BenchUsageError(f"--set {label}: {e}") from None
    return combos


def parse_one_set(items: Iterable[str] | None, base: SOAMParams, *,
                  where: str = "here") -> tuple:
    """:func:`parse_sets` for a single parameter set (one value per parameter), as a
    single run (``soam run``) and the benchmarks that compare one setting against the
    defaults take it; ``where`` ends the error's message."""
    combos = parse_sets(items, base)
    if len(combos) != 1:
        raise BenchUsageError(f"--set: give one value per parameter {where}")
    return combos[0]


def expand_inputs(specs: Iterable[str]) -> list[str]:
    """Files as given, folders as their supported files (sorted), shape names as they are."""
    out: list[str] = []
    seen: set[str] = set()

    def add(s: str) -> None:
        key = os.path.realpath(s) if os.path.exists(s) else s
        if key not in seen:
            seen.add(key)
            out.append(s)

    for spec in specs:
        spec = str(spec)
        p = Path(spec)
        if p.is_dir():
            files = sorted(f for f in p.iterdir() if f.is_file() and not f.name.startswith(".")
                           and f.suffix.lower() in INPUT_EXTENSIONS)
            if not files:
                raise BenchUsageError(f"{spec}: the folder holds no input file "
                                      f"({' '.join(INPUT_EXTENSIONS)})")
            for f in files:
                add(str(f))
        elif p.exists():
            if p.suffix.lower() not in INPUT_EXTENSIONS:
                raise BenchUsageError(f"{spec}: unknown format {p.suffix or '(no extension)'!r}; "
                                      f"use one of {' '.join(INPUT_EXTENSIONS)}")
            add(spec)
        elif spec in SHAPES:
            add(spec)
        else:
            raise BenchUsageError(f"{spec}: no such file or folder, and not a built-in shape "
                                  f"({', '.join(SHAPES)})")
    if not out:
        raise BenchUsageError("no inputs")
    return out


def make_jobs(inputs: list[str], seeds: list[int], psets: list[tuple], *, preset_name: str,
              max_signals: int, sampling: str = "vertices",
              open_surface: bool = False) -> list[Job]:
    combos = [(i, k, s) for i in inputs for k in range(len(psets)) for s in seeds]
    width = max(3, len(str(len(combos))))
    return [Job(index=n, id=f"{n + 1:0{width}d}", input=i,
                label=Path(i).name if i not in SHAPES or os.path.exists(i) else i,
                seed=s, preset=preset_name, overrides=psets[k], pset=k,
                max_signals=max_signals, sampling=sampling, open=open_surface)
            for n, (i, k, s) in enumerate(combos)]
