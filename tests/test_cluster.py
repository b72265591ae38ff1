"""snmode verify on a real local Dask cluster: the single-machine report, bad addresses refused."""

from __future__ import annotations

import pytest

import snmode_drake
from snmode_drake.cli import main
from snmode_drake.manifolds import get_manifold
from snmode_drake.model.snmode import SNMODE
from snmode_drake.runtime.verify import verify

distributed = pytest.importorskip("distributed")
from snmode_drake.runtime import cluster  # noqa: E402


@pytest.fixture(scope="module")
def model_file(tmp_path_factory):
    m = get_manifold("R3xS3")
    model = SNMODE(m, m.random_point(rng=0, scale=0.5), seed=0)
    demos = m.random_point(2, 30, rng=1)
    return model.save(tmp_path_factory.mktemp("cl") / "m.npz", demos=demos)


def test_verify_on_two_worker_processes_gives_the_single_machine_report(model_file):
    rt = snmode_drake.load_model(model_file)
    client = cluster.connect("local:2")
    try:
        workers = client.scheduler_info()["workers"]
        assert len(workers) == 2 and all(w["nthreads"] == 1 for w in workers.values())
        remote = verify(rt, points=5000, client=client)
    finally:
        cluster.close(client)
    here = verify(rt, points=5000, threads=1)
    assert remote["points"] == here["points"] > 5000  # with the recorded demos
    assert remote["checks"] == here["checks"]
    assert remote["worst (L_f V + alpha V)"] == here["worst (L_f V + alpha V)"]
    assert remote["worst (finite difference)"] == here["worst (finite difference)"]


@pytest.mark.parametrize("address", ["", "local:0", "local:two", "local:-1"])
def test_bad_cluster_addresses_are_refused(address, model_file, capsys):
    with pytest.raises(ValueError, match="--cluster"):
        cluster.connect(address)
    assert main(["verify", str(model_file), "--points", "100", "--cluster", address]) == 2
    assert "--cluster" in capsys.readouterr().err
