#!/usr/bin/env bash
# The closed-form table of BENCHMARKS.md: every solution (`--all-solutions`)
# and the nearest one (`auto`, or `closed-form` forced on 7-axis arms) beside
# Levenberg–Marquardt, on the corpus's TRAC-IK targets, pinned to one core,
# the fastest of three runs per row.
# Usage: bench/closed_form_table.sh [target/release/kinetree] > rows.md
set -euo pipefail
kt="${1:-target/release/kinetree}"
corpus="${KINETREE_CORPUS:-../shared/corpus}"
row() { # label mode -- ik-bench arguments
  local label="$1" mode="$2"; shift 3
  for _ in 1 2 3; do taskset -c 1 "$kt" ik-bench "$@"; done | python3 -c '
import json, sys
runs = [json.loads(l) for l in sys.stdin if l.strip()]
v = min(runs, key=lambda r: r["mean_us"])
label, mode = sys.argv[1:3]
cells = [label, mode, "%.2f%%" % (100 * v["success_rate"]), "%.2f" % v["mean_us"], "%.2f" % v["median_us"]]
cells.append("%.1f" % v["max_us"] if "max_us" in v else "")
cells.append("%.1f" % v["mean_solutions"] if "mean_solutions" in v else "")
cells.append("%.2f%%" % (100 * v["own_q_found_rate"]) if "own_q_found_rate" in v else "")
print("| " + " | ".join(cells) + " |")
' "$label" "$mode"
}
echo "| chain | mode | success | mean µs | median µs | max µs | solutions | own q found |"
echo "|---|---|---:|---:|---:|---:|---:|---:|"
ur5="$corpus/ik/ur5_robot.meta.json"
row "ur5_robot base_link → tool0" "all solutions" -- "$ur5" --all-solutions
row "ur5_robot base_link → tool0" "auto (closed form, nearest)" -- "$ur5"
row "ur5_robot base_link → tool0" "lm" -- "$ur5" --solver lm
for arm in panda talos_reduced; do
  meta="$corpus/ik/$arm.meta.json"
  for n in 1 32 64 128; do
    row "$arm (7 axes)" "all solutions, $n free values" -- "$meta" --all-solutions --free-samples "$n"
  done
  row "$arm (7 axes)" "closed-form, nearest (stepping the free joint)" -- "$meta" --solver closed-form
  row "$arm (7 axes)" "auto (= lm)" -- "$meta"
done
kinova="$corpus/urdf/kinova.urdf"
k=(--model "$kinova" --base j2s6s200_link_base --tip j2s6s200_end_effector --random 2000)
row "kinova j2s6s200 (spherical wrist, random)" "all solutions" -- "${k[@]}" --all-solutions
row "kinova j2s6s200 (spherical wrist, random)" "auto (closed form, nearest)" -- "${k[@]}"
row "kinova j2s6s200 (spherical wrist, random)" "lm" -- "${k[@]}" --solver lm
