#!/usr/bin/env bash
# The batch table of BENCHMARKS.md: per configuration in batches of 1024,
# one thread and two, beside Pinocchio's single call measured in the same run,
# with each algorithm's operation count and the GFLOP/s it reaches.
# Usage: bench/batch_table.sh [target/release/kinetree] [CLOCK_GHZ] > rows.md
# kinetree runs pinned to one core (taskset -c 1) for the one-thread figure,
# the fastest of two runs; then unpinned with --threads 2.
set -euo pipefail
kt="${1:-target/release/kinetree}"
clock="${2:-2.6}"
corpus="${KINETREE_CORPUS:-../shared/corpus}"
pinocchio="${PINOCCHIO_RUN:-../shared/peers/pinocchio/run.sh}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
echo "| model | base | algorithm | Pinocchio (ns) | kinetree single (ns) | batch, 1 thread (ns) | batch / Pinocchio | batch, 2 threads (ns) | 2 threads speed-up | flops | GFLOP/s (1 thread) | % of peak |"
echo "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for m in panda ur5_robot talos_reduced human; do
  for base in fixed floating; do
    urdf="$corpus/urdf/$m.urdf"
    pin_flag=(); kt_flag=()
    if [ "$base" = floating ]; then pin_flag=(--free-flyer); kt_flag=(--floating-base); fi
    "$pinocchio" "$urdf" "${pin_flag[@]}" > "$tmp/pin" 2>/dev/null
    taskset -c 1 "$kt" bench "$urdf" "${kt_flag[@]}" --batch 1024 > "$tmp/kt1a"
    taskset -c 1 "$kt" bench "$urdf" "${kt_flag[@]}" --batch 1024 > "$tmp/kt1b"
    "$kt" bench "$urdf" "${kt_flag[@]}" --batch 1024 --threads 2 > "$tmp/kt2"
    python3 - "$m" "$base" "$clock" "$tmp" <<'PY'
import sys
m, base, clock, tmp = sys.argv[1], sys.argv[2], float(sys.argv[3]), sys.argv[4]
def lines(name):
    out, flops = {}, {}
    for line in open(f"{tmp}/{name}"):
        parts = line.split()
        if line.startswith("batch flops"):
            flops = dict(p.split("=") for p in parts[4:])
        elif len(parts) == 2:
            try:
                out[parts[0]] = float(parts[1])
            except ValueError:
                pass
    return out, flops
pin, _ = lines("pin")
a, flops = lines("kt1a")
b, _ = lines("kt1b")
two, _ = lines("kt2")
for alg in ["fk_frames", "frame_jacobian", "com", "rnea", "aba", "crba"]:
    one = min(a["batch_" + alg], b["batch_" + alg])
    single = min(a[alg], b[alg])
    p = pin.get(alg, float("nan"))
    f = int(flops[alg])
    gf = f / one
    print(f"| {m} | {base} | {alg} | {p:.1f} | {single:.1f} | {one:.1f} | {one / p:.2f} | "
          f"{two['batch_' + alg]:.1f} | {one / two['batch_' + alg]:.2f} | {f} | {gf:.1f} | {100 * gf / (16 * clock):.0f} % |")
PY
  done
done
