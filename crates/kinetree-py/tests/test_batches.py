"""Batches equal one-at-a-time calls bit for bit, whatever the thread count;
models pickle and are shared between threads."""

import pickle
import threading

import numpy as np
import pytest

import kinetree


@pytest.fixture(scope="module", params=["builtin:arm6", "builtin:humanoid", "floating:builtin:humanoid"])
def model(request):
    spec = request.param
    floating = spec.startswith("floating:")
    return kinetree.load(spec.removeprefix("floating:"), floating_base=floating)


def inputs(model, n=37, seed=3):
    rng = np.random.default_rng(seed)
    Q = np.stack([model.random(seed + k) for k in range(n)])
    V = rng.uniform(-1, 1, (n, model.nv))
    A = rng.uniform(-1, 1, (n, model.nv))
    return Q, V, A


def test_every_function_batched_equals_the_loop_bit_for_bit(model):
    Q, V, A = inputs(model)
    tip = model.frame_names[-1]
    cases = [
        (lambda q: kinetree.frame_placements(model, q, tip), lambda q: kinetree.frame_placement(model, q, tip)),
        (lambda q: kinetree.forward_kinematics(model, q), lambda q: kinetree.forward_kinematics(model, q)),
        (lambda q: kinetree.frame_jacobian(model, q, tip, "world"), lambda q: kinetree.frame_jacobian(model, q, tip, "world")),
        (lambda q: kinetree.frame_jacobian(model, q, tip, "local"), lambda q: kinetree.frame_jacobian(model, q, tip, "local")),
        (lambda q: kinetree.crba(model, q), lambda q: kinetree.crba(model, q)),
        (lambda q: kinetree.gravity_torque(model, q), lambda q: kinetree.gravity_torque(model, q)),
        (lambda q: kinetree.center_of_mass(model, q), lambda q: kinetree.center_of_mass(model, q)),
    ]
    for batched, single in cases:
        out = batched(Q)
        assert out.shape[0] == len(Q)
        for k, q in enumerate(Q):
            assert np.array_equal(out[k], single(q))
    pairs = [
        (kinetree.rnea(model, Q, V, A), lambda k: kinetree.rnea(model, Q[k], V[k], A[k])),
        (kinetree.aba(model, Q, V, A), lambda k: kinetree.aba(model, Q[k], V[k], A[k])),
        (kinetree.nonlinear_effects(model, Q, V), lambda k: kinetree.nonlinear_effects(model, Q[k], V[k])),
        (kinetree.kinetic_energy(model, Q, V), lambda k: kinetree.kinetic_energy(model, Q[k], V[k])),
    ]
    for out, single in pairs:
        for k in range(len(Q)):
            assert np.array_equal(out[k], single(k))


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_thread_counts_give_the_same_bits(model, threads):
    Q, V, A = inputs(model, n=301)
    assert np.array_equal(kinetree.rnea(model, Q, V, A, threads=threads), kinetree.rnea(model, Q, V, A))
    assert np.array_equal(kinetree.aba(model, Q, V, A, threads=threads), kinetree.aba(model, Q, V, A))
    tip = model.frame_names[-1]
    assert np.array_equal(kinetree.frame_placements(model, Q, tip, threads=threads),
                          kinetree.frame_placements(model, Q, tip))


def test_forward_and_inverse_dynamics_invert_each_other(model):
    Q, V, A = inputs(model)
    tau = kinetree.rnea(model, Q, V, A)
    np.testing.assert_allclose(kinetree.aba(model, Q, V, tau), A, atol=1e-8)
    M = kinetree.crba(model, Q)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", M, A) + kinetree.nonlinear_effects(model, Q, V), tau, atol=1e-8)
    np.testing.assert_allclose(kinetree.kinetic_energy(model, Q, V), 0.5 * np.einsum("ni,nij,nj->n", V, M, V), rtol=1e-10)


