"""Wrong shapes, types, values, names and files: each a KinetreeError that
says what was expected, and the built-in exception Python users catch."""

import numpy as np
import pytest

import kinetree
from kinetree import InputError, KinetreeError, NameNotFoundError, ParseError


@pytest.fixture(scope="module")
def model():
    return kinetree.load("builtin:arm6")


def test_wrong_lengths_and_shapes_name_the_sizes(model):
    with pytest.raises(ValueError, match=r"q has 5 entries; model.nq is 6"):
        kinetree.frame_placement(model, np.zeros(5), "tool0")
    with pytest.raises(InputError, match=r"shape \(4, 7\); expected \(N, 6\)"):
        kinetree.frame_placements(model, np.zeros((4, 7)), "tool0")
    with pytest.raises(InputError, match=r"shape \(2, 2, 6\)"):
        kinetree.rnea(model, np.zeros((2, 2, 6)), np.zeros(6), np.zeros(6))
    with pytest.raises(InputError, match=r"v has 3 entries; model.nv is 6"):
        kinetree.rnea(model, np.zeros(6), np.zeros(3), np.zeros(6))
    with pytest.raises(InputError, match="stack them alike"):
        kinetree.rnea(model, np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(InputError, match="one configuration"):
        kinetree.frame_placement(model, np.zeros((2, 6)), "tool0")


def test_dtypes_convert_or_are_refused(model):
    # Integers, booleans, float32 and lists convert to float64.
    ints = kinetree.frame_placement(model, [0, 0, 0, 0, 0, 0], "tool0")
    floats = kinetree.frame_placement(model, np.zeros(6, dtype=np.float32), "tool0")
    assert np.array_equal(ints, floats)
    for bad in (np.zeros(6, dtype=complex), np.array(["a"] * 6), np.array([None] * 6, dtype=object)):
        with pytest.raises(InputError, match="expected real numbers"):
            kinetree.frame_placement(model, bad, "tool0")


def test_non_contiguous_arrays_are_copied_not_misread(model):
    Q = np.stack([model.random(k) for k in range(8)])
    wide = np.zeros((8, 12))
    wide[:, ::2] = Q
    strided = wide[:, ::2]
    assert not strided.flags["C_CONTIGUOUS"]
    assert np.array_equal(kinetree.frame_placements(model, strided, "tool0"), kinetree.frame_placements(model, Q, "tool0"))
    assert np.array_equal(kinetree.crba(model, Q[::-1]), kinetree.crba(model, Q)[::-1])


def test_nan_and_infinity_are_refused_with_their_place(model):
    q = np.zeros(6)
    q[2] = np.nan
    with pytest.raises(InputError, match=r"q\[2\] is nan; expected finite numbers"):
        kinetree.frame_placement(model, q, "tool0")
    Q = np.zeros((3, 6))
    Q[1, 4] = np.inf
    with pytest.raises(InputError, match=r"q\[1, 4\] is inf"):
        kinetree.frame_placements(model, Q, "tool0")
    with pytest.raises(InputError, match="finite"):
        kinetree.ik(model, "tool0", np.array([np.nan, 0, 0]))


def test_unknown_frames_suggest_the_name_meant(model):
    with pytest.raises(KeyError) as e:
        kinetree.frame_placement(model, np.zeros(6), "tool1")
    assert isinstance(e.value, NameNotFoundError) and isinstance(e.value, KinetreeError)
    assert "did you mean 'tool0'?" in str(e.value)
    with pytest.raises(NameNotFoundError, match="frames 0.."):
        kinetree.frame_jacobian(model, np.zeros(6), 10_000)
    with pytest.raises(InputError, match='reference "global"'):
        kinetree.frame_jacobian(model, np.zeros(6), "tool0", reference="global")


def test_files_missing_broken_or_of_unknown_format(tmp_path):
    with pytest.raises(FileNotFoundError, match="cannot read"):
        kinetree.load(str(tmp_path / "missing.urdf"))
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='r'><link name='a'></robot>")
    with pytest.raises(ParseError, match="broken.urdf") as e:
        kinetree.load(str(broken))
    assert isinstance(e.value, ValueError)
    odd = tmp_path / "model.stl"
    odd.write_text("solid")
    with pytest.raises(InputError, match="unknown model format"):
        kinetree.load(str(odd))
    with pytest.raises(NameNotFoundError, match="builtin:arm6"):
        kinetree.load("builtin:nope")
    with pytest.raises(InputError, match="floating_base does not apply to BVH"):
        bvh = tmp_path / "a.bvh"
        bvh.write_text("HIERARCHY\n")
        kinetree.load(str(bvh), floating_base=True)


def test_ik_arguments_are_checked(model):
    target = kinetree.frame_placement(model, model.random(1), "tool0")
    with pytest.raises(InputError, match="not a rigid pose"):
        kinetree.ik(model, "tool0", target * 2)
    with pytest.raises(InputError, match=r"target has shape \(2, 2\)"):
        kinetree.ik(model, "tool0", np.eye(2))
    outside = model.upper + 1.0
    with pytest.raises(InputError, match="outside its limits"):
        kinetree.ik(model, "tool0", target, seed=np.where(np.isfinite(outside), outside, 0.0))
    with pytest.raises(InputError, match='solver "newton"'):
        kinetree.ik(model, "tool0", target, solver="newton")
    with pytest.raises(InputError, match="threads"):
        kinetree.ik(model, "tool0", target, threads=0)
    with pytest.raises(InputError, match="tolerance"):
        kinetree.ik(model, "tool0", target, tolerance=-1)


def test_q_dicts_round_trip_and_misspelt_joints_are_named(model):
    q = model.random(4)
    d = model.q_to_dict(q)
    assert list(d) == model.joint_names
    assert np.array_equal(model.q_from_dict(d), q)
    with pytest.raises(InputError, match="q"):
        model.q_from_dict({"shoulder_pan_joinx": 1.0})
    with pytest.raises(InputError, match="dict"):
        model.q_from_dict([1.0, 2.0])
