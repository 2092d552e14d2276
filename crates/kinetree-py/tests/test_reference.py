"""Every corpus reference through the Python API, at 1e-9: Pinocchio's values
for each URDF (fixed and floating base) and MuJoCo's for each MJCF model."""

import json

import numpy as np
import pytest

import kinetree
from conftest import CORPUS

TOLERANCE = 1e-9


def close(got, want, what):
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    scale = max(1.0, float(np.abs(want).max(initial=0.0)))
    err = float(np.abs(got - want).max(initial=0.0))
    assert err <= TOLERANCE * scale, f"{what}: off by {err:.3e}"


REFERENCES = sorted(p.name for p in (CORPUS / "reference").glob("*.json"))


def test_the_corpus_has_references(corpus):
    assert len(REFERENCES) >= 10


@pytest.mark.parametrize("name", REFERENCES)
def test_urdf_reference(corpus, name):
    path = corpus / "reference" / name
    ref = json.loads(path.read_text())
    floating = path.name.endswith(".free-flyer.json")
    urdf = corpus / "urdf" / (path.name.split(".")[0] + ".urdf")
    model = kinetree.load(str(urdf), floating_base=floating)
    # Pinocchio stores a continuous joint as (cos, sin); the references give its angle.
    assert model.nv == ref["nv"]
    assert model.v_labels == ref["v_labels"]
    close(model.total_mass, ref["total_mass"], "total mass")
    for k, s in enumerate(ref["samples"]):
        q = model.q_from_dict(s["q"])
        links = list(s["frames"])
        poses = kinetree.frame_placements(model, q[None], links)[0]
        for link, pose in zip(links, poses):
            close(pose[:3, :3], s["frames"][link]["rotation"], f"{path.name}[{k}] {link} rotation")
            close(pose[:3, 3], s["frames"][link]["translation"], f"{path.name}[{k}] {link} translation")
        if "v" not in s:
            continue
        v, a, tau = (model.v_from_dict(s[x], x) for x in ("v", "a", "tau"))
        for link, rows in s["jacobians"].items():
            close(kinetree.frame_jacobian(model, q, link), rows, f"{path.name}[{k}] J {link}")
        vec = lambda name: model.v_from_dict(s[name], name)
        close(kinetree.rnea(model, q, v, a), vec("rnea"), f"{path.name}[{k}] rnea")
        close(kinetree.gravity_torque(model, q), vec("gravity_torque"), f"{path.name}[{k}] g")
        close(kinetree.nonlinear_effects(model, q, v), vec("nonlinear_effects"), f"{path.name}[{k}] nle")
        close(kinetree.aba(model, q, v, tau), vec("aba"), f"{path.name}[{k}] aba")
        close(kinetree.crba(model, q), s["mass_matrix"], f"{path.name}[{k}] M")
        close(kinetree.center_of_mass(model, q), s["center_of_mass"], f"{path.name}[{k}] com")
        close(kinetree.kinetic_energy(model, q, v), s["kinetic_energy"], f"{path.name}[{k}] T")


@pytest.mark.parametrize("name", ["ant", "cheetah", "humanoid", "model_with_ball_joints"])
def test_mjcf_reference(corpus, name):
    ref = json.loads((corpus / "mjcf-reference" / f"{name}.json").read_text())
    model = kinetree.load(str(corpus / "mjcf" / f"{name}.xml"))
    assert (model.nq, model.nv) == (ref["nq"], ref["nv"])
    # Bodies are named in the references; a model of unnamed bodies checks its sizes only.
    named = any(s["frames"] for s in ref["samples"])
    checked = 0
    for k, s in enumerate(ref["samples"]):
        q = model.q_from_dict(s["q"])
        bodies = [b for b in s["frames"] if model.frame_id(b) is not None]
        poses = kinetree.frame_placements(model, q, bodies) if bodies else []
        for body, pose in zip(bodies, poses):
            want = s["frames"][body]
            close(pose[:3, 3], want["translation"], f"{name}[{k}] {body} translation")
            close(pose[:3, :3], want["rotation"], f"{name}[{k}] {body} rotation")
            checked += 1
    assert checked > 0 or not named
