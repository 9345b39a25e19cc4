#!/usr/bin/env bash
# Camera benchmark: evp-camera publish rate and CPU for 640x380 JPEG from a folder as fast as
# possible on one core (target >= 200 frames/s), and LCM loopback latency of an image message
# (median, p99). Several runs each; prints the figures and never fails on a slow machine
# (exit 0 unless a program is missing or crashes).
#
#   bench/camera_bench.sh [BUILD_DIR] [RUNS]      (default: build 3)
#
# Runs inside a private network namespace (unshare -n, root) so udpm traffic stays on a
# loopback nobody else hears; without root it measures the rate on memq:// and skips latency.
# Input: 640x380 JPEG tiles cut from a shared aerial texture (or ImageMagick noise).
set -uo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$here/build}" && pwd)" || { echo "camera_bench: no build dir" >&2; exit 1; }
runs="${2:-3}"
frames=2000
cam="$build/bin/evp-camera"
lat="$build/bin/evp_lcm_latency_bench"
[ -x "$cam" ] || { echo "camera_bench: $cam missing (build first)" >&2; exit 1; }

if [ -z "${EVP_BENCH_NETNS:-}" ] && [ "$(id -u)" -eq 0 ] && command -v unshare >/dev/null; then
  EVP_BENCH_NETNS=1 exec unshare -n "$0" "$build" "$runs"
fi
if [ -n "${EVP_BENCH_NETNS:-}" ]; then
  ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo
  url='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
else
  echo "camera_bench: not root: publish rate on memq://, no latency figures"
  url='memq://'
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
texture="${EVP_SHARED_DATA:-$here/../shared/data}/textures/farmland_mixed_boruszyn_img_4858.jpg"
if [ -f "$texture" ]; then
  convert "$texture" -resize '3200x2280!' -crop 640x380 +repage -quality 90 "$work/tile%03d.jpg"
else
  for i in $(seq 0 9); do
    convert -size 640x380 xc:gray50 -seed "$i" +noise Random -blur 0x1.5 -quality 90 "$work/tile$i.jpg"
  done
fi
echo "camera_bench: $(ls "$work" | wc -l) input JPEGs 640x380 ($(du -sk "$work" | cut -f1) KB), $frames frames per run, $runs runs, url $url"
echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"

pin=""
command -v taskset >/dev/null && pin="taskset -c 0"
for colour in gray bgr; do
  for r in $(seq 1 "$runs"); do
    /usr/bin/time -f "%e %U %S" -o "$work/time" $pin "$cam" --source "$work" --loop --fps 0 \
      --colour "$colour" --max-images "$frames" --lcm-url "$url" --log-level warn > "$work/out" 2> "$work/err" \
      || { echo "camera_bench: evp-camera failed"; cat "$work/err"; exit 1; }
    rate=$(sed -n 's/^publish_rate_hz: //p' "$work/out")
    read -r wall user sys < "$work/time"
    awk -v c="$colour" -v r="$r" -v rate="$rate" -v wall="$wall" -v user="$user" -v sys="$sys" -v n="$frames" \
      'BEGIN { cpu = user + sys; cap = n / cpu; printf "evp-camera %s JPEG q90 640x380 pinned to 1 core, run %d: %.0f frames/s published, CPU %.0f%% of the core, %.2f ms CPU/frame incl. start-up = %.0f frames per CPU-second%s\n", c, r, rate, 100 * cpu / wall, 1000 * cpu / n, cap, (rate >= 200 ? "" : (cap >= 200 ? "  [wall rate below 200/s: the core was shared, see load]" : "  [below the 200 frames/s target]")) }'
  done
done

if [ "$url" != "memq://" ]; then
  if [ -x "$lat" ]; then
    for colour in gray bgr; do
      for r in $(seq 1 "$runs"); do
        printf "run %d: " "$r"
        "$lat" --url "$url" --count 300 --rate 30 --colour "$colour" 2>/dev/null || echo "latency bench failed"
      done
    done
  else
    echo "camera_bench: $lat missing: latency skipped (it is built by a full build, bench/CMakeLists.txt)"
  fi
fi
exit 0
