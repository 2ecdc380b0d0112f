#!/usr/bin/env bash
# The paper pipeline (pipelines/paper_2p5d.yaml, the simulated paper room) run with the true
# extrinsics, with those `strata calibrate` finds from the default board capture
# (scenes/calib_board.yaml, 20 poses, from a guess 10 cm and 10 deg off), and with the camera's
# orientation off by a known angle (the board scene's calibration.yaml rendered with the camera
# turned: --set robot.camera.pitch_deg=P, yaw_deg, roll_deg). Prints a markdown table of the
# fused map's detection and false-obstacle rates and IoU (fused_eval.json).
#
#   tools/calib_pipeline_table.sh [OUT]        # default OUT: out/calib_pipeline
#
# Needs out/paper_room (build/bin/strata sim scenes/paper_room.yaml out/paper_room) and
# build/bin/strata. About 15 s per row on one core.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/calib_pipeline}"
strata=build/bin/strata
[[ -d out/paper_room ]] || { echo "calib_pipeline_table: no out/paper_room (strata sim scenes/paper_room.yaml out/paper_room)" >&2; exit 2; }
mkdir -p "$out"

"$strata" sim scenes/calib_board.yaml "$out/capture" --force > /dev/null 2>&1
"$strata" calibrate "$out/capture" --init 0.1,0.1,0.33,10,-10,10 \
  --out "$out/calibrated/calibration.yaml" > /dev/null 2> "$out/calibrated.log"

rows=("true|out/paper_room/calibration.yaml"
      "calibrated from the 20 board poses|$out/calibrated/calibration.yaml")
for off in pitch_deg=0.5 pitch_deg=1 pitch_deg=2 pitch_deg=5 yaw_deg=1 yaw_deg=2 roll_deg=1 roll_deg=2; do
  name="${off%%=*}"; value="${off#*=}"
  dir="$out/${name}_${value}"
  "$strata" sim scenes/calib_board.yaml "$dir" --force --set "robot.camera.$off" \
    --set calibration.poses.count=3 > /dev/null 2>&1
  rows+=("${name%_deg} off by $value deg|$dir/calibration.yaml")
done

echo "| extrinsics the paper pipeline uses | fused detection | false obstacles | IoU |"
echo "|---|---|---|---|"
for row in "${rows[@]}"; do
  label="${row%%|*}"; calibration="${row#*|}"
  run="$out/run_$(echo "$label" | tr -c 'a-z0-9' '_')"
  "$strata" run pipelines/paper_2p5d.yaml --out "$run" --set "log.calibration=$calibration" > /dev/null 2>&1
  python3 - "$run/fused_eval.json" "$label" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
print(f"| {sys.argv[2]} | {100 * d['detection_rate']:.2f} % | {100 * d['false_obstacle_rate']:.2f} % | "
      f"{100 * d['iou']:.2f} % |")
EOF
done
