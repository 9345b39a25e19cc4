#!/bin/bash
# KITTI-07 calibration sensitivity: how far the Sim(3)-aligned ATE of evp-slam-run moves when the
# camera's focal length or principal point is perturbed by a little (sync, deterministic runs).
# A monocular map's scale drifts in the two turns of these 160 frames, and that drift, which
# dominates the ATE, depends on the camera's angular scale; so one ATE figure compared with
# another system's is only meaningful within this spread.
#
#   bench/kitti_sensitivity.sh [--build build] [--data ../shared/data/kitti07] [--work DIR]
#
# Uses ../shared/data/kitti07 (skips with a message when it is absent). Prints one line per run
# and a table; about 15 s per run on a 2-core machine.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build
data=$root/../shared/data/kitti07
work=$(mktemp -d /tmp/evp_kitti_sens.XXXXXX)
while [[ $# -gt 0 ]]; do
  case $1 in
    --build) build=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    -h|--help) sed -n 2,11p "$0"; exit 0 ;;
    *) echo "kitti_sensitivity: unknown option $1" >&2; exit 2 ;;
  esac
done
if [[ ! -f $data/calib.txt || ! -f $data/poses.txt ]]; then
  echo "kitti_sensitivity: $data (KITTI-07 with calib.txt and poses.txt) not found: skipped"
  exit 0
fi
mkdir -p "$work"
# P0 of calib.txt: fx 0 cx 0 0 fy cy 0 0 0 1 0.
read -r fx cx fy cy < <(awk '/^P0:/ {print $2, $4, $7, $8}' "$data/calib.txt")
size=$(python3 -c "import struct,sys; f=open(sys.argv[1],'rb'); f.read(16); w,h=struct.unpack('>II', f.read(8)); print(w, h)" "$(ls "$data"/image_0/*.png | head -1)")
read -r width height <<<"$size"

run() {  # run TAG FX_FACTOR CX_SHIFT_PX
  local tag=$1 f=$2 dx=$3
  python3 - "$work/$tag.yaml" "$width" "$height" "$fx" "$fy" "$cx" "$cy" "$f" "$dx" <<'PY'
import sys
out, w, h, fx, fy, cx, cy, f, dx = sys.argv[1:]
f = float(f)
open(out, "w").write(f"width: {w}\nheight: {h}\nfx: {float(fx) * f!r}\nfy: {float(fy) * f!r}\n"
                     f"cx: {float(cx) + float(dx)!r}\ncy: {float(cy)!r}\nfps: 10\n")
PY
  "$build/bin/evp-slam-run" --dataset "$data" --config "$root/config/sim/slam_kitti.yaml" \
    --camera "$work/$tag.yaml" --threading sync --trajectory "$work/$tag.traj" \
    --stats "$work/$tag.json" --no-progress --quiet-config 2>"$work/$tag.log"
  "$build/bin/evp-eval" ate --gt "$data/poses.txt" --gt-format kitti --gt-times "$data/times.txt" \
    --est "$work/$tag.traj" --align sim3 --json "$work/$tag.ate.json" >/dev/null 2>&1
  python3 - "$work/$tag" "$f" "$dx" <<'PY' | tee -a "$work/table.txt"
import json, sys
w, f, dx = sys.argv[1:]
a = json.load(open(w + ".ate.json")); s = json.load(open(w + ".json"))
print(f"| {float(f):.3f} | {float(dx):+.0f} | {a['rmse_m']:.3f} | {s['frames_tracked']}/{s['frames']} |")
PY
}

echo "| fx, fy factor | cx shift, px | ATE (Sim(3)), m | tracked |" | tee "$work/table.txt"
echo "|---|---|---|---|" | tee -a "$work/table.txt"
for f in 0.98 0.99 0.995 1.000 1.005 1.01; do run "f$f" "$f" 0; done
for dx in -2 2; do run "cx$dx" 1.000 "$dx"; done
echo "kitti_sensitivity: table in $work/table.txt"
