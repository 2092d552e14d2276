"""Manipulability against numpy's SVD of the Jacobian, the workspace's
invariants, and motion written to BVH and glb read back to the same poses."""

import numpy as np
import pytest

import kinetree


@pytest.fixture(scope="module")
def arm():
    return kinetree.load("builtin:arm6")


def test_manipulability_is_the_jacobians_singular_values(arm):
    q = arm.random(4)
    c = kinetree.manipulability(arm, q, "tool0")
    s = np.linalg.svd(kinetree.frame_jacobian(arm, q, "tool0"), compute_uv=False)
    np.testing.assert_allclose(c["singular_values"], s, rtol=1e-10, atol=1e-12)
    assert c["manipulability"] == pytest.approx(np.prod(s), rel=1e-9)
    assert c["condition_number"] == pytest.approx(s[0] / s[-1], rel=1e-9)
    position = kinetree.manipulability(arm, q, "tool0", rows="position")
    s3 = np.linalg.svd(kinetree.frame_jacobian(arm, q, "tool0")[:3], compute_uv=False)
    np.testing.assert_allclose(position["singular_values"], s3, rtol=1e-10, atol=1e-12)
    with pytest.raises(kinetree.InputError, match="rows"):
        kinetree.manipulability(arm, q, "tool0", rows="some")


def test_workspace_is_reproducible_and_holds_its_points(arm):
    a = kinetree.workspace(arm, "tool0", samples=40_000, max_samples=160_000, seed=3, keep_points=True, threads=1)
    b = kinetree.workspace(arm, "tool0", samples=40_000, max_samples=160_000, seed=3, keep_points=True, threads=2)
    assert np.array_equal(a["voxels"], b["voxels"]) and np.array_equal(a["counts"], b["counts"])
    assert a["volume"] > 0 and a["volume"] >= a["reached_volume"] * 0.999
    points = a["points"]
    assert points.shape[1] == 3 and len(points) > 0
    assert (points >= a["min"] - 1e-12).all() and (points <= a["max"] + 1e-12).all()
    assert np.linalg.norm(points, axis=1).max() == pytest.approx(a["reach"], rel=1e-12)
    # Every point lies in a voxel the map counts.
    cells = {tuple(v) for v in a["voxels"]}
    assert all(tuple(np.floor(p / a["voxel"]).astype(int)) in cells for p in points[:500])
    assert a["counts"].sum() == a["samples"]
    # The frame's pose at random configurations lies within the sampled box (to a voxel).
    Q = np.stack([arm.random(1000 + k) for k in range(200)])
    p = kinetree.frame_placements(arm, Q, "tool0")[:, :3, 3]
    assert (p >= a["min"] - a["voxel"]).all() and (p <= a["max"] + a["voxel"]).all()


@pytest.mark.parametrize("suffix", [".bvh", ".glb"])
def test_motion_written_reads_back_as_the_same_poses(tmp_path, suffix):
    model = kinetree.load("builtin:humanoid")
    Q = np.stack([model.random(k) for k in range(5)])
    path = tmp_path / f"motion{suffix}"
    kinetree.save_motion(model, Q, str(path), fps=10.0)
    clip = kinetree.load_clip(str(path))
    # glTF stores key times as float32.
    assert clip.duration == pytest.approx(0.4, abs=1e-6)
    back = clip.sample(np.arange(5) / 10.0)
    got = kinetree.frame_placements(clip.model, back, clip.bone_frames)[..., :3, 3]
    # Each bone of the file is one of the model's links: the same world positions.
    names = model.frame_names
    want = kinetree.forward_kinematics(model, Q)[..., :3, 3]
    matched = [b for b, bone in enumerate(clip.bone_names) if bone in names]
    assert len(matched) >= len(model.joint_names) // 2, clip.bone_names
    for b in matched:
        want_b = want[:, names.index(clip.bone_names[b])]
        np.testing.assert_allclose(got[:, b], want_b, atol=1e-5)


def test_writing_refuses_what_it_cannot_write(tmp_path, arm):
    with pytest.raises(kinetree.InputError, match=".bvh or .glb"):
        kinetree.save_motion(arm, arm.neutral()[None], str(tmp_path / "x.fbx"))
    with pytest.raises(kinetree.InputError, match="fps"):
        kinetree.save_motion(arm, arm.neutral()[None], str(tmp_path / "x.bvh"), fps=0)
    with pytest.raises(FileNotFoundError):
        kinetree.save_motion(arm, arm.neutral()[None], str(tmp_path / "no" / "x.bvh"))


def test_a_passive_pendulum_keeps_its_energy_and_matches_aba():
    model = kinetree.load("builtin:planar2")
    q0 = np.array([0.4, -0.3])
    out = kinetree.simulate(model, q0, duration=0.5, dt=1e-3, every=10)
    assert out["q"].shape == (51, model.nq) and out["t"][-1] == pytest.approx(0.5)
    # RK4 at 1 ms keeps a conservative double pendulum's energy.
    assert np.ptp(out["energy"]) < 1e-6 * max(1.0, abs(out["energy"][0]))
    # The first steps follow the accelerations ABA gives.
    a0 = kinetree.aba(model, q0, np.zeros(model.nv), np.zeros(model.nv))
    first = kinetree.simulate(model, q0, duration=1e-3, dt=1e-3)
    np.testing.assert_allclose(first["v"][1], a0 * 1e-3, rtol=1e-3, atol=1e-9)


def test_pd_control_holds_a_target_and_gravity_compensation_holds_still():
    arm = kinetree.load("builtin:arm6")
    target = arm.random(2) * 0.5
    held = kinetree.simulate(arm, arm.neutral(), duration=3.0, dt=1e-3, controller="pd", target=target,
                             omega=10.0, every=100)
    np.testing.assert_allclose(held["q"][-1], target, atol=1e-3)
    still = kinetree.simulate(arm, target, duration=0.5, controller="gravity_compensation", every=50)
    np.testing.assert_allclose(still["q"][-1], target, atol=1e-6)


def test_a_dropped_body_lands_on_the_ground_and_its_contacts_are_reported():
    model = kinetree.load("builtin:humanoid", floating_base=True)
    q0 = model.neutral()
    root = model.joint_q_index[model.joint_names.index("root_joint")]
    q0[root + 2] += 1.5
    out = kinetree.simulate(model, q0, duration=1.5, dt=1e-3, contacts=True, every=50)
    assert len(out["contact_step"]) > 0
    assert (out["contact_normal"][:, 2] > 0.99).all()          # the ground faces +z
    assert out["contact_point"][:, 2].min() > -0.05            # nothing sinks in
    last = out["contact_step"] == out["contact_step"].max()
    weight = model.total_mass * 9.81
    assert out["contact_force"][last, 2].sum() == pytest.approx(weight, rel=0.5)
    with pytest.raises(kinetree.InputError, match="controller"):
        kinetree.simulate(model, q0, controller="mpc")
