"""kinetree.retarget: the project's walk onto itself comes back, onto the
built-in humanoid stays within limits with its feet held; the report and
errors are as the CLI's."""

import os

import numpy as np
import pytest

import kinetree

HERE = os.path.dirname(__file__)
WALK = os.path.join(HERE, "..", "..", "..", "tests", "data", "bvh", "walk.bvh")


def test_the_walk_onto_itself_comes_back():
    clip = kinetree.load_clip(WALK)
    out = kinetree.retarget(clip, clip.model, contacts=False)
    assert out["q"].shape == (61, clip.model.nq)
    assert out["report"]["mode"] == "character"
    source = clip.sample(out["t"])
    frame = clip.model.frame_names.index("LeftFoot")
    a = kinetree.frame_placements(clip.model, source, frame)
    b = kinetree.frame_placements(clip.model, out["q"], frame)
    assert np.abs(a - b).max() < 1e-6 * 190


def test_onto_the_humanoid_within_limits_feet_held():
    clip = kinetree.load_clip(WALK)
    robot = kinetree.load("builtin:humanoid")
    out = kinetree.retarget(clip, robot, frames=(0, 40))
    q = out["q"]
    assert q.shape == (40, robot.nq)
    assert np.all(q >= robot.lower - 1e-9) and np.all(q <= robot.upper + 1e-9)
    r = out["report"]
    assert r["mode"] == "robot" and r["limit_violations"] == 0
    assert len(r["contact_phases"]) >= 2
    assert r["max_slip"] < 0.005
    names = [m["target"] for m in r["map"]]
    assert "left_foot" in names and "pelvis" in names


def test_a_map_dict_and_its_errors():
    clip = kinetree.load_clip(WALK)
    robot = kinetree.load("builtin:humanoid")
    good = {"bodies": [{"source": "LeftFoot", "target": "left_foot", "contact": True}]}
    out = kinetree.retarget(clip, robot, map=good, frames=(0, 5))
    assert out["q"].shape == (5, robot.nq)
    with pytest.raises(kinetree.KinetreeError, match="did you mean `LeftFoot`"):
        kinetree.retarget(clip, robot, map={"bodies": [{"source": "LeftFot", "target": "left_foot"}]})
    with pytest.raises(ValueError, match="unknown field"):
        kinetree.retarget(clip, robot, map={"bodys": []})
    with pytest.raises(ValueError, match="mode"):
        kinetree.retarget(clip, robot, mode="puppet")
    with pytest.raises(ValueError, match="no left_foot found on the target"):
        kinetree.retarget(clip, kinetree.load("builtin:arm6"))