def test_the_jacobian_matches_finite_differences_of_the_placement():
    model = kinetree.load("builtin:arm6")
    q = model.random(5)
    tip = "tool0"
    J = kinetree.frame_jacobian(model, q, tip)
    h = 1e-6
    for i in range(model.nv):
        dq = np.zeros(model.nq)
        dq[i] = h
        p1 = kinetree.frame_placement(model, q + dq, tip)
        p0 = kinetree.frame_placement(model, q - dq, tip)
        np.testing.assert_allclose((p1[:3, 3] - p0[:3, 3]) / (2 * h), J[:3, i], atol=1e-7)


def test_a_model_pickles_and_answers_alike(tmp_path):
    model = kinetree.load("builtin:humanoid", floating_base=True)
    back = pickle.loads(pickle.dumps(model))
    assert (back.nq, back.nv, back.frame_names) == (model.nq, model.nv, model.frame_names)
    q = model.random(2)
    assert np.array_equal(kinetree.forward_kinematics(back, q), kinetree.forward_kinematics(model, q))


def test_threads_share_one_model():
    model = kinetree.load("builtin:arm6")
    Q, V, A = inputs(model, n=200)
    want = kinetree.rnea(model, Q, V, A, threads=1)
    results = [None] * 4

    def work(k):
        results[k] = kinetree.rnea(model, Q, V, A, threads=1)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(np.array_equal(r, want) for r in results)


def test_ik_reaches_poses_and_positions_single_and_batched():
    model = kinetree.load("builtin:arm6")
    Q = np.stack([model.random(100 + k) for k in range(24)])
    T = kinetree.frame_placements(model, Q, "tool0")
    one = kinetree.ik(model, "tool0", T[0])
    assert one.converged and one.status == "converged"
    np.testing.assert_allclose(kinetree.frame_placement(model, one.q, "tool0"), T[0], atol=1e-5)
    many = kinetree.ik(model, "tool0", T, threads=2, max_restarts=200, max_time_ms=1000)
    assert len(many) == 24 and many.converged.all()
    for k in range(24):
        np.testing.assert_allclose(kinetree.frame_placement(model, many.q[k], "tool0")[:3, 3], T[k][:3, 3], atol=1e-5)
    same = kinetree.ik(model, "tool0", T, threads=1, max_restarts=200, max_time_ms=1000)
    assert np.array_equal(same.q, many.q)
    pos = kinetree.ik(model, "tool0", T[3][:3, 3])
    assert pos.converged and pos.position_error < 1e-5
    far = kinetree.ik(model, "tool0", np.array([50.0, 0.0, 0.0]))
    assert not far.converged and far.status == "unreachable"


def test_a_frame_name_that_a_joint_and_a_link_share_finds_the_link(tmp_path):
    # The revolute joint "elbow" moves link "forearm"; link "elbow" hangs
    # elsewhere, off the base. The name means the link (as Model.frame_id
    # says), by name as by index, on every call, first or later.
    urdf = tmp_path / "shared_name.urdf"
    urdf.write_text("""<robot name="shared">
  <link name="base"/>
  <link name="elbow"/>
  <link name="forearm"><inertial><mass value="1"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="mount" type="fixed"><parent link="base"/><child link="elbow"/>
    <origin xyz="0.2 0 0"/></joint>
  <joint name="elbow" type="revolute"><parent link="base"/><child link="forearm"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>""")
    model = kinetree.load(str(urdf))
    assert model.frame_names.count("elbow") == 2
    q = np.array([0.7])
    for _ in range(2):
        np.testing.assert_allclose(kinetree.frame_placement(model, q, "elbow")[:3, 3], [0.2, 0, 0], atol=1e-15)
    for name in set(model.frame_names):
        k = model.frame_id(name)
        assert np.array_equal(kinetree.frame_placement(model, q, name), kinetree.frame_placement(model, q, k))
        assert np.array_equal(kinetree.frame_jacobian(model, q, name), kinetree.frame_jacobian(model, q, k))
