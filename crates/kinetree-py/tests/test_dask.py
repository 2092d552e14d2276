"""The Dask helpers on a LocalCluster of 2 worker processes: results equal the
single-process calls."""

import os

import numpy as np
import pytest

import kinetree

try:
    from dask.distributed import Client, LocalCluster

    import kinetree.dask as kd
except ImportError:  # only outside CI: CI installs dask[distributed] and must run these
    if os.environ.get("CI"):
        raise
    Client = None


@pytest.fixture(scope="module")
def client():
    if Client is None:
        pytest.skip("dask[distributed] is not installed")
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def foot_heights(clip):
    """The lowest bone height over a clip's first second (a module-level function: it pickles)."""
    Q = clip.sample(np.linspace(0.0, min(1.0, clip.duration), 11))
    poses = kinetree.frame_placements(clip.model, Q, clip.bone_frames)
    return float(poses[:, :, 1, 3].min())


def test_batches_ik_and_clips_on_two_workers_equal_one_process(client, corpus):
    assert len(client.scheduler_info()["workers"]) == 2
    model = kinetree.load(str(corpus / "urdf" / "panda.urdf"))
    Q = np.stack([model.random(s) for s in range(2_500)])
    V = np.full((len(Q), model.nv), 0.2)
    want = kinetree.frame_placements(model, Q, "panda_link8")
    got = kd.map_batches(client, "frame_placements", model, Q, frame="panda_link8", chunk=600)
    assert np.array_equal(got, want)
    assert np.array_equal(kd.map_batches(client, "rnea", model, Q, V, V, chunk=700), kinetree.rnea(model, Q, V, V))
    targets = want[:60]
    solved = kd.ik(client, model, "panda_link8", targets, chunk=25, max_restarts=50, max_time_ms=200)
    here = kinetree.ik(model, "panda_link8", targets, max_restarts=50, max_time_ms=200)
    assert solved.converged.all() and np.array_equal(solved.q, here.q)
    paths = [corpus / "bvh" / f for f in ("rest.bvh", "sinusoidal.bvh", "test_simple.bvh")]
    assert kd.map_clips(client, paths, foot_heights) == [foot_heights(kinetree.load_clip(str(p))) for p in paths]
    with pytest.raises(kinetree.InputError):
        kd.map_batches(client, "load", model, Q)
