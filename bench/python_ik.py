"""Batch IK from Python on a corpus chain (the TRAC-IK protocol) beside
`kinetree ik-bench` in the same run, and the same targets ×K through a
2-worker Dask LocalCluster against one process.
Usage: python bench/python_ik.py [CORPUS] [CHAIN] [DASK_TARGETS]"""

import json
import subprocess
import sys
import time

import numpy as np

import kinetree


def main():
    corpus = sys.argv[1] if len(sys.argv) > 1 else "../shared/corpus"
    chain = sys.argv[2] if len(sys.argv) > 2 else "panda"
    dask_targets = int(sys.argv[3]) if len(sys.argv) > 3 else 200_000
    meta = json.load(open(f"{corpus}/ik/{chain}.meta.json"))
    lines = [json.loads(l) for l in open(f"{corpus}/ik/{chain}.jsonl")]
    model = kinetree.load(f"{corpus}/{meta['urdf']}")
    targets = np.zeros((len(lines), 4, 4))
    for k, l in enumerate(lines):
        targets[k, :3, :3] = l["target"]["rotation"]
        targets[k, :3, 3] = l["target"]["translation"]
        targets[k, 3, 3] = 1.0
    seed = model.q_from_dict(lines[0]["seed"]) if isinstance(lines[0]["seed"], dict) else None
    t = time.perf_counter()
    r = kinetree.ik(model, meta["tip"], targets, seed=seed, base=meta["base"], threads=1)
    seconds = time.perf_counter() - t
    # Success as the protocol counts it: FK of the answer within 1e-5 m and rad, within limits.
    poses = kinetree.frame_placements(model, r.q, [meta["base"], meta["tip"]])
    rel = np.einsum("nji,njk->nik", poses[:, 0, :3, :3], poses[:, 1, :3, :3])
    pos = np.einsum("nji,nj->ni", poses[:, 0, :3, :3], poses[:, 1, :3, 3] - poses[:, 0, :3, 3])
    dp = np.linalg.norm(pos - targets[:, :3, 3], axis=1)
    cos = np.clip((np.einsum("nij,nij->n", rel, targets[:, :3, :3]) - 1) / 2, -1, 1)
    within = ((r.q >= model.lower - 1e-12) & (r.q <= model.upper + 1e-12)).all(axis=1)
    ok = (dp <= 1e-5) & (np.arccos(cos) <= 1e-5) & within
    bench = json.loads(subprocess.run(["target/release/kinetree", "ik-bench", f"{corpus}/ik/{chain}.meta.json"],
                                      capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1])
    print(f"| {chain} | Python batch, 1 thread | {100 * ok.mean():.2f}% | {seconds / len(lines) * 1e6:.1f} µs |")
    print(f"| {chain} | kinetree ik-bench (same run) | {100 * bench['success_rate']:.2f}% | {bench['mean_us']:.1f} µs |")

    from dask.distributed import Client, LocalCluster

    import kinetree.dask as kd

    many = np.tile(targets, (dask_targets // len(targets), 1, 1))
    t = time.perf_counter()
    kinetree.ik(model, meta["tip"], many, seed=seed, base=meta["base"], threads=1)
    one_process = len(many) / (time.perf_counter() - t)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        kd.ik(client, model, meta["tip"], many[:2000], seed=seed, base=meta["base"], threads=1)  # warm the workers
        t = time.perf_counter()
        kd.ik(client, model, meta["tip"], many, seed=seed, base=meta["base"], threads=1, chunk=10_000)
        cluster_rate = len(many) / (time.perf_counter() - t)
    print(f"| {chain} ×{len(many)} | one process, 1 thread | {one_process:.3g} targets/s |")
    print(f"| {chain} ×{len(many)} | Dask LocalCluster, 2 workers × 1 thread | {cluster_rate:.3g} targets/s ({cluster_rate / one_process:.2f}×) |")


# Dask's worker processes import this file: the work runs only when it is the script.
if __name__ == "__main__":
    main()
