#!/usr/bin/env bash
# Laser SLAM speed as the user meets it (issue #24): the whole `strata run`, wall clock and peak
# memory, on one core (taskset -c 1), for the Intel pipeline with loop closure and the paper room
# rendered as a Hokuyo UTM-30LX through pipelines/laser_slam.yaml, each front end. Pass other
# strata binaries to compare builds side by side in one run (a baseline built from another
# commit in a git worktree):
#
#   build/bin/strata sim scenes/paper_room.yaml out/paper_room_utm30 --set robot.laser.step_deg=0.25 \
#     --set robot.laser.rate_hz=40 --set robot.laser.max_range=30 --set robot.camera.rate_hz=0.5
#   bench/slam_speed.sh build/bin/strata [../base/build/bin/strata ...]
#
# Prints one line per binary and run: log seconds, wall seconds, the real-time factor, peak
# memory (maximum resident set size) and the busiest stages. STRATA_FRONT_ENDS="icp" (or
# "correlative") runs one front end only; both by default.
set -euo pipefail
cd "$(dirname "$0")/.."
utm="${STRATA_UTM30_DATASET:-out/paper_room_utm30}"
[ -d "$utm" ] || { echo "slam_speed: no $utm (render it: see the header)" >&2; exit 2; }
[ $# -gt 0 ] || set -- build/bin/strata
out="$(mktemp -d)"
run() {  # binary label log_seconds pipeline args...
  local bin=$1 label=$2 seconds=$3 pipeline=$4
  shift 4
  local dir="$out/$(echo "$bin $label" | tr -c 'a-zA-Z0-9' '_')"
  /usr/bin/time -f "%e %M" -o "$dir.time" taskset -c 1 "$bin" run "$pipeline" --out "$dir" \
    --metrics "$dir.json" -q "$@" > "$dir.log" 2>&1
  python3 - "$bin" "$label" "$seconds" "$dir.time" "$dir.json" <<'PY'
import json, sys
binary, label, seconds, time_file, metrics = sys.argv[1:]
wall, rss_kb = open(time_file).read().split()[-2:]
m = json.load(open(metrics))
busy = sorted(((s["busy_seconds"], s["id"]) for s in m["stages"]), reverse=True)[:3]
print(f"{binary}: {label}: {float(seconds):.1f} s of log in {float(wall):.1f} s wall = "
      f"{float(seconds) / float(wall):.1f}x real time, peak {int(rss_kb) / 1024:.0f} MB; busy "
      + ", ".join(f"{i} {b:.1f} s" for b, i in busy))
PY
}
for bin in "$@"; do
  for fe in ${STRATA_FRONT_ENDS:-correlative icp}; do
    run "$bin" "intel slam.$fe" 2691.0 pipelines/intel_slam.yaml --set slam.type=slam.$fe
    run "$bin" "UTM-30LX room slam.$fe" 94.3 pipelines/laser_slam.yaml --set log.path="$utm" \
      --set eval_slam.ground_truth="$utm/trajectory.txt" \
      --set eval_frontend.ground_truth="$utm/trajectory.txt" --set slam.type=slam.$fe
  done
done
rm -rf "$out"
