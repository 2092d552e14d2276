#!/usr/bin/env python3
"""The contact tests' scenes in MuJoCo (PyPI `mujoco`), for BENCHMARKS.md.

usage: ~/.cache/kinetree-peers/mujoco-venv/bin/python bench/mujoco_scenes.py CORPUS
(the venv is the one ../shared/peers/mujoco/run.sh installs). Prints, per
scene, what kinetree's tests assert: rest height and penetration of a dropped
sphere, the stopping distance of a sliding box, the slide on slopes either
side of atan(mu), and the settling of the humanoid dropped from 0.2 m.
"""
import math
import sys

import mujoco
import numpy as np

G = 9.81


def body_scene(geom, pos, quat="1 0 0 0", floor_euler="0 0 0", friction=None, dt=1e-3):
    f = f'friction="{friction} 0.005 0.0001"' if friction is not None else ""
    return mujoco.MjModel.from_xml_string(f"""
<mujoco><option timestep="{dt}" gravity="0 0 -{G}"/>
<worldbody><geom type="plane" size="0 0 1" euler="{floor_euler}" {f}/>
<body pos="{pos}" quat="{quat}"><freejoint/>{geom.replace('/>', f' {f}/>')}</body>
</worldbody></mujoco>""")


def run(m, seconds, v0=None):
    d = mujoco.MjData(m)
    if v0 is not None:
        d.qvel[: len(v0)] = v0
    heights = []
    for _ in range(int(round(seconds / m.opt.timestep))):
        mujoco.mj_step(m, d)
        heights.append(d.qpos[2])
    return d, np.array(heights)


def main():
    corpus = sys.argv[1] if len(sys.argv) > 1 else "../shared/corpus"
    print(f"mujoco {mujoco.__version__}")
    for dt in (5e-4, 1e-3, 5e-3):
        m = body_scene('<geom type="sphere" size="0.1" density="1000"/>', "0 0 1.1", dt=dt)
        d, h = run(m, 3.0)
        print(f"sphere r=0.1 dropped 1 m, dt {dt}: rests at {h[-1]:.5f} m "
              f"(penetration {0.1 - h[-1]:.2e} m, deepest {0.1 - h.min():.2e} m)")
    for mu, v0, dt in ((0.5, 2.0, 1e-3), (0.3, 1.5, 5e-3), (0.8, 3.0, 5e-4)):
        m = body_scene('<geom type="box" size="0.1 0.1 0.1" density="1000"/>', "0 0 0.1",
                       friction=mu, dt=dt)
        d, _ = run(m, 3.0, v0=[v0, 0, 0, 0, 0, 0])
        expected = v0 * v0 / (2 * mu * G)
        print(f"box sliding v0={v0} mu={mu} dt {dt}: stops after {d.qpos[0]:.4f} m "
              f"(v0²/2μg = {expected:.4f}, {100 * (d.qpos[0] / expected - 1):+.1f}%)")
    mu = 0.5
    for delta in (-0.1, 0.1):
        angle = math.atan(mu) + delta
        # The floor tilted about y; the box resting on it.
        n = np.array([-math.sin(angle), 0, math.cos(angle)])
        start = n * 0.1
        half = -angle / 2
        quat = f"{math.cos(half)} 0 {math.sin(half)} 0"
        m = body_scene('<geom type="box" size="0.1 0.1 0.1" density="1000"/>',
                       " ".join(map(str, start)), quat=quat,
                       floor_euler=f"0 {-math.degrees(angle)} 0", friction=mu)
        m.opt.disableflags = 0
        d, _ = run(m, 1.0)
        slid = np.linalg.norm(d.qpos[:3] - start)
        expected = max(0.0, 0.5 * G * (math.sin(angle) - mu * math.cos(angle)))
        print(f"box on a slope atan(mu){delta:+.1f} rad: slid {slid:.4f} m in 1 s (free sliding: {expected:.4f})")
    for dt in (5e-3, 1e-3):
        m = mujoco.MjModel.from_xml_path(f"{corpus}/mjcf/humanoid.xml")
        m.opt.timestep = dt
        m.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
        d = mujoco.MjData(m)
        d.qpos[2] += 0.2
        settled, deepest = None, 0.0
        for _ in range(int(round(4.0 / dt))):
            mujoco.mj_step(m, d)
            ke = d.energy[1]
            if ke < 1e-3:
                settled = settled if settled is not None else d.time
            else:
                settled = None
            if d.time > 3.0 and d.ncon:
                deepest = max(deepest, -min(d.contact.dist[: d.ncon]))
        print(f"humanoid dropped 0.2 m, dt {dt}: kinetic energy below 1e-3 J from "
              f"{settled if settled is not None else 'never (4 s)'} s, deepest contact after 3 s {deepest:.2e} m")


main()
