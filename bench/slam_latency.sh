#!/usr/bin/env bash
# End-to-end latency of the real processes over LCM: evp-camera publishes a rendered dataset's
# images (JPEG 640x380 gray, 30 fps, wall-clock stamps) on IMAGE, evp-slam (config/sim/slam.yaml:
# async mapping, 1000 features, queue of 2) tracks them and publishes POSE, and
# evp_slam_latency_bench pairs each POSE with its IMAGE (median, p99, drops). Each process runs
# under /usr/bin/time (CPU, peak RSS); evp-slam is stopped with SIGINT at the end and the time it
# takes to exit is measured. A benchmark: slow figures never fail it; exit 1 only when a program
# is missing, crashes, or no POSE came back.
#
#   bench/slam_latency.sh BUILD_DIR DATASET SECONDS OUT_DIR
#
# As root it re-executes itself in a private network namespace (unshare -n; loopback with a
# multicast route, as scripts/sim-mission does), so the udpm traffic stays on a loopback nobody
# else hears. Without root it skips (exit 0, message).
set -uo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "$1" && pwd)" || { echo "slam_latency: no build dir" >&2; exit 1; }
dataset="$2"
seconds="$3"
out="$4"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
bin="$build/bin"
for exe in evp-camera evp-slam evp_slam_latency_bench; do
  [ -x "$bin/$exe" ] || { echo "slam_latency: $bin/$exe missing (build first)" >&2; exit 1; }
done
if [ -z "${EVP_BENCH_NETNS:-}" ]; then
  if [ "$(id -u)" -ne 0 ] || ! command -v unshare >/dev/null; then
    echo "slam_latency: SKIPPED: needs root and unshare for a private network namespace"
    echo '{"skipped": "needs root and unshare for a private network namespace"}' > "$out/summary.json"
    exit 0
  fi
  EVP_BENCH_NETNS=1 exec unshare -n "$0" "$@"
fi
ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo || exit 1
url='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
frames=$(awk -v s="$seconds" 'BEGIN { printf "%d", s * 30 }')
cd "$here"

"$bin/evp_slam_latency_bench" --url "$url" --idle-s 5 --max-s $((seconds * 3 + 60)) \
  --json "$out/latency.json" > "$out/listener.log" 2>&1 &
listener=$!
/usr/bin/time -f "%e %U %S %M" -o "$out/slam.time" "$bin/evp-slam" --config config/sim/slam.yaml \
  --lcm-url "$url" --log-level info > "$out/slam.log" 2>&1 &
slam=$!
# Wait (bounded) until evp-slam has subscribed, so the first images are not lost.
for _ in $(seq 1 200); do
  grep -q "listening on" "$out/slam.log" 2>/dev/null && break
  kill -0 "$slam" 2>/dev/null || break
  sleep 0.05
done
grep -q "listening on" "$out/slam.log" || { echo "slam_latency: evp-slam did not start"; cat "$out/slam.log"; kill "$listener"; exit 1; }

/usr/bin/time -f "%e %U %S %M" -o "$out/camera.time" "$bin/evp-camera" --source "$dataset" \
  --fps 30 --timestamps wall --max-images "$frames" --loop --lcm-url "$url" --log-level warn \
  > "$out/camera.log" 2>&1
cam_rc=$?
wait "$listener"
listener_rc=$?
# SIGINT to evp-slam itself (GNU time, its parent here, ignores SIGINT while it waits).
slam_pid=$(pgrep -P "$slam" | head -1)
t0=$(date +%s.%N)
kill -INT "${slam_pid:-$slam}"
wait "$slam"
slam_rc=$?
t1=$(date +%s.%N)
load=$(cut -d' ' -f1-3 /proc/loadavg)
read -r cw cu cs cm < "$out/camera.time" || true
read -r sw su ss sm < "$out/slam.time" || true
stop_s=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
cat > "$out/summary.json" <<JSON
{"seconds": $seconds, "frames": $frames, "camera_rc": $cam_rc, "slam_rc": $slam_rc,
 "listener_rc": $listener_rc, "slam_stop_s": $stop_s, "load": "$load",
 "camera": {"wall_s": ${cw:-0}, "user_s": ${cu:-0}, "sys_s": ${cs:-0}, "peak_rss_kb": ${cm:-0}},
 "slam": {"wall_s": ${sw:-0}, "user_s": ${su:-0}, "sys_s": ${ss:-0}, "peak_rss_kb": ${sm:-0}}}
JSON
cat "$out/listener.log"
echo "slam_latency: evp-camera exit $cam_rc, ${cu:-?}+${cs:-?} s CPU over ${cw:-?} s, peak RSS ${cm:-?} KB"
echo "slam_latency: evp-slam exit $slam_rc, ${su:-?}+${ss:-?} s CPU over ${sw:-?} s, peak RSS ${sm:-?} KB, stopped ${stop_s} s after SIGINT"
grep -i "stopped:" "$out/slam.log" | tail -1
if [ "$cam_rc" -ne 0 ] || [ "$slam_rc" -ne 0 ] || [ "$listener_rc" -ne 0 ]; then
  echo "slam_latency: FAILED (a process failed or no message arrived; logs in $out)"
  exit 1
fi
exit 0
