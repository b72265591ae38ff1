"""Atomic file writes: the data goes to a temporary file in the target's folder, which then
replaces the target (`os.replace`), so a reader sees the old file or the new one, never half of
one, and a failed write leaves nothing behind. The file gets the permissions the umask gives
(`tempfile.mkstemp` makes 0600; results and reports are no secret)."""

from __future__ import annotations

import csv
import io
import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path


def umask() -> int:
    """The process's umask (read without changing it for good)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path: str | os.PathLike, data: bytes | str) -> Path:
    """Write ``data`` (text is UTF-8 encoded) to ``path`` atomically; the folder must exist.
    Returns the path."""
    path = Path(path)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_csv_atomic(
    path: str | os.PathLike, rows: Iterable[dict], fields: Sequence[str], **writer_options
) -> Path:
    """Write ``rows`` (dicts) as a CSV with the header ``fields`` to ``path`` atomically;
    ``writer_options`` go to `csv.DictWriter` (e.g. ``extrasaction="ignore"``,
    ``lineterminator="\\n"``). Returns the path."""
    buf = io.StringIO(newline="")
    writer = csv.DictWriter(buf, fieldnames=list(fields), **writer_options)
    writer.writeheader()
    writer.writerows(rows)
    return write_atomic(path, buf.getvalue())


def check_output(
    path: str | os.PathLike,
    flag: str = "--out",
    *,
    suffixes: Sequence[str] = (),
    force: bool = False,
) -> Path:
    """``path`` as a `Path` if a file can be written there, checked before any work starts;
    else ValueError naming ``flag`` (the option that gave it) and the problem: a suffix not in
    ``suffixes`` (case-insensitive; any when empty), a folder, a folder that does not exist or
    cannot be written, or a file that exists already unless ``force``."""
    p = Path(path)
    if suffixes and p.suffix.lower() not in [s.lower() for s in suffixes]:
        raise ValueError(f"{flag} {p}: give a {' or '.join(suffixes)} file name")
    if p.is_dir():
        raise ValueError(f"{flag} {p}: is a folder; give a file name")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"{flag} {p}: folder {parent} does not exist")
    _probe(parent, flag, p, "cannot write in")
    if p.exists() and not force:
        raise ValueError(f"{flag} {p}: exists; --force to replace it")
    return p


def check_output_dir(
    path: str | os.PathLike,
    flag: str = "--out",
    *,
    names: Sequence[str] = (),
    force: bool = False,
) -> Path:
    """``path`` as a `Path` if it is a folder that the files ``names`` can be written into, or
    one that can be made, checked before any work starts; else ValueError naming ``flag``
    and the problem: a file at ``path``; a folder that cannot be written, or where one of
    ``names`` is refused by `check_output` (a folder in the way, or a file that exists already
    unless ``force``); a folder that does not exist and cannot be made (the nearest folder
    above it that exists cannot be written). Nothing is made."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{flag} {p}: is a file, not a folder")
    if p.is_dir():
        _probe(p, flag, p, "cannot write in")
        for name in names:
            check_output(p / name, flag, force=force)
        return p
    missing = p
    while not missing.parent.exists() and missing.parent != missing:
        missing = missing.parent
    parent = missing.parent
    if not parent.is_dir():
        raise ValueError(f"{flag} {p}: {parent} is a file, not a folder")
    _probe(parent, flag, p, "cannot make it in")
    return p


def _probe(folder: Path, flag: str, p: Path, what: str) -> None:
    """ValueError ``{flag} {p}: {what} {folder} (why)`` unless a file can be made in
    ``folder`` (made and removed at once)."""
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{p.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(tmp)
    except OSError as e:
        raise ValueError(f"{flag} {p}: {what} {folder} ({e.strerror or e})") from None


def interrupted_path(path: str | os.PathLike) -> Path:
    """Where an interrupted run writes what it has instead of replacing the existing file
    ``path``: ``<stem>.interrupted<suffix>`` beside it."""
    p = Path(path)
    return p.with_name(f"{p.stem}.interrupted{p.suffix}")


def bad_input(message: str) -> int:
    """Print ``message`` to stderr and return 2, the exit status of bad input."""
    import sys

    print(message, file=sys.stderr)
    return 2
