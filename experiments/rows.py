"""The experiments' result rows: dataset names, reading ``results/*.csv`` and picking the
latest row per job. What `experiments.lasa` writes and the report reads; imports nothing of
either."""

from __future__ import annotations

import csv
from pathlib import Path


def dataset_name(family: str, shape: str) -> str:
    """``rlasa2-s3`` + ``GShape`` -> ``rlasa2-s3:GShape``; a family with a preset,
    ``rlasa2-s3:legible``, -> ``rlasa2-s3:GShape:legible``."""
    fam, _, preset = family.partition(":")
    return f"{fam}:{shape}" + (f":{preset}" if preset else "")


def split_name(dataset: str) -> tuple[str, str]:
    """Inverse of `dataset_name`: (family, shape)."""
    parts = dataset.split(":")
    return (parts[0] + "".join(f":{p}" for p in parts[2:]), parts[1])


def read_rows(path: Path) -> list[dict]:
    path = Path(path)
    if not path.is_file():
        return []
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def key(row: dict) -> tuple:
    return (
        row["dataset"],
        row["solver"],
        row["strategy"],
        str(row["seed"]),
        str(row.get("fine_tune_steps") or ""),
    )


def latest(rows: list[dict]) -> list[dict]:
    """One row per (dataset, solver, strategy, seed, fine-tuning): the latest by date (a job
    retrained with another recipe into another CSV supersedes the older row), in the order of
    the rows' first appearance."""
    last: dict[tuple, dict] = {}
    for r in rows:
        k = key(r)
        if k not in last or r["date"] >= last[k]["date"]:
            last[k] = r
    return list(last.values())
