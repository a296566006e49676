"""Checkpoints: a run saved whole, to be continued exactly (``soam run --resume``).

A checkpoint is an uncompressed ``.npz`` (a zip of ``.npy`` arrays, readable
with ``numpy.load(allow_pickle=False)``):

- ``header``: uint8 bytes of a UTF-8 JSON object with ``format`` (always
  ``"soam-checkpoint"``), ``version`` (:data:`VERSION`), the ``input`` it was
  made from (its spec, and for a file its absolute path, size and SHA-256),
  ``seed``, ``max_signals``, ``batch``, ``signals``, ``first_convergence``,
  ``seconds``, the signal generator's state (``rng``, numpy's
  ``bit_generator.state``), the network's scalars (``model``: parameters,
  frame, grid; see :meth:`soam_core.model.SOAM.state_dict`) and ``extra``
  (what the command line needs to go on: output paths, checkpoint period);
- ``net_<name>``: the network's arrays, one per entry of ``SOAM._st``;
- ``history_signals`` (h,) int64 and ``history_counts`` (h, 8) int64: units
  per state after every batch (the chart, and the diagnosis).

A checkpoint is taken between two batches of signals, and the generator's
state saved is the one that draws the next batch, so a run continued from it
feeds the same signals as the run that was never stopped and ends with the
same network, bit for bit.  (The one exception: extending a run whose budget
ran out with a larger one.  Its last batch was cut short at the old budget,
which the longer run would not have done, so the continuation is a valid
run but not the same one, unless the old budget fell on a batch boundary.)

Every problem reading one raises :class:`CheckpointError` (an
:class:`~soam_core.io.InputError`), one line naming the file.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from pathlib import Path

import numpy as np

from .export import atomic_open
from .io import InputError, load_input
from .model import SOAM
from .params import ParameterError
from .runner import RunState
from .sources import SHAPES

__all__ = ["FORMAT", "VERSION", "CheckpointError", "input_identity", "save_checkpoint",
           "read_checkpoint", "restore_run", "load_checkpoint"]

FORMAT = "soam-checkpoint"
VERSION = 1


class CheckpointError(InputError):
    """A checkpoint that cannot be used; the message names the file and the problem."""


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def input_identity(spec: str, *, sampling: str = "vertices", dim: int | None = None,
                   lfs: bool = False) -> dict:
    """What the input of a run was, to rebuild its source and to tell if it changed:
    a built-in shape by its name, a file by its absolute path, size and SHA-256."""
    name = str(spec)
    ident = {"spec": name, "sampling": sampling, "dim": dim, "lfs": bool(lfs)}
    if name in SHAPES and not os.path.exists(name):
        ident["kind"] = "shape"
        return ident
    path = Path(name).resolve()
    ident.update(kind="file", path=str(path), size=path.stat().st_size, sha256=_sha256(path))
    return ident


def save_checkpoint(path, state: RunState, input: dict, extra: dict | None = None) -> None:
    """Write ``state`` (between two batches) to ``path``, atomically."""
    ms = state.model.state_dict()
    cnt = ms["arrays"]["cnt"]
    from . import _kernels as K

    header = {
        "format": FORMAT, "version": VERSION,
        "input": input, "seed": int(state.seed), "max_signals": int(state.max_signals),
        "batch": int(state.batch), "signals": int(cnt[K.C_TICK]),
        "first_convergence": int(cnt[K.C_FIRSTCONV]), "seconds": float(state.seconds),
        "rng": state.rng.bit_generator.state, "model": ms["meta"], "extra": extra or {},
    }
    arrays = {"header": np.frombuffer(json.dumps(header).encode("utf-8"), dtype=np.uint8)}
    arrays.update({f"net_{k}": v for k, v in ms["arrays"].items()})
    h = state.history
    arrays["history_signals"] = np.array([s for s, _ in h], dtype=np.int64)
    arrays["history_counts"] = np.array([c for _, c in h], dtype=np.int64).reshape(len(h), -1)
    with atomic_open(path, "wb") as fh:
        np.savez(fh, **arrays)


def read_checkpoint(path) -> tuple[dict, dict]:
    """``(header, arrays)`` of the checkpoint at ``path``, checked for format and version."""
    p = Path(path)
    if not p.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        with np.load(p, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as e:
        raise CheckpointError(f"{path}: not a readable soam checkpoint (corrupt or truncated: "
                              f"{e})") from None
    if "header" not in arrays:
        raise CheckpointError(f"{path}: not a soam checkpoint (no header)")
    try:
        header = json.loads(arrays.pop("header").tobytes().decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as e:
        raise CheckpointError(f"{path}: corrupt checkpoint header ({e})") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a soam checkpoint")
    if header.get("version") != VERSION:
        raise CheckpointError(f"{path}: checkpoint format version {header.get('version')!r}; "
                              f"this soam reads version {VERSION} only")
    return header, arrays


def _source_for(path, ident: dict, input_override: str | None):
    """The run's source, rebuilt; the input file must be the one the run used."""
    if ident.get("kind") == "shape":
        spec = ident["spec"]
    else:
        spec = input_override or ident["path"]
        sp = Path(spec)
        if not sp.is_file():
            raise CheckpointError(f"{path}: the run's input {spec} is missing (give its new "
                                  f"place as INPUT)")
        if sp.stat().st_size != ident["size"] or _sha256(sp) != ident["sha256"]:
            raise CheckpointError(f"{path}: the input file {spec} changed since the checkpoint "
                                  f"was written (SHA-256 differs); resume needs the same input")
    return load_input(spec, sampling=ident.get("sampling", "vertices"), dim=ident.get("dim"),
                      lfs=bool(ident.get("lfs")))


def restore_run(path, header: dict, arrays: dict, input_override: str | None = None,
                source=None) -> RunState:
    """The :class:`RunState` a checkpoint holds (its source rebuilt, or ``source``)."""
    try:
        ident = header["input"]
        if source is None:
            source = _source_for(path, ident, input_override)
        net = {k[4:]: v for k, v in arrays.items() if k.startswith("net_")}
        model = SOAM(None).load_state_dict({"meta": header["model"], "arrays": net})
        g = header["rng"]
        rng = np.random.Generator(getattr(np.random, g["bit_generator"])())
        rng.bit_generator.state = g
        hs, hc = arrays["history_signals"], arrays["history_counts"]
        history = [(int(s), hc[i].copy()) for i, s in enumerate(hs)]
        if model.n_signals_ != header["signals"]:
            raise ValueError("its signal count disagrees with its network")
        if not np.allclose([source.scale], [model.scale_]) or \
                not np.allclose(source.offset, model.offset_):
            raise ValueError("the input's frame (scale, offset) differs from the network's")
        return RunState(source=source, params=model.params_, seed=int(header["seed"]),
                        model=model, rng=rng, max_signals=int(header["max_signals"]),
                        batch=int(header["batch"]), history=history,
                        seconds=float(header["seconds"]))
    except CheckpointError:
        raise
    except InputError as e:
        raise CheckpointError(f"{path}: the run's input cannot be loaded: {e}") from None
    except ParameterError as e:
        raise CheckpointError(f"{path}: bad parameters in checkpoint: {e}") from None
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as e:
        what = f"missing {e}" if isinstance(e, KeyError) else str(e)
        raise CheckpointError(f"{path}: inconsistent checkpoint ({what})") from None


def load_checkpoint(path, input_override: str | None = None, source=None
                    ) -> tuple[RunState, dict]:
    """Read and restore: ``(RunState, header)``."""
    header, arrays = read_checkpoint(path)
    return restore_run(path, header, arrays, input_override, source), header
