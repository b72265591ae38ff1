"""sNMODE model files: one ``.npz`` of arrays plus JSON metadata, no pickles.

Layout (format version 1): the ``.npz`` holds every parameter of the torch model under its
``state_dict`` name (``h.layers.0.weight``, ..., ``C.U_raw.0``, ``x_e``), optionally the
training demonstrations (``demos``: ``(n_demos, n_samples, *point_shape)``, ``demo_times``), and
``__meta__``: the UTF-8 JSON metadata as a ``uint8`` array. Everything loads with
``allow_pickle=False``. Metadata keys:

    format          "snmode-drake model"
    format_version  1
    variant         "snmode" or "manek_kolter"
    manifold        spec string, e.g. "R3xS3"
    config          the SNMODEConfig fields (architecture, alpha, eps, rehu_d, ...)
    x_e             the equilibrium, as nested lists
    arrays          {name: shape} of every array but __meta__
    provenance      {dataset, solver, config, seed, date, final_loss, ...} (free-form)
    checksum        {"algorithm": "sha256", "value": hex} over every array (name, dtype, shape,
                    bytes) and the rest of the metadata (`content_checksum`); files written
                    before it existed have none and load with ``ModelFile.checksum`` None

Reading checks the checksum where there is one, so an edited file (``alpha`` changed in the
JSON, a weight changed in place) is refused, and the config's values (`check_config`).

Writing goes to a temporary file that replaces the target only when complete: a failed or
interrupted save never leaves a half-written model behind.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from snmode_drake.checks import check_positive

FORMAT = "snmode-drake model"
FORMAT_VERSION = 1
VARIANTS = ("snmode", "manek_kolter")
_META = "__meta__"


class ModelFileError(ValueError):
    """A model file that cannot be used, with the reason."""


@dataclass
class ModelFile:
    """The content of a model file: metadata and float64 (or saved dtype) arrays;
    ``checksum`` is the verified SHA-256 (hex) or None for a file written before checksums."""

    meta: dict
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    checksum: str | None = None

    @property
    def variant(self) -> str:
        return self.meta["variant"]


def content_checksum(meta: dict, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 (hex) over ``arrays`` (sorted by name: name, dtype, shape, C-order bytes) and
    ``meta`` without its ``checksum`` entry (canonical JSON: sorted keys, no spaces)."""
    import hashlib

    h = hashlib.sha256()
    for k in sorted(arrays):
        v = np.ascontiguousarray(arrays[k])
        h.update(json.dumps([k, v.dtype.str, list(v.shape)]).encode("utf-8"))
        h.update(v.tobytes())
    rest = {k: v for k, v in meta.items() if k != "checksum"}
    h.update(json.dumps(rest, sort_keys=True, separators=(",", ":")).encode("utf-8"))
    return h.hexdigest()


#: (key, lower bound, bound excluded) of the config values a model file must satisfy
_CONFIG_RULES = (
    ("hidden", 1, False),
    ("depth", 1, False),
    ("features", 1, False),
    ("feature_hidden", 1, False),
    ("icnn_hidden", 1, False),
    ("icnn_depth", 1, False),
    ("alpha", 0.0, True),
    ("eps", 0.0, True),
    ("rehu_d", 0.0, True),
)


