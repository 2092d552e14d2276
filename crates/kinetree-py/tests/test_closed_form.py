"""Closed-form IK from Python: every solution of a UR-type arm's pose, each
reproducing the pose by FK (kinetree's and Pinocchio's), the drawn q among
them; the structure of a chain; refusals with the reason."""

import json

import numpy as np
import pytest

import kinetree


def test_every_solution_of_a_ur_type_arm():
    model = kinetree.load("builtin:arm6")
    q = np.array([0.4, -1.0, 1.2, -0.5, 0.8, 0.3])
    target = kinetree.frame_placement(model, q, "tool0")
    out = kinetree.ik_all_solutions(model, "tool0", target, base="base_link", seed=q)
    assert out["family"] == "three_parallel"
    assert out["reachable"] and not out["singular"]
    k = out["q"].shape[0]
    assert 2 <= k <= 8 and out["q"].shape == (k, model.nq)
    np.testing.assert_allclose(out["q"][0], q, atol=1e-9)  # nearest the seed first
    poses = kinetree.frame_placements(model, out["q"], "tool0")
    np.testing.assert_allclose(poses, np.broadcast_to(target, poses.shape), atol=1e-10)
    assert (out["position_error"] < 1e-10).all() and (out["rotation_error"] < 1e-10).all()
    every = kinetree.ik_all_solutions(model, "tool0", target, base="base_link", all_turns=True)
    assert every["q"].shape[0] == 64 * k
    # The IK solver's closed form gives the one nearest the seed.
    r = kinetree.ik(model, "tool0", target, seed=np.zeros(6), solver="closed-form")
    assert r.converged and r.iterations == 0


def test_structure_and_refusals():
    model = kinetree.load("builtin:arm6")
    s = kinetree.chain_structure(model, "base_link", "tool0")
    assert s["closed_form"] and s["family"] == "three_parallel"
    assert len(s["joints"]) == 6 and len(s["axes"]) == 6
    assert any(r["relation"] == "parallel" and len(r["joints"]) == 3 for r in s["relations"])
    chain10 = kinetree.load("builtin:chain10")
    s = kinetree.chain_structure(chain10, "l0", "tip")
    assert not s["closed_form"] and "10 joints" in s["description"]
    with pytest.raises(kinetree.InputError, match="not closed-form"):
        kinetree.ik_all_solutions(chain10, "tip", np.eye(4))
    with pytest.raises(kinetree.InputError, match="4, 4"):
        kinetree.ik_all_solutions(model, "tool0", np.zeros(3))


def test_ur5_corpus_targets_against_pinocchio(corpus):
    pin = pytest.importorskip("pinocchio")
    path = corpus / "urdf" / "ur5_robot.urdf"
    model = kinetree.load(str(path))
    pmodel = pin.buildModelFromUrdf(str(path))
    pdata = pmodel.createData()
    tip = pmodel.getFrameId("tool0")
    lines = (corpus / "ik" / "ur5_robot.jsonl").read_text().splitlines()[:200]
    for line in lines:
        case = json.loads(line)
        target = np.eye(4)
        target[:3, :3] = case["target"]["rotation"]
        target[:3, 3] = case["target"]["translation"]
        out = kinetree.ik_all_solutions(model, "tool0", target, base="base_link")
        own = model.q_from_dict(case["q_true"])
        found = False
        for q in out["q"]:
            pin.framesForwardKinematics(pmodel, pdata, q)
            placed = pdata.oMf[tip]
            assert np.abs(placed.translation - target[:3, 3]).max() < 1e-10
            assert np.abs(placed.rotation - target[:3, :3]).max() < 1e-10
            gap = np.abs((q - own + np.pi) % (2 * np.pi) - np.pi)
            found |= bool(gap.max() < 1e-6)
        assert found
