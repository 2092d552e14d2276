#!/usr/bin/env bash
# The IK table of BENCHMARKS.md: every solver on the corpus arms (the TRAC-IK
# protocol), human limbs, the planar arm and the character chains.
# Usage: bench/ik_table.sh [target/release/kinetree] > rows.md
set -euo pipefail
kt="${1:-target/release/kinetree}"
corpus="${KINETREE_CORPUS:-../shared/corpus}"
row() { # label solver goal -- ik-bench arguments
  local label="$1" solver="$2" goal="$3"; shift 4
  "$kt" ik-bench "$@" --solver "$solver" | python3 -c '
import json, sys
v = json.loads(sys.stdin.read())
label, solver, goal = sys.argv[1:4]
cells = [label, solver, goal, "%.2f%%" % (100 * v["success_rate"])]
cells += ["%.1f" % v[k] for k in ("mean_us", "median_us", "mean_iterations")]
print("| " + " | ".join(cells) + " |")
' "$label" "$solver" "$goal"
}
echo "| chain | solver | goal | success | mean µs | median µs | mean iterations |"
echo "|---|---|---|---:|---:|---:|---:|"
for arm in "ur5_robot base_link → tool0" "panda panda_link0 → panda_link8" "talos_reduced torso_2_link → arm_left_7_link"; do
  meta="$corpus/ik/${arm%% *}.meta.json"
  for s in lm adaptive-dls dls sdls pinv transpose; do
    row "$arm" "$s" pose -- "$meta"
  done
done
human="$corpus/urdf/human.urdf"
row "human middle_pelvis → left_foot (random)" auto pose -- --model "$human" --base middle_pelvis --tip left_foot --random 2000
row "human middle_thorax → left_hand (random)" auto pose -- --model "$human" --base middle_thorax --tip left_hand --random 2000
row "planar2 base → tip (random)" auto position -- --model builtin:planar2 --base base --tip tip --random 2000 --position-only
for model in chain10 chain10_ball; do
  for s in ccd fabrik lm; do
    row "$model (random)" "$s" position -- --model "builtin:$model" --base l0 --tip tip --random 1000 --position-only --tolerance 1e-4
  done
done