def check_config(config, where: str = "config") -> None:
    """Raise ModelFileError naming the entry unless ``config`` has the architecture sizes as
    positive integers, ``alpha``, ``eps`` and ``rehu_d`` as finite numbers > 0 (the
    rules of `snmode_drake.model.snmode.SNMODEConfig`), and ``manek_kolter`` (and ``chart``,
    ``body_frame``, where present) a boolean."""

    if not isinstance(config, dict):
        raise ModelFileError(f"{where}: expected a mapping, got {type(config).__name__}")
    for key, lo, strict in _CONFIG_RULES:
        if key not in config:
            raise ModelFileError(f"{where}: lacks {key!r}")
        v = config[key]
        if isinstance(lo, int) and not isinstance(lo, bool):
            if not isinstance(v, int) or isinstance(v, bool) or v < lo:
                raise ModelFileError(f"{where}.{key}: must be a positive integer, got {v!r}")
            continue
        check_positive(f"{where}.{key}", v, zero_ok=not strict, error=ModelFileError)
    for key in ("chart", "body_frame"):
        if not isinstance(config.get(key, False), bool):
            raise ModelFileError(f"{where}.{key}: must be true or false, got {config[key]!r}")
    if not isinstance(config.get("manek_kolter"), bool):
        raise ModelFileError(
            f"{where}.manek_kolter: must be true or false, got {config.get('manek_kolter')!r}"
        )


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_model_file(path: str | os.PathLike, meta: dict, arrays: dict[str, np.ndarray]) -> Path:
    """Write ``arrays`` and ``meta`` (completed with format, version and array shapes)
    atomically to ``path``; returns the path."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ModelFileError(f"cannot write model file {path}: folder {path.parent} does not exist")
    if _META in arrays:
        raise ModelFileError(f"array name {_META!r} is reserved")
    arrays = {k: np.ascontiguousarray(v) for k, v in arrays.items()}
    for k, v in arrays.items():
        if v.dtype == object:
            raise ModelFileError(f"array {k!r} has dtype object; model files hold numbers only")
    meta = dict(meta)
    meta.update(
        format=FORMAT,
        format_version=FORMAT_VERSION,
        arrays={k: list(v.shape) for k, v in arrays.items()},
    )
    meta["checksum"] = {"algorithm": "sha256", "value": content_checksum(meta, arrays)}
    blob = np.frombuffer(json.dumps(meta, indent=1, sort_keys=True).encode("utf-8"), np.uint8)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, **arrays, **{_META: blob})
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; a model file is no secret
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def read_model_file(path: str | os.PathLike) -> ModelFile:
    """Read and check a model file. Raises FileNotFoundError or ModelFileError (naming the
    problem: not a zip archive, truncated/corrupted, unknown format version, arrays that
    disagree with the metadata, a checksum that does not match the content, config values out
    of range)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file not found: {path}")
    if not zipfile.is_zipfile(path):
        with path.open("rb") as fh:
            head = fh.read(16)
        if head.startswith(b"PK\x03\x04"):
            raise ModelFileError(
                f"{path}: not a readable model file: a zip archive without its directory "
                "(truncated or corrupted?)"
            )
        raise ModelFileError(
            f"{path}: not a model file: a model file is an .npz (zip) archive, this one is not "
            f"(it starts with {head!r})"
        )
    try:
        with np.load(path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in npz.files}
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as e:
        raise ModelFileError(
            f"{path}: not a readable model file (truncated or corrupted?): {e}"
        ) from None
    if _META not in arrays:
        raise ModelFileError(f"{path}: no {_META} entry; not an snmode-drake model file")
    try:
        meta = json.loads(arrays.pop(_META).tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ModelFileError(f"{path}: metadata is not valid JSON: {e}") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise ModelFileError(f"{path}: not an snmode-drake model file (format {meta!r:.60})")
    version = meta.get("format_version")
    if version != FORMAT_VERSION:
        raise ModelFileError(
            f"{path}: unknown model file format version {version!r} (this snmode-drake reads "
            f"version {FORMAT_VERSION})"
        )
    for key in ("variant", "manifold", "config", "x_e", "arrays"):
        if key not in meta:
            raise ModelFileError(f"{path}: metadata lacks {key!r}")
    if meta["variant"] not in VARIANTS:
        raise ModelFileError(f"{path}: unknown variant {meta['variant']!r}")
    declared = {k: tuple(v) for k, v in meta["arrays"].items()}
    present = {k: tuple(v.shape) for k, v in arrays.items()}
    if declared != present:
        missing = sorted(set(declared) - set(present))
        extra = sorted(set(present) - set(declared))
        wrong = sorted(k for k in set(declared) & set(present) if declared[k] != present[k])
        detail = "; ".join(
            s
            for s in (
                f"missing {missing}" if missing else "",
                f"undeclared {extra}" if extra else "",
                ", ".join(f"{k} is {present[k]} but metadata says {declared[k]}" for k in wrong),
            )
            if s
        )
        raise ModelFileError(f"{path}: arrays disagree with the metadata: {detail}")
    for k, v in arrays.items():
        if not np.issubdtype(v.dtype, np.number):
            raise ModelFileError(f"{path}: array {k!r} is not numeric ({v.dtype})")
        if not np.all(np.isfinite(v)):
            raise ModelFileError(f"{path}: array {k!r} contains non-finite values")
    if "x_e" not in arrays or not np.array_equal(arrays["x_e"], np.asarray(meta["x_e"])):
        raise ModelFileError(
            f"{path}: the equilibrium x_e in the arrays disagrees with the metadata"
        )
    checksum = None
    if "checksum" in meta:
        rec = meta["checksum"]
        if not isinstance(rec, dict) or rec.get("algorithm") != "sha256":
            raise ModelFileError(f"{path}: unknown checksum record {rec!r:.80}")
        checksum = content_checksum(meta, arrays)
        if checksum != rec.get("value"):
            raise ModelFileError(
                f"{path}: checksum mismatch: the metadata or the arrays were changed after the "
                "file was written (retrain, or save the model again to accept the change)"
            )
    check_config(meta["config"], f"{path}: config")
    return ModelFile(meta=meta, arrays=arrays, checksum=checksum)
