"""BVH and glTF motion through the Python API against the corpus's
independent references (numpy for BVH, three.js-checked for glTF), at the
references' own precision (1e-6 and 1e-5 of the model's size)."""

import json

import numpy as np
import pytest

import kinetree
from conftest import CORPUS

BVH = sorted(p.name for p in (CORPUS / "bvh-reference").glob("*.json"))
GLTF = sorted(p.name for p in (CORPUS / "gltf-reference").glob("*.json"))


def test_the_corpus_has_motion_references(corpus):
    assert len(BVH) >= 8 and len(GLTF) >= 3


@pytest.mark.parametrize("name", BVH)
def test_bvh_world_positions_and_rotations(corpus, name):
    ref = json.loads((corpus / "bvh-reference" / name).read_text())
    clip = kinetree.load_clip(str(corpus / "bvh" / ref["file"]))
    assert clip.frame_rate == pytest.approx(1.0 / ref["frame_time"], rel=1e-12)
    model = clip.model
    times = [f["time"] for f in ref["frames"]]
    Q = clip.sample(times)
    assert Q.shape == (len(times), model.nq)
    poses = kinetree.frame_placements(model, Q, clip.bone_frames)
    size = max(1.0, max(abs(x) for f in ref["frames"] for p in f["joints"].values() for x in p))
    for k, frame in enumerate(ref["frames"]):
        for b, bone in enumerate(clip.bone_names):
            np.testing.assert_allclose(poses[k, b, :3, 3], frame["joints"][bone], atol=1e-6 * size, rtol=0)
            np.testing.assert_allclose(poses[k, b, :3, :3], frame["rotations"][bone], atol=1e-6, rtol=0)
    one = clip.sample(times[0])
    assert one.shape == (model.nq,) and np.array_equal(one, Q[0])


@pytest.mark.parametrize("name", GLTF)
def test_gltf_node_matrices(corpus, name):
    ref = json.loads((corpus / "gltf-reference" / name).read_text())
    path = corpus / "gltf" / ref["file"]
    size = max(1.0, max(abs(m[r][3]) for m in ref["rest"]["nodes"].values() for r in range(3)))
    checked = 0
    for anim in ref["animations"]:
        clip = kinetree.load_clip(str(path), anim["index"])
        assert clip.duration == pytest.approx(anim["duration"], abs=1e-9)
        times = [s["time"] for s in anim["samples"]]
        poses = kinetree.frame_placements(clip.model, clip.sample(times), clip.bone_frames)
        for k, sample in enumerate(anim["samples"]):
            for node, matrix in sample["nodes"].items():
                np.testing.assert_allclose(poses[k, int(node)], matrix, atol=1e-5 * size, rtol=0)
                checked += 1
    assert checked > 0


def test_clip_errors(corpus, tmp_path):
    with pytest.raises(FileNotFoundError):
        kinetree.load_clip(str(tmp_path / "none.bvh"))
    with pytest.raises(kinetree.NameNotFoundError, match="no animation 99"):
        kinetree.load_clip(str(corpus / "gltf" / "Fox.gltf"), 99)
    with pytest.raises(kinetree.InputError, match="unknown clip format"):
        kinetree.load_clip(str(corpus / "urdf" / "panda.urdf"))
    clip = kinetree.load_clip(str(corpus / "bvh" / "rest.bvh"))
    with pytest.raises(kinetree.InputError, match="finite"):
        clip.sample([0.0, float("nan")])
    with pytest.raises(kinetree.InputError, match="interpolation"):
        clip.sample([0.0], interpolation="spline")
