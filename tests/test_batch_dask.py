"""live-motion batch --dask: the same outputs from a dask.distributed cluster
(a LocalCluster of two worker processes started here) as from the process
pool, and no file lost when a worker is killed mid-batch."""
from __future__ import annotations

import os
import signal

import pytest

from live import cli
from live.corpus import Settings, connect, discover, run_batch, runner_for
from tests.support.corpus import SHORT, by_input, output_tree, small_corpus

distributed = pytest.importorskip("distributed")

pytestmark = [pytest.mark.slow, pytest.mark.realtime]
FPS = "10"


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=40) as local:
        yield local


def test_a_cluster_writes_the_same_bytes_as_the_process_pool(cluster, tmp_path):
    corpus = small_corpus(tmp_path / "in")
    pool_out, dask_out = tmp_path / "pool", tmp_path / "dask"
    assert cli.main(["batch", str(corpus), "--out", str(pool_out), "--jobs", "2",
                     "--fps", FPS]) == 0
    assert cli.main(["batch", str(corpus), "--out", str(dask_out), "--dask",
                     cluster.scheduler_address, "--fps", FPS]) == 0
    pooled, clustered = output_tree(pool_out), output_tree(dask_out)
    assert len(pooled) == 9 and pooled == clustered
    assert {k: r["status"] for k, r in by_input(pool_out).items()} == \
        {k: r["status"] for k, r in by_input(dask_out).items()}


def test_a_worker_killed_mid_batch_loses_no_file(cluster, tmp_path):
    corpus = small_corpus(tmp_path / "in", SHORT)
    for copy in range(3):                        # a dozen files, so there is a mid-batch
        for name in SHORT:
            target = corpus / f"copy{copy}" / name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes((corpus / name).read_bytes())
    sources = discover([str(corpus)])
    client = connect(cluster.scheduler_address)
    killed = []

    def kill_a_busy_worker(record, done, total):
        if killed:
            return
        busy = [w for w, keys in client.processing().items() if keys]
        if busy:
            pids = client.run(os.getpid, workers=busy[:1])
            for pid in pids.values():
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)

    try:
        summary = run_batch(sources, tmp_path / "out", ("bvh", "npz"), Settings(fps=float(FPS)),
                            runner_for(1, client), on_record=kill_a_busy_worker)
    finally:
        client.close()
    assert killed                                  # a worker died with work on it
    assert summary.ok == len(sources) == 12 and summary.failed == 0
    records = by_input(tmp_path / "out")
    assert all(r["status"] == "ok" for r in records.values()) and len(records) == 12

    reference = tmp_path / "ref"
    run_batch(sources, reference, ("bvh", "npz"), Settings(fps=float(FPS)), runner_for(1))
    assert output_tree(tmp_path / "out") == output_tree(reference)
