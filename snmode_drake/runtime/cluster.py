"""Work that outgrows one machine, on the workers of a Dask distributed cluster.

``snmode verify MODEL --cluster ADDRESS`` splits the certificate's points across the workers of
a running Dask cluster (``ADDRESS`` its scheduler, e.g. ``tcp://10.0.0.5:8786``) or of a local
one it starts (``local``, ``local:N`` for N worker processes). Why Dask: a mature Python-native
engine that runs the same numpy functions unchanged on a laptop's processes and on a cluster's
machines, with one optional dependency (``pip install 'snmode-drake[cluster]'``); Ray would do as
well but brings its own object store and runtime for what is a map over arrays here.

The model file travels as bytes (a few hundred kB, sent to each worker once), so the workers need
no shared file system; each worker loads it once and computes its chunks on one thread
(`snmode_drake.runtime.parallel`), so every chunk's numbers are those of the single-machine run.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

#: worker processes of ``--cluster local`` without a count: the CPUs available
LOCAL = "local"

_models: dict[str, object] = {}  # on a worker: the models it loaded, by SHA-256 of the file


def _import_distributed():
    try:
        import distributed
    except ImportError:
        raise ImportError(
            "--cluster needs Dask distributed: pip install 'snmode-drake[cluster]'"
        ) from None
    return distributed


def connect(address: str):
    """A ``distributed.Client`` for ``address``: ``local`` or ``local:N`` starts a cluster of N
    single-threaded worker processes on this machine (default: the CPUs available, closed with
    the client); anything else is the address of a running scheduler. ValueError for a bad
    address or worker count; ImportError (with the install command) without Dask."""
    if not isinstance(address, str) or not address.strip():
        raise ValueError(
            f"--cluster: expected 'local', 'local:N' or a scheduler address, got {address!r}"
        )
    distributed = _import_distributed()
    name, _, count = address.partition(":")
    if name == LOCAL:
        from snmode_drake.runtime.parallel import available_cpus

        try:
            n = int(count) if count else available_cpus()
        except ValueError:
            n = 0
        if n < 1:
            raise ValueError(f"--cluster: local:N needs a positive worker count, got {address!r}")
        cluster = distributed.LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=40,  # logging.ERROR
        )
        client = distributed.Client(cluster)
        client._snmode_cluster = cluster  # closed with the client (`close`)
        return client
    return distributed.Client(address, timeout=30)


def close(client) -> None:
    """Close ``client`` and the local cluster `connect` started for it, if any."""
    cluster = getattr(client, "_snmode_cluster", None)
    client.close()
    if cluster is not None:
        cluster.close()


def _model_on_worker(data: bytes, digest: str):
    model = _models.get(digest)
    if model is None:
        from snmode_drake.runtime import load_model

        fd, path = tempfile.mkstemp(suffix=".npz", prefix="snmode-")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
            model = load_model(path, allow_unstable=True)
        finally:
            os.unlink(path)
        _models[digest] = model
    return model


def _run(fn, data: bytes, digest: str, chunk: np.ndarray):
    return fn(_model_on_worker(data, digest), chunk)


def map_model(client, model, fn: Callable, chunks: Sequence[np.ndarray], bar=None) -> list:
    """``[fn(model, c) for c in chunks]`` on the cluster's workers, in order: ``fn`` a
    module-level function (it is pickled), ``model`` a `snmode_drake.runtime.Model` read from a
    file (its bytes are sent once per worker). ``bar``: a tqdm bar advanced by each chunk's
    rows as it returns."""
    distributed = _import_distributed()
    data = Path(model.path).read_bytes()
    digest = hashlib.sha256(data).hexdigest()
    [blob] = client.scatter([data], broadcast=True)
    parts = client.scatter(list(chunks))  # the points travel as data, not inside the task graph
    n = len(parts)
    futures = client.map(_run, [fn] * n, [blob] * n, [digest] * n, parts, pure=False)
    index = {f.key: i for i, f in enumerate(futures)}
    out = [None] * len(chunks)
    for fut in distributed.as_completed(futures):
        i = index[fut.key]
        out[i] = fut.result()
        if bar is not None:
            bar.update(len(chunks[i]))
    return out
