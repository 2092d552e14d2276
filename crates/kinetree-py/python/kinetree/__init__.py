"""kinetree: kinematic trees of joints and links, on numpy arrays.

Load a robot or a character, pose it, make it reach, and compute its dynamics::

    import kinetree, numpy as np
    model = kinetree.load("panda.urdf")
    q = model.neutral()
    pose = kinetree.frame_placement(model, q, "panda_link8")    # (4, 4)
    J = kinetree.frame_jacobian(model, q, "panda_link8")         # (6, nv)
    tau = kinetree.rnea(model, q, np.zeros(model.nv), np.zeros(model.nv))
    Q = np.stack([model.random(seed) for seed in range(10000)])
    poses = kinetree.frame_placements(model, Q, "panda_link8")   # (10000, 4, 4), every core

Conventions (the same as the Rust library and the command line):

- Units: metres, radians, seconds, kilograms, newtons and newton-metres.
- Frames: every body has its own frame; a pose is the (4, 4) homogeneous
  matrix ``world_from_frame`` (rotation in the upper-left 3×3, translation in
  the last column). ``frame_names`` lists links, joints and fixed frames.
- Configurations: ``q`` has ``model.nq`` entries in joint order
  (``joint_names``); velocities, accelerations and torques ``model.nv``
  (named by ``v_labels``). A floating base or spherical joint stores its
  rotation as a unit quaternion ``[qx, qy, qz, qw]`` (scalar last); a floating
  base's ``q`` is ``[x, y, z, qx, qy, qz, qw]`` and its velocity
  ``[vx, vy, vz, wx, wy, wz]`` in the base's own frame, as Pinocchio's.
- Jacobians have rows ``[vx, vy, vz, wx, wy, wz]``; ``reference`` says in
  which axes: ``"local_world_aligned"`` (at the frame, world axes; the
  default), ``"world"`` (at the world origin) or ``"local"`` (frame axes).
- Batches: every function also takes stacked inputs, (N, nq) and (N, nv), and
  returns stacked outputs (N, ...). Batches run in SIMD lanes on every core
  (``threads=`` limits them) without the GIL, and each row equals the
  one-at-a-time call bit for bit.
- Errors are :class:`kinetree.KinetreeError`; bad arguments are also
  ``ValueError``, missing files ``FileNotFoundError`` (see kinetree.errors).

Functions: ``load``, ``load_clip`` (BVH and glTF motion: ``clip.sample(times)``),
``frame_placement(s)``, ``forward_kinematics``, ``frame_jacobian``,
``center_of_mass``, ``rnea``, ``aba``, ``crba``, ``gravity_torque``,
``nonlinear_effects``, ``kinetic_energy``, ``ik``, ``ik_all_solutions`` and
``chain_structure`` (closed-form IK of 6-axis arms), ``manipulability``,
``workspace``, ``simulate``, ``save_motion`` (BVH or glb), ``retarget`` (a
clip onto another skeleton or a robot: arrays and a report); ``kinetree.dask``
maps batches, IK and clip files over a Dask cluster. Pinocchio users find
the same names (``rnea``, ``aba``, ``crba``, ``nonLinearEffects`` as
``nonlinear_effects``, ``computeFrameJacobian`` as ``frame_jacobian``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _kinetree
from ._kinetree import (
    Clip,
    Model,
    aba,
    center_of_mass,
    crba,
    forward_kinematics,
    frame_jacobian,
    frame_placement,
    frame_placements,
    gravity_torque,
    kinetic_energy,
    manipulability,
    nonlinear_effects,
    rnea,
    save_motion,
    simulate,
    workspace,
)
from .errors import (
    ComputationError,
    InputError,
    KinetreeError,
    ModelFileNotFoundError,
    NameNotFoundError,
    ParseError,
)

__version__ = _kinetree.__version__
__all__ = [
    "Model", "Clip", "load", "load_clip", "frame_placement", "frame_placements", "forward_kinematics",
    "frame_jacobian", "rnea", "aba", "crba", "gravity_torque", "nonlinear_effects",
    "center_of_mass", "kinetic_energy", "ik", "IkResult", "IkResults",
    "ik_all_solutions", "chain_structure",
    "manipulability", "workspace", "save_motion", "simulate", "retarget",
    "KinetreeError", "InputError", "ParseError", "ModelFileNotFoundError",
    "NameNotFoundError", "ComputationError",
]

Frame = Union[str, int]
ArrayLike = Union[np.ndarray, Sequence[float], Sequence[Sequence[float]]]


def load(path: str, floating_base: bool = False) -> Model:
    """Reads a model: a ``.urdf``, MJCF ``.xml``, ``.bvh`` or ``.gltf``/``.glb`` file, or ``builtin:NAME``.

    ``floating_base=True`` puts a free joint under the root (URDF and built-ins;
    BVH and glTF roots already move, MJCF states its own free joints).
    Raises ``ModelFileNotFoundError`` (a ``FileNotFoundError``) for a missing
    file and ``ParseError`` (a ``ValueError``) naming line and column for one
    that does not parse. The model's ``warnings`` list what was skipped.
    """
    if not isinstance(path, str):
        path = str(path)
    return _kinetree.load_model(path, bool(floating_base))


def load_clip(path: str, animation: Union[int, str, None] = None) -> Clip:
    """Reads the motion of a ``.bvh`` file, or animation ``animation`` (index or name; default 0) of a ``.gltf``/``.glb``.

    ``clip.model`` is the skeleton it plays on (the same model ``load(path)``
    gives), ``clip.sample(times)`` the (N, nq) configurations at those
    times, ``clip.duration`` its length (s), ``clip.frame_rate`` the BVH's
    frames a second, ``clip.bone_names`` / ``clip.bone_frames`` each bone's
    frame in the model.
    """
    return _kinetree.load_clip(str(path), animation)


def _floats(x: ArrayLike, what: str) -> np.ndarray:
    """x as a contiguous float64 array; ints, booleans and float32 are converted, other dtypes refused.
    (Finiteness is checked by the native half, which names the entry.)"""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.flags.c_contiguous:
        return x
    a = np.asarray(x)
    if a.dtype.kind not in "biuf":
        raise InputError(f"{what}: expected real numbers (float64), got an array of dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=np.float64)


def _rows(x: ArrayLike, size: int, what: str, size_name: str) -> np.ndarray:
    """x as a contiguous float64 array of shape (size,) or (N, size), or an
    InputError naming the sizes. (The native functions call this for any
    argument that is not already such an array.)"""
    a = _floats(x, what)
    if a.ndim == 1:
        if a.shape[0] != size:
            raise InputError(f"{what} has {a.shape[0]} entries; model.{size_name} is {size}")
        return a
    if a.ndim == 2:
        if a.shape[1] != size:
            raise InputError(
                f"{what} has shape {a.shape}; expected (N, {size}) (model.{size_name} is {size})")
        return a
    raise InputError(f"{what} has shape {a.shape}; expected ({size},) or (N, {size})")


@dataclass(frozen=True)
class IkResult:
    """One IK solve: the configuration found and how well it reaches (errors measured by FK)."""

    q: np.ndarray
    converged: bool
    status: str
    position_error: float
    rotation_error: float
    iterations: int
    restarts: int


@dataclass(frozen=True)
class IkResults:
    """N IK solves, field by field (row k is target k)."""

    q: np.ndarray
    converged: np.ndarray
    status: List[str]
    position_error: np.ndarray
    rotation_error: np.ndarray
    iterations: np.ndarray
    restarts: np.ndarray

    def __len__(self) -> int:
        return len(self.status)

    def __getitem__(self, k: int) -> IkResult:
        return IkResult(self.q[k], bool(self.converged[k]), self.status[k], float(self.position_error[k]),
                        float(self.rotation_error[k]), int(self.iterations[k]), int(self.restarts[k]))


def _targets(target: ArrayLike) -> Tuple[np.ndarray, int, bool]:
    """Targets as flat rows, numbers per target (16 or 3), and whether there was one."""
    t = _floats(target, "target")
    if t.shape == (4, 4) or t.shape == (3,):
        t, single = t[None], True
    elif t.ndim == 3 and t.shape[1:] == (4, 4) or t.ndim == 2 and t.shape[1] == 3:
        single = False
    else:
        raise InputError(f"target has shape {t.shape}; expected (4, 4) or (3,), or (N, 4, 4) or (N, 3)")
    if t.shape[1:] == (4, 4):
        r = t[:, :3, :3]
        bad = np.abs(np.einsum("nij,nkj->nik", r, r) - np.eye(3)).max(axis=(1, 2)) > 1e-6
        bad |= np.abs(t[:, 3] - [0.0, 0.0, 0.0, 1.0]).max(axis=1) > 0.0
        if bad.any():
            k = int(np.argmax(bad))
            which = "" if single else f"[{k}]"
            raise InputError(f"target{which} is not a rigid pose: expected an orthonormal rotation "
                             "in the upper-left 3×3 and a last row [0, 0, 0, 1]")
    per = 16 if t.shape[1:] == (4, 4) else 3
    return t.reshape(-1), per, single


def ik(model: Model, frame: Frame, target: ArrayLike, seed: Optional[ArrayLike] = None,
       base: Optional[Frame] = None, tolerance: float = 1e-5, max_time_ms: float = 5.0,
       solver: str = "auto", position_only: bool = False, max_restarts: Optional[int] = None,
       threads: Optional[int] = None) -> Union[IkResult, IkResults]:
    """Joint values that put ``frame`` at ``target``.

    ``target``: a (4, 4) pose or a (3,) position (position only), in the
    ``base`` frame's axes (the world when ``base`` is None; the base is placed
    at the seed). (N, 4, 4) or (N, 3) targets are solved in parallel, with
    one seed for all or (N, nq) seeds; the answers do not depend on
    ``threads``. ``seed`` defaults to the middle of the limits and must lie
    within them. Success: position error ≤ ``tolerance`` (m) and rotation
    error ≤ ``tolerance`` (rad), within the joint limits; the solve restarts
    from random configurations until then or until ``max_time_ms``. Returns
    an :class:`IkResult` (or :class:`IkResults`) whose ``status`` is
    ``converged``, ``unreachable``, ``time_budget``, ``iteration_cap`` or
    ``invalid_input: …``.
    """
    flat, per, single = _targets(target)
    n = flat.shape[0] // per
    if seed is None:
        seeds = np.tile(model.default_seed(), (n, 1))
    else:
        given = _rows(seed, model.nq, "seed", "nq")
        one = given.ndim == 1
        rows = given.reshape(-1, model.nq)
        if one:
            seeds = np.tile(rows, (n, 1))
        elif rows.shape[0] != n:
            raise InputError(f"seed has {rows.shape[0]} rows for {n} targets")
        else:
            seeds = rows
    outside = (seeds < model.lower - 1e-12) | (seeds > model.upper + 1e-12)
    if outside.any():
        k, i = (int(x) for x in np.argwhere(outside)[0])
        joint = _joint_of_q_index(model, i)
        raise InputError(f"seed{'' if single else f'[{k}]'}: {joint} = {seeds[k, i]} lies outside its limits "
                         f"[{model.lower[i]}, {model.upper[i]}]; a seed must lie within the limits")
    for name, x in (("tolerance", tolerance), ("max_time_ms", max_time_ms)):
        if not isinstance(x, (int, float, np.floating, np.integer)) or not np.isfinite(x) or x <= 0:
            raise InputError(f"{name}={x!r}: expected a positive finite number")
    if max_restarts is not None and (not isinstance(max_restarts, (int, np.integer)) or max_restarts < 0):
        raise InputError(f"max_restarts={max_restarts!r}: expected a whole number ≥ 0")
    q, converged, status, pos, rot, iters, restarts = _kinetree.solve_ik(
        model, frame, flat, per, np.ascontiguousarray(seeds).reshape(-1), base,
        float(tolerance), float(max_time_ms), str(solver), bool(position_only),
        None if max_restarts is None else int(max_restarts), threads)
    results = IkResults(q.reshape(n, model.nq), np.array(converged, dtype=bool), status,
                        np.array(pos), np.array(rot), np.array(iters), np.array(restarts))
    return results[0] if single else results


def _joint_of_q_index(model: Model, i: int) -> str:
    starts = model.joint_q_index
    names = model.joint_names
    k = max(j for j, s in enumerate(starts) if s <= i)
    return names[k] if starts[k] == i else f"{names[k]}[{i - starts[k]}]"


def ik_all_solutions(model: Model, frame: Frame, target: ArrayLike, base: Optional[Frame] = None,
                     seed: Optional[ArrayLike] = None, all_turns: bool = False,
                     free_samples: int = 32) -> dict:
    """Every joint solution that puts ``frame`` at ``target``, in closed form.

    For chains ``base → frame`` of six revolute joints whose axes allow it (a
    spherical wrist or shoulder, three parallel axes as on UR arms, planar
    arms), found from the model's own axes (see :func:`chain_structure`);
    for seven joints, one joint is swept over ``free_samples`` values of its
    range. ``target`` is a (4, 4) pose in the ``base`` frame's axes (the
    world when ``base`` is None). Each solution lies within the limits (a
    joint whose range exceeds a turn takes the copy ±2π nearest the seed, or
    every copy with ``all_turns``) and is checked by FK. Returns a dict:
    ``q`` (k, nq) nearest ``seed`` first (other joints at the seed's values,
    or neutral), ``position_error`` and ``rotation_error`` (k,), ``family``,
    ``singular`` and ``singularities`` (``shoulder``, ``elbow``, ``wrist``),
    ``continuum`` (an angle was free; a representative is given),
    ``reachable``, ``outside_limits`` (solutions the limits excluded),
    ``time_us``. Raises ``InputError`` where the chain has no closed form,
    saying why.
    """
    flat, per, single = _targets(target)
    if per != 16 or not single:
        raise InputError("target: expected one (4, 4) pose")
    seed_row = None
    if seed is not None:
        seed_row = np.ascontiguousarray(_rows(seed, model.nq, "seed", "nq"), dtype=np.float64).reshape(-1)
        if seed_row.shape[0] != model.nq:
            raise InputError(f"seed has {seed_row.shape[0] // max(model.nq, 1)} rows; expected one")
    if not isinstance(free_samples, (int, np.integer)) or free_samples < 1:
        raise InputError(f"free_samples={free_samples!r}: expected a whole number ≥ 1")
    return _kinetree.ik_all_solutions(model, frame, flat, base, seed_row, bool(all_turns), int(free_samples))


def chain_structure(model: Model, base: Optional[Frame], tip: Frame, length_tolerance: float = 1e-6,
                    angle_tolerance: float = 1e-6) -> dict:
    """The chain ``base → tip``: its joints, their axes and points (base frame, zero angles),
    the consecutive axes that meet or are parallel (within ``length_tolerance`` m and
    ``angle_tolerance`` rad), whether it has a closed form, its ``family`` and a
    ``description`` (or why there is none).
    """
    return _kinetree.chain_structure(model, base, tip, float(length_tolerance), float(angle_tolerance))


def retarget(clip: Clip, target: Model, map: Union[dict, str, None] = None, fps: Optional[float] = None,
             scale: Union[str, float] = "auto", mode: str = "auto", contacts: bool = True,
             frames: Optional[Tuple[int, int]] = None) -> dict:
    """Puts ``clip``'s motion onto ``target``, as ``kinetree retarget`` does.

    ``clip`` comes from ``load_clip`` (BVH or glTF); ``target`` from ``load``
    (a URDF robot wants ``floating_base=True`` to travel). ``map`` is the
    retarget map (a dict in the README's format, or the path of its JSON
    file); it completes the automatic one. ``fps`` is the output rate
    (default: the BVH's, 60 for glTF), ``frames=(a, b)`` keeps frames a to
    b-1 at that rate. ``mode``: ``"character"`` copies rotations through the
    rest poses (ball-jointed skeletons), ``"robot"`` solves whole-body IK
    within limits, ``"auto"`` decides by the target's joints. Feet found in
    contact on the source are held unless ``contacts=False``.

    Returns ``{"t": (N,), "q": (N, target.nq), "report": dict}``; the report
    has per key body errors, contact phases with their slip, limits, joint
    jumps, penetration and frames per second.
    """
    import json
    if fps is None:
        fps = clip.frame_rate if clip.frame_rate else 60.0
    fps = float(fps)
    if not (np.isfinite(fps) and fps > 0):
        raise InputError(f"fps: expected a positive frame rate, got {fps}")
    dt = 1.0 / fps
    count = int(np.floor(clip.duration / dt + 1e-9)) + 1
    a, b = (0, count) if frames is None else (int(frames[0]), min(int(frames[1]), count))
    if not (0 <= a < b):
        raise InputError(f"frames {frames}: the motion has frames 0 to {count - 1}")
    times = np.arange(a, b) * dt
    q = np.ascontiguousarray(clip.sample(times), dtype=np.float64).reshape(len(times), -1)
    if isinstance(map, str):
        with open(map, encoding="utf-8") as f:
            map_json = f.read()
    elif map is None:
        map_json = None
    else:
        map_json = json.dumps(map)
    scale = scale if isinstance(scale, str) else repr(float(scale))
    flat, report = _kinetree.retarget(clip.model, q.ravel(), dt, target, map_json, scale, mode, bool(contacts))
    return {"t": times, "q": flat.reshape(len(times), target.nq), "report": json.loads(report)}
