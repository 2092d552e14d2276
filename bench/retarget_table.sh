#!/usr/bin/env bash
# BENCHMARKS.md's retargeting peer table: kinetree retarget, then the
# per-frame IK that GMR runs (mink on daqp) on the same key-body targets and
# robot, both on one core, measured the same way by bench/retarget_peer.py.
# Usage: bench/retarget_table.sh [PYTHON]   (a Python with mujoco, mink, qpsolvers[daqp])
set -euo pipefail
py="${1:-python3}"
corpus="${KINETREE_CORPUS:-../shared/corpus}"
out="$(mktemp -d)"
for robot in unitree_h1/h1.xml booster_t1/t1.xml; do
  xml="$corpus/mjcf-menagerie/$robot"
  name="$(basename "$robot" .xml)"
  taskset -c 1 target/release/kinetree retarget "$corpus/bvh/01_01.bvh" --to "$xml" \
    --out "$out/$name.qpos.jsonl" --targets "$out/$name.targets.jsonl" --report "$out/$name.json" >/dev/null 2>&1
  echo "== CMU 01_01 onto $name"
  taskset -c 1 "$py" bench/retarget_peer.py "$xml" "$out/$name.targets.jsonl" "$out/$name.qpos.jsonl" "$out/$name.json"
done
