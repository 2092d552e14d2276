"""Python calls of kinetree beside Pinocchio's (`pin`), in the same run:
per call (the overhead a user feels) and in batches against a Python loop.
Usage: python bench/python_calls.py [CORPUS]   (needs the kinetree package and pin)"""

import sys
import time

import numpy as np
import pinocchio as pin

import kinetree

corpus = sys.argv[1] if len(sys.argv) > 1 else "../shared/corpus"


def per_call(f, n=20000):
    """One round's time per call (µs)."""
    t = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t) / n * 1e6


def fastest_alternating(p, k, rounds=15):
    """The fastest round of each, rounds of the two alternating: this VM's
    speed drifts within seconds, and alternating exposes both to the same."""
    tp, tk = float("inf"), float("inf")
    for _ in range(rounds):
        tp = min(tp, per_call(p))
        tk = min(tk, per_call(k))
    return tp, tk


print("| model | call | Pinocchio (µs) | kinetree (µs) | kinetree / Pinocchio |")
print("|---|---|---:|---:|---:|")
for robot in ["panda", "ur5_robot", "talos_reduced"]:
    path = f"{corpus}/urdf/{robot}.urdf"
    model = kinetree.load(path)
    pm = pin.buildModelFromUrdf(path)
    pd = pm.createData()
    q = model.random(3)
    v, a = np.full(model.nv, 0.3), np.full(model.nv, -0.2)
    tip = [f.name for f in pm.frames if f.type == pin.FrameType.BODY][-1]
    fid = pm.getFrameId(tip)
    # The same q in Pinocchio's joint order (the same order for these robots' URDFs).
    assert list(pm.names)[1:] == model.joint_names

    def pin_placement():
        pin.forwardKinematics(pm, pd, q)
        pin.updateFramePlacement(pm, pd, fid)
        return pd.oMf[fid].homogeneous

    rows = [
        ("frame_placement", pin_placement, lambda: kinetree.frame_placement(model, q, tip)),
        (f"frame_jacobian ({tip})", lambda: pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED),
         lambda: kinetree.frame_jacobian(model, q, tip)),
        ("rnea", lambda: pin.rnea(pm, pd, q, v, a), lambda: kinetree.rnea(model, q, v, a)),
    ]
    # The last link is not always at the end of a chain (talos: its IMU, two
    # joints from the root): the Jacobian of the deepest link as well.
    bodies = [f for f in pm.frames if f.type == pin.FrameType.BODY]
    deep = max(bodies, key=lambda f: len(pm.supports[f.parentJoint])).name
    if deep != tip:
        did = pm.getFrameId(deep)
        rows.insert(2, (f"frame_jacobian ({deep})",
                        lambda: pin.computeFrameJacobian(pm, pd, q, did, pin.LOCAL_WORLD_ALIGNED),
                        lambda: kinetree.frame_jacobian(model, q, deep)))
    for name, p, k in rows:
        tp, tk = fastest_alternating(p, k)
        print(f"| {robot} | {name} | {tp:.2f} | {tk:.2f} | {tk / tp:.2f} |")

print()
print("| batch (panda, 100 000 configurations) | Python loop over Pinocchio (configs/s) | kinetree 1 thread (configs/s) | × loop | kinetree 2 threads (configs/s) | 2 threads / 1 |")
print("|---|---:|---:|---:|---:|---:|")
path = f"{corpus}/urdf/panda.urdf"
model = kinetree.load(path)
pm = pin.buildModelFromUrdf(path)
pd = pm.createData()
n = 100_000
Q = np.stack([model.random(s) for s in range(n)])
V = np.full((n, model.nv), 0.3)
A = np.full((n, model.nv), -0.2)
fid = pm.getFrameId("panda_link8")


def best(f, rounds=5):
    return min(_timed(f) for _ in range(rounds))


def _timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def loop_placements():
    for q in Q[:10_000]:
        pin.forwardKinematics(pm, pd, q)
        pin.updateFramePlacement(pm, pd, fid)
        pd.oMf[fid].homogeneous


def loop_rnea():
    for q, v, a in zip(Q[:10_000], V[:10_000], A[:10_000]):
        pin.rnea(pm, pd, q, v, a)


for name, loop, batch in [
    ("frame_placements", loop_placements, lambda t: kinetree.frame_placements(model, Q, "panda_link8", threads=t)),
    ("rnea", loop_rnea, lambda t: kinetree.rnea(model, Q, V, A, threads=t)),
]:
    loop_rate = 10_000 / best(loop, 3)
    one = n / best(lambda: batch(1))
    two = n / best(lambda: batch(2))
    print(f"| {name} | {loop_rate:.3g} | {one:.3g} | {one / loop_rate:.1f} | {two:.3g} | {two / one:.2f} |")
