#!/usr/bin/env python3
"""Accuracy benchmark of issue 6 (scaffolding): the seed's field tests as rendered scenarios and
the real KITTI-07 frames, each run N times through evp-slam-run and scored with evp-eval.

  bench/accuracy_bench.py [--build build] [--runs 5] [--max-frames N] [--work /tmp/evp-bench]
                          [--only NAME ...] [--out docs/BENCHMARKS.md]

Rendered scenarios are metric (scale from telemetry) and aligned rigidly (SE(3)); KITTI-07 is
monocular without scale, aligned with Sim(3). Writes a Markdown table (median of the runs with
the min-max spread) and the ATE figure of the median run per dataset. A benchmark is not a test:
slow or inaccurate results are reported, but a run that crashes, tracks nothing or writes no
trajectory makes the script exit non-zero. Python standard library only.
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.environ.get("EVP_SHARED_DATA", os.path.join(os.path.dirname(ROOT), "shared", "data"))

# name, scenario file (None = an existing dataset folder), alignment, seed figure (m) if any
DATASETS = [
    ("indoor_circle", "config/scenarios/indoor_circle.yaml", "se3", 0.166),
    ("football_field", "config/scenarios/football_field.yaml", "se3", 2.8),
    ("paved_square", "config/scenarios/paved_square.yaml", "se3", 1.4),
    ("crop_rows_lawnmower", "config/scenarios/crop_rows_lawnmower.yaml", "se3", None),
    ("kitti07", None, "sim3", None),
]


def run(cmd, log):
    with open(log, "w") as f:
        f.write("$ " + " ".join(cmd) + "\n")
        f.flush()
        return subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT).returncode


def machine():
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {model}, {platform.system()} {platform.release()}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--max-frames", type=int, default=-1)
    ap.add_argument("--work", default="/tmp/evp-bench")
    ap.add_argument("--only", nargs="*", default=None)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "BENCHMARKS.md"))
    ap.add_argument("--figures", default=os.path.join(ROOT, "docs", "images", "bench"))
    a = ap.parse_args()
    bin_dir = os.path.join(a.build, "bin")
    for exe in ("evp-render-flight", "evp-slam-run", "evp-eval"):
        if not os.path.exists(os.path.join(bin_dir, exe)):
            sys.exit(f"accuracy_bench: {bin_dir}/{exe} missing (build first)")
    os.makedirs(a.work, exist_ok=True)
    os.makedirs(a.figures, exist_ok=True)
    rows, failures = [], []
    for name, scenario, align, seed in DATASETS:
        if a.only and name not in a.only:
            continue
        work = os.path.join(a.work, name)
        os.makedirs(work, exist_ok=True)
        if scenario:
            dataset = os.path.join(work, "dataset")
            if not os.path.exists(os.path.join(dataset, "groundtruth.txt")):
                cmd = [os.path.join(bin_dir, "evp-render-flight"), "--scenario",
                       os.path.join(ROOT, scenario), "--out", dataset, "--quiet"]
                if run(cmd, os.path.join(work, "render.log")) != 0:
                    failures.append(f"{name}: rendering failed (see {work}/render.log)")
                    continue
            gt = ["--gt", os.path.join(dataset, "groundtruth.txt")]
        else:
            dataset = os.path.join(SHARED, "kitti07")
            if not os.path.exists(os.path.join(dataset, "poses.txt")):
                print(f"accuracy_bench: skipping {name}: no {dataset}")
                continue
            gt = ["--gt", os.path.join(dataset, "poses.txt"), "--gt-format", "kitti",
                  "--gt-times", os.path.join(dataset, "times.txt")]
        results = []
        for k in range(a.runs):
            traj = os.path.join(work, f"run{k}_trajectory.txt")
            stats = os.path.join(work, f"run{k}_stats.json")
            ate = os.path.join(work, f"run{k}_ate.json")
            for f in (traj, stats, ate):
                if os.path.exists(f):
                    os.remove(f)
            cmd = [os.path.join(bin_dir, "evp-slam-run"), "--dataset", dataset, "--trajectory", traj,
                   "--stats", stats, "--no-progress", "--quiet-config"]
            if a.max_frames >= 0:
                cmd += ["--max-frames", str(a.max_frames)]
            t0 = time.time()
            code = run(cmd, os.path.join(work, f"run{k}_slam.log"))
            if code != 0 or not os.path.exists(traj) or not os.path.exists(stats):
                failures.append(f"{name} run {k}: evp-slam-run exit {code}, see {work}/run{k}_slam.log")
                continue
            with open(stats) as f:
                s = json.load(f)
            if s.get("frames_tracked", 0) == 0:
                failures.append(f"{name} run {k}: no frame tracked")
                continue
            code = run([os.path.join(bin_dir, "evp-eval"), "ate", *gt, "--est", traj, "--align", align,
                        "--json", ate], os.path.join(work, f"run{k}_eval.log"))
            if code != 0:
                failures.append(f"{name} run {k}: evp-eval exit {code}, see {work}/run{k}_eval.log")
                continue
            with open(ate) as f:
                e = json.load(f)
            results.append({"k": k, "ate": e, "stats": s, "wall": time.time() - t0})
            print(f"{name} run {k}: ATE RMSE {e['rmse_m']:.3f} m, tracked "
                  f"{s['frames_tracked']}/{s['frames']}, track median {s['track_ms_median']:.1f} ms")
        if not results:
            continue
        rmse = [r["ate"]["rmse_m"] for r in results]
        med = statistics.median(rmse)
        best = min(results, key=lambda r: abs(r["ate"]["rmse_m"] - med))
        fig = os.path.join(a.figures, f"{name}_ate.png")
        run([os.path.join(bin_dir, "evp-eval"), "ate", *gt, "--est",
             os.path.join(work, f"run{best['k']}_trajectory.txt"), "--align", align, "--plot", fig,
             "--title", f"{name}: evp-slam-run (run {best['k']}, median ATE)"] +
            (["--plot-plane", "xz"] if name == "kitti07" else []), os.path.join(work, "figure.log"))
        length = best["ate"]["gt_length_m"]
        tracked = [100.0 * r["stats"]["frames_tracked"] / max(1, r["stats"]["frames"]) for r in results]
        rows.append({
            "name": name, "align": align, "runs": len(results), "rmse": med, "min": min(rmse),
            "max": max(rmse), "percent": 100.0 * med / length if length > 0 else float("nan"),
            "tracked": statistics.median(tracked),
            "track_ms": statistics.median(r["stats"]["track_ms_median"] for r in results),
            "seed": seed, "figure": os.path.relpath(fig, os.path.dirname(a.out)), "length": length,
        })
    with open(a.out, "w") as f:
        f.write("# Benchmarks\n\nGenerated by `bench/accuracy_bench.py` on "
                f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; machine: {machine()}.\n\n")
        f.write("## Accuracy\n\nATE RMSE after alignment, median of the runs (min - max); "
                "rendered flights are metric (scale from telemetry) and aligned with SE(3), "
                "KITTI-07 with Sim(3).\n\n")
        f.write("| dataset | align | runs | ATE RMSE [m] | spread [m] | % of path | path [m] | "
                "frames tracked | track ms (median) | seed system [m] |\n")
        f.write("|---|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            seed = f"{r['seed']:.3f}" if r["seed"] is not None else "-"
            f.write(f"| {r['name']} | {r['align']} | {r['runs']} | {r['rmse']:.3f} | "
                    f"{r['min']:.3f} - {r['max']:.3f} | {r['percent']:.2f} | {r['length']:.1f} | "
                    f"{r['tracked']:.1f} % | {r['track_ms']:.1f} | {seed} |\n")
        f.write("\n")
        for r in rows:
            f.write(f"### {r['name']}\n\n![{r['name']}]({r['figure']})\n\n")
        if failures:
            f.write("## Failed runs\n\n" + "".join(f"- {x}\n" for x in failures))
    print(f"accuracy_bench: wrote {a.out}")
    for x in failures:
        print("accuracy_bench: FAILED " + x, file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
