"""The retargeting peer: the per-frame IK that GMR runs (mink's differential
IK on a QP, as GMR's `RetargetMotion`), solving the same key-body targets
kinetree solved, on the same MuJoCo model, timed and measured beside
kinetree's own answer.

    kinetree retarget SOURCE.bvh --to ROBOT.xml --out K.qpos.jsonl \\
        --targets T.jsonl --report R.json
    python bench/retarget_peer.py ROBOT.xml T.jsonl K.qpos.jsonl R.json

Both are measured the same way here (MuJoCo's forward kinematics): mean
position error of the weighted key bodies, limit violations, largest joint
jump between frames, and slip and height variation of the feet over the
contact phases kinetree's report lists. Needs `mujoco`, `mink` and
`qpsolvers[daqp]` (PyPI).
"""

import json
import sys
import time

import mink
import mujoco
import numpy as np

# GMR's settings: daqp, damping 0.5, at most 10 iterations a frame while
# the error falls by more than 1e-3.
SOLVER, DAMPING, MAX_ITER, MIN_GAIN = "daqp", 0.5, 10, 1e-3


def main(xml, targets_path, kinetree_path, report_path):
    model = mujoco.MjModel.from_xml_path(xml)
    frames = [json.loads(line) for line in open(targets_path)]
    ours = [np.array(json.loads(line)) for line in open(kinetree_path)]
    report = json.load(open(report_path))
    dt = frames[1]["t"] - frames[0]["t"]
    names = [n for n, b in frames[0]["bodies"].items() if b["position_weight"] > 0 or b["orientation_weight"] > 0]
    config = mink.Configuration(model)
    tasks = {}
    for n in names:
        b = frames[0]["bodies"][n]
        tasks[n] = mink.FrameTask(n, "body", position_cost=b["position_weight"],
                                  orientation_cost=b["orientation_weight"], lm_damping=1.0)
    posture = mink.PostureTask(model, cost=0.05)
    limits = [mink.ConfigurationLimit(model)]
    q = np.array(ours[0])  # the same first frame
    config.update(q)
    posture.set_target(model.qpos0.copy())

    def set_targets(frame):
        for n in names:
            b = frame["bodies"][n]
            x, y, z, w = b["quaternion"]
            tasks[n].set_target(mink.SE3.from_rotation_and_translation(mink.SO3(np.array([w, x, y, z])), np.array(b["position"])))

    def error():
        return sum(np.linalg.norm(tasks[n].compute_error(config)) for n in names)

    all_tasks = list(tasks.values()) + [posture]
    peer = []
    start = time.perf_counter()
    for frame in frames:
        set_targets(frame)
        current = error()
        for _ in range(MAX_ITER):
            v = mink.solve_ik(config, all_tasks, dt, SOLVER, DAMPING, limits=limits)
            config.integrate_inplace(v, dt)
            following = error()
            if current - following <= MIN_GAIN:
                break
            current = following
        peer.append(config.q.copy())
    seconds = time.perf_counter() - start
    data = mujoco.MjData(model)
    body = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n) for n in frames[0]["bodies"]}

    def measure(qs):
        pos = {n: [] for n in body}
        err = []
        for q, frame in zip(qs, frames):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            for n, i in body.items():
                pos[n].append(data.xpos[i].copy())
            err.append(np.mean([np.linalg.norm(data.xpos[body[n]] - frame["bodies"][n]["position"]) for n in names]))
        lo, hi = model.jnt_range[:, 0], model.jnt_range[:, 1]
        violations = 0
        for q in qs:
            for j in range(model.njnt):
                if model.jnt_limited[j] and model.jnt_type[j] in (2, 3):
                    x = q[model.jnt_qposadr[j]]
                    violations += int(x < lo[j] - 1e-6 or x > hi[j] + 1e-6)
        hinge = [model.jnt_qposadr[j] for j in range(model.njnt) if model.jnt_type[j] in (2, 3)]
        jump = max(np.abs(np.array(qs[k])[hinge] - np.array(qs[k - 1])[hinge]).max() for k in range(1, len(qs)))
        slips, heights = [], []
        target_of = {m["name"]: m["target"] for m in report["map"]}
        for p in report["contact_phases"]:
            track = np.array(pos[target_of[p["body"]]][p["start"]:p["end"] + 1])
            slips.append(np.linalg.norm(track[:, :2] - track[0, :2], axis=1).max())
            heights.append(track[:, 2].max() - track[:, 2].min())
        return {"mean_key_position_error": float(np.mean(err)), "limit_violations": violations,
                "max_joint_jump": float(jump), "median_slip": float(np.median(slips)),
                "max_slip": float(np.max(slips)), "mean_contact_height_variation": float(np.mean(heights))}

    print(json.dumps({
        "frames": len(frames),
        "mink (GMR's IK) frames_per_second": len(frames) / seconds,
        "kinetree frames_per_second": report["frames_per_second"],
        "mink": measure(peer),
        "kinetree": measure(ours),
    }, indent=1))


if __name__ == "__main__":
    main(*sys.argv[1:5])
