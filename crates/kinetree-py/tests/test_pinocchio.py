"""The same states through kinetree and Pinocchio (the `pin` package), live:
placements, Jacobians and dynamics agree to 1e-9, fixed and floating base."""

import os

import numpy as np
import pytest

import kinetree

try:
    import pinocchio as pin
except ImportError:  # only outside CI: CI installs pin and must run these
    if os.environ.get("CI"):
        raise
    pin = None

TOLERANCE = 1e-9
ROBOTS = ["panda", "ur5_robot", "talos_reduced", "human", "solo12"]


def close(got, want, what):
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    scale = max(1.0, float(np.abs(want).max(initial=0.0)))
    err = float(np.abs(got - want).max(initial=0.0))
    assert err <= TOLERANCE * scale, f"{what}: off by {err:.3e}"


@pytest.mark.skipif(pin is None, reason="pin is not installed (pip install pin)")
@pytest.mark.parametrize("floating", [False, True])
@pytest.mark.parametrize("robot", ROBOTS)
def test_kinetree_agrees_with_pinocchio(corpus, robot, floating):
    path = str(corpus / "urdf" / f"{robot}.urdf")
    model = kinetree.load(path, floating_base=floating)
    pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if floating else pin.buildModelFromUrdf(path)
    pd = pm.createData()
    assert pm.nv == model.nv
    # kinetree's q and v in Pinocchio's order, joint by joint.
    q_at = dict(zip(model.joint_names, model.joint_q_index))
    v_at = dict(zip(model.joint_names, model.joint_v_index))
    names = list(pm.names)[1:]
    assert sorted(names) == sorted(model.joint_names)
    v_perm = np.concatenate([np.arange(v_at[n], v_at[n] + pm.joints[pm.getJointId(n)].nv) for n in names])
    assert pm.nq == model.nq
    q_perm = np.concatenate([np.arange(q_at[n], q_at[n] + pm.joints[pm.getJointId(n)].nq) for n in names])
    rng = np.random.default_rng(7)
    links = [f.name for f in pm.frames if f.type == pin.FrameType.BODY and model.frame_id(f.name) is not None]
    tip = links[-1]
    for k in range(4):
        q = model.random(11 + k)
        v, a = rng.uniform(-1, 1, model.nv), rng.uniform(-1, 1, model.nv)
        pq, pv, pa = q[q_perm], v[v_perm], a[v_perm]
        pin.forwardKinematics(pm, pd, pq)
        pin.updateFramePlacements(pm, pd)
        poses = kinetree.frame_placements(model, q, links)
        for link, pose in zip(links, poses):
            close(pose, pd.oMf[pm.getFrameId(link)].homogeneous, f"{robot}[{k}] {link}")
        for ref, pref in [("local_world_aligned", pin.LOCAL_WORLD_ALIGNED), ("world", pin.WORLD), ("local", pin.LOCAL)]:
            J = pin.computeFrameJacobian(pm, pd, pq, pm.getFrameId(tip), pref)
            close(kinetree.frame_jacobian(model, q, tip, ref)[:, v_perm], J, f"{robot}[{k}] J {ref}")
        close(kinetree.rnea(model, q, v, a)[v_perm], pin.rnea(pm, pd, pq, pv, pa), f"{robot}[{k}] rnea")
        close(kinetree.gravity_torque(model, q)[v_perm], pin.computeGeneralizedGravity(pm, pd, pq), f"{robot}[{k}] g")
        close(kinetree.nonlinear_effects(model, q, v)[v_perm], pin.nonLinearEffects(pm, pd, pq, pv), f"{robot}[{k}] nle")
        close(kinetree.aba(model, q, v, a)[v_perm], pin.aba(pm, pd, pq, pv, pa), f"{robot}[{k}] aba")
        M = pin.crba(pm, pd, pq)
        M = np.triu(M) + np.triu(M, 1).T
        close(kinetree.crba(model, q)[np.ix_(v_perm, v_perm)], M, f"{robot}[{k}] M")
        close(kinetree.center_of_mass(model, q), pin.centerOfMass(pm, pd, pq), f"{robot}[{k}] com")
        close(kinetree.kinetic_energy(model, q, v), pin.computeKineticEnergy(pm, pd, pq, pv), f"{robot}[{k}] T")
