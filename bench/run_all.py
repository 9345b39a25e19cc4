#!/usr/bin/env python3
"""EVP benchmark suite (issues 3 and 6): accuracy, speed, scaling and camera figures in one run.

  bench/run-all [--quick] [--build build] [--runs N] [--work DIR] [--out docs/BENCHMARKS.md]
                [--figures docs/images/bench] [--only accuracy speed latency scaling camera]
                [--scenarios NAME ...] [--loop-closing] [--pace camera|unpaced]

Writes docs/BENCHMARKS.md (tables) and the figures in docs/images/bench/ (plus results.json,
every figure measured). Sections:
- accuracy: the seed's three field tests as rendered scenarios (config/scenarios/*.yaml,
  evp-render-flight, telemetry with altitude: metric, aligned SE(3) only) and the crop-rows
  flight, plus the real KITTI-07 frames (../shared/data/kitti07, Sim(3)); each N runs of
  evp-slam-run (async local mapping, as evp-slam runs it, images at the camera rate with
  --realtime unless --pace unpaced; N = 5, --quick 1), median and
  min-max of the ATE RMSE, frames tracked, and the seed's figure beside ours.
- speed: tracking time per frame (median, p95) from those runs (640x380, 1000 features;
  KITTI 2000 features), local mapping per keyframe from one sync run each (inline, timed),
  wall and CPU time, peak memory; end-to-end IMAGE -> POSE latency of the real evp-camera and
  evp-slam processes over LCM in a private network namespace (bench/slam_latency.sh).
- scaling: tracking time and memory against flight length (one 10-minute rendered flight,
  bench/scenarios/long_flight.yaml, per-frame timeline; windows ending at 1, 5, 10 min) and
  against the number of features (500, 1000, 2000 on its first minute).
- loop: loop closing on (bench/loop_closing.yaml; off by default): 3 async runs (--quick 1) of
  each rendered scenario: loops closed, wall time per closed loop and per keyframe, ATE beside
  the accuracy runs' (loop closing off).
- camera: bench/camera_bench.sh (evp-camera publish rate and CPU, LCM image latency).
The machine (cores, model, memory) and the load average during the run are recorded; CPU time
is given beside wall time because the machine may be shared.

A benchmark is not a test: slow or inaccurate figures are reported, never a failure. The exit
status is non-zero when a program crashes, writes no output, or tracks no frame of a whole
sequence. KITTI parts skip with a message when the shared data is absent. --quick: 1 run, short
sequences, for development. Python standard library; matplotlib (python3-matplotlib) for the
scaling figures if installed.
"""
import argparse
import csv
import hashlib
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHARED = os.environ.get("EVP_SHARED_DATA", os.path.join(os.path.dirname(ROOT), "shared", "data"))

# name, scenario, seed system's figure (m) or None, what the seed flew
SCENARIOS = [
    ("indoor_circle", "config/scenarios/indoor_circle.yaml", 0.166, "indoor circle r = 2.2 m"),
    ("football_field", "config/scenarios/football_field.yaml", 2.8, "low-texture field ~27 x 28 m"),
    ("paved_square", "config/scenarios/paved_square.yaml", 1.4, "textured square ~27.5 x 9 m"),
    ("crop_rows_lawnmower", "config/scenarios/crop_rows_lawnmower.yaml", None, "crop rows 4 x 36 m"),
]
LONG_FLIGHT = "bench/scenarios/long_flight.yaml"
KITTI_CONFIG = "config/sim/slam_kitti.yaml"  # the maintained KITTI settings (2000 features, forward camera)
# Datasets with one extra sync run (local mapping inline: mapping time per keyframe, CPU per frame).
SYNC_SETS = ("paved_square", "kitti07")
# Runs per rendered scenario of the loop section (loop closing on).
LOOP_RUNS = 3
SECTIONS = ["accuracy", "loop", "latency", "scaling", "camera"]


def length_windows(rows, quick):
    """Per-window figures of a --timeline CSV: the minute ending at 1, 5, 10 min (quick: 0.5, 1)."""
    t_first = float(rows[0]["t_s"]) if rows else 0.0
    windows = []
    for m in ([0.5, 1] if quick else [1, 5, 10]):
        lo, hi = (m - (0.5 if quick else 1)) * 60, m * 60
        win = [r for r in rows if lo <= float(r["t_s"]) - t_first < hi]
        upto = [r for r in rows if float(r["t_s"]) - t_first < hi]
        if not win:
            continue
        ms = [float(r["track_ms"]) for r in win if r["state"] in ("OK", "RELOCALIZED", "LOST")]
        cpu = [float(r["cpu_ms"]) for r in win if "cpu_ms" in r]
        last = upto[-1]
        windows.append({
            "minute": m, "frames": len(win),
            "tracked": sum(1 for r in win if r["state"] in ("OK", "RELOCALIZED")),
            "track_ms_median": statistics.median(ms) if ms else None,
            "track_ms_p95": sorted(ms)[int(0.95 * (len(ms) - 1))] if ms else None,
            "process_cpu_ms_mean": sum(cpu) / len(cpu) if cpu else None,
            "rss_mb": float(last["rss_mb"]), "keyframes": int(last["keyframes"]),
            "map_points": int(last["map_points"]), "wall_s": float(last["wall_s"])})
    return windows


def tracking_losses(rows):
    """Episodes of a --timeline CSV where tracking was lost: flight time, frames lost, how it
    ended (relocalised, a new map, or the end of the run) and the keypoints extracted over the
    second before the loss against the whole run's median (when the timeline has them)."""
    t_first = float(rows[0]["t_s"]) if rows else 0.0
    has_kp = bool(rows) and "keypoints" in rows[0]
    all_kp = statistics.median(int(r["keypoints"]) for r in rows) if has_kp else None
    out, i = [], 0
    while i < len(rows):
        if rows[i]["state"] != "LOST":
            i += 1
            continue
        j = i
        while j < len(rows) and rows[j]["state"] == "LOST":
            j += 1
        end = "end of run" if j == len(rows) else \
            ("new map" if rows[j]["state"] == "INITIALIZING" else "relocalised")
        t0 = float(rows[i]["t_s"])
        before = [int(r["keypoints"]) for r in rows[max(0, i - 30):i + 1]] if has_kp else []
        out.append({"t_s": t0 - t_first, "frame": int(rows[i]["frame"]), "frames_lost": j - i,
                    "ended": end,
                    "keypoints_before_median": statistics.median(before) if before else None,
                    "keypoints_run_median": all_kp})
        i = j
    return out


class Suite:
    def __init__(self, a):
        self.a = a
        self.bin = os.path.join(a.build, "bin")
        self.failures = []
        self.notes = []
        self.results = {"quick": a.quick, "runs": a.runs}
        self.loads = []
        self._stop = threading.Event()
        self.t0 = time.time()

    # --- helpers -------------------------------------------------------------------------
    def exe(self, name):
        return os.path.join(self.bin, name)

    def run(self, cmd, log, env=None):
        """Runs cmd with stdout+stderr into log; returns (exit code, wall s)."""
        t = time.time()
        with open(log, "w") as f:
            f.write("$ " + " ".join(cmd) + "\n")
            f.flush()
            code = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT, cwd=ROOT,
                                  env=env).returncode
        return code, time.time() - t

    def fail(self, msg):
        print("run-all: FAILED " + msg, file=sys.stderr, flush=True)
        self.failures.append(msg)

    def say(self, msg):
        print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)

    def sample_load(self):
        while not self._stop.wait(5.0):
            with open("/proc/loadavg") as f:
                self.loads.append((time.time() - self.t0, float(f.read().split()[0])))

    def host_reference(self):
        """evp_host_reference_bench (ORB extraction of a generated 640x380 image, one thread):
        the host's speed when a section starts; None when the tool is missing or fails."""
        exe = self.exe("evp_host_reference_bench")
        if not os.path.exists(exe):
            return None
        out = os.path.join(self.a.work, "host_reference.json")
        code, _ = self.run([exe, "--json", out], out + ".log")
        if code != 0 or not os.path.exists(out):
            self.notes.append(f"evp_host_reference_bench exit {code} (see {out}.log)")
            return None
        with open(out) as f:
            return json.load(f)

    def machine(self):
        model = platform.machine()
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
        mem_gb = 0.0
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemTotal"):
                    mem_gb = int(line.split()[1]) / 1024 / 1024
        return {"cores": os.cpu_count(), "model": model, "memory_gib": round(mem_gb, 1),
                "kernel": f"{platform.system()} {platform.release()}"}

    def render(self, name, scenario, max_frames=None):
        """Renders scenario into the work dir once (kept while the scenario file is unchanged)."""
        out = os.path.join(self.a.work, "datasets", name)
        with open(os.path.join(ROOT, scenario), "rb") as f:
            stamp = hashlib.sha1(f.read() + str(max_frames).encode()).hexdigest()
        stamp_file = out + ".stamp"
        if os.path.exists(stamp_file) and open(stamp_file).read() == stamp and \
                os.path.exists(os.path.join(out, "groundtruth.txt")):
            return out
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(os.path.dirname(out), exist_ok=True)
        cmd = [self.exe("evp-render-flight"), "--scenario", os.path.join(ROOT, scenario),
               "--out", out, "--quiet"]
        if max_frames:
            cmd += ["--max-frames", str(max_frames)]
        self.say(f"rendering {name} ({scenario}{', %d frames' % max_frames if max_frames else ''})")
        code, wall = self.run(cmd, out + ".render.log")
        if code != 0 or not os.path.exists(os.path.join(out, "groundtruth.txt")):
            self.fail(f"{name}: evp-render-flight exit {code} (see {out}.render.log)")
            return None
        with open(stamp_file, "w") as f:
            f.write(stamp)
        self.say(f"rendered {name} in {wall:.0f} s")
        return out

    def slam_run(self, tag, dataset, work, threading_mode, extra=(), timeline=False, paced=False):
        """One evp-slam-run; returns the stats dict (None on failure, recorded). paced: with
        --pace camera, images are handed over at the camera rate (evp-slam-run --realtime)."""
        os.makedirs(work, exist_ok=True)
        traj = os.path.join(work, f"{tag}_trajectory.txt")
        stats = os.path.join(work, f"{tag}_stats.json")
        if self.a.reuse_runs:
            # Assemble from the runs already in the work folder (an interrupted suite).
            if os.path.exists(traj) and os.path.exists(stats):
                with open(stats) as f:
                    s = json.load(f)
                s["trajectory"] = traj
                s["log"] = os.path.join(work, f"{tag}_slam.log")
                return s
            self.notes.append(f"{os.path.basename(work)} {tag}: not run (--reuse-runs)")
            return None
        for f in (traj, stats):
            if os.path.exists(f):
                os.remove(f)
        cmd = [self.exe("evp-slam-run"), "--dataset", dataset, "--trajectory", traj,
               "--stats", stats, "--threading", threading_mode, "--no-progress", "--quiet-config",
               *extra]
        if timeline:
            cmd += ["--timeline", os.path.join(work, f"{tag}_timeline.csv")]
        if paced and self.a.pace == "camera":
            cmd += ["--realtime"]
        log = os.path.join(work, f"{tag}_slam.log")
        code, wall = self.run(cmd, log)
        if code != 0 or not os.path.exists(traj) or not os.path.exists(stats):
            self.fail(f"{os.path.basename(work)} {tag}: evp-slam-run exit {code}, no output or "
                      f"crash (see {log})")
            return None
        with open(stats) as f:
            s = json.load(f)
        s["trajectory"] = traj
        s["log"] = log
        if s.get("frames_tracked", 0) == 0:
            self.fail(f"{os.path.basename(work)} {tag}: no frame tracked in the whole sequence")
            return None
        return s

    def ate(self, gt_args, traj, align, out_json, plot=None, title=None, plane=None):
        cmd = [self.exe("evp-eval"), "ate", *gt_args, "--est", traj, "--align", align,
               "--json", out_json]
        if plot:
            cmd += ["--plot", plot, "--title", title]
            if plane:
                cmd += ["--plot-plane", plane]
        code, _ = self.run(cmd, out_json + ".log")
        if code != 0:
            self.fail(f"evp-eval on {traj}: exit {code} (see {out_json}.log)")
            return None
        with open(out_json) as f:
            return json.load(f)

    # --- sections ------------------------------------------------------------------------
    def accuracy(self):
        a = self.a
        rows = []
        sets = []
        loop_cfg = ["--config", os.path.join(ROOT, "bench", "loop_closing.yaml")] if a.loop_closing else []
        for name, scenario, seed, what in SCENARIOS:
            if a.scenarios and name not in a.scenarios:
                continue
            ds = self.render(name, scenario, 300 if a.quick else None)
            if ds:
                sets.append((name, ds, "se3", seed, what, ["--gt", os.path.join(ds, "groundtruth.txt")],
                             loop_cfg))
        kitti = os.path.join(SHARED, "kitti07")
        if a.scenarios and "kitti07" not in a.scenarios:
            pass
        elif os.path.exists(os.path.join(kitti, "poses.txt")):
            sets.append(("kitti07", kitti, "sim3", None, "KITTI odometry 07, 160 real frames",
                         ["--gt", os.path.join(kitti, "poses.txt"), "--gt-format", "kitti",
                          "--gt-times", os.path.join(kitti, "times.txt")],
                         ["--config", os.path.join(ROOT, KITTI_CONFIG)]))
        else:
            msg = f"KITTI-07 skipped: {kitti} not found (set EVP_SHARED_DATA)"
            print("run-all: " + msg)
            self.notes.append(msg)
        for name, ds, align, seed, what, gt, extra in sets:
            work = os.path.join(a.work, "accuracy", name)
            runs = []
            for k in range(a.runs):
                s = self.slam_run(f"async{k}", ds, work, "async", extra, paced=True)
                if not s:
                    continue
                e = self.ate(gt, s["trajectory"], align, os.path.join(work, f"async{k}_ate.json"))
                if not e:
                    continue
                runs.append({"k": k, "stats": s, "ate": e})
                self.say(f"{name} async run {k}: ATE {e['rmse_m']:.3f} m ({align}), tracked "
                         f"{s['frames_tracked']}/{s['frames']}, track ms median "
                         f"{s['track_ms_median']:.1f} p95 {s['track_ms_p95']:.1f}, "
                         f"{s['wall_s']:.0f} s wall {s['cpu_s']:.0f} s CPU")
            sync = self.slam_run("sync", ds, work, "sync", extra) if name in SYNC_SETS else None
            sync_ate = None
            if sync:
                sync_ate = self.ate(gt, sync["trajectory"], align, os.path.join(work, "sync_ate.json"))
                self.say(f"{name} sync run: ATE {sync_ate['rmse_m'] if sync_ate else float('nan'):.3f} m, "
                         f"mapping ms/keyframe median {sync.get('mapping_ms_median')} "
                         f"({sync.get('mapping_keyframes_timed')} keyframes)")
            if not runs:
                continue
            rmse = [r["ate"]["rmse_m"] for r in runs]
            med = statistics.median(rmse)
            best = min(runs, key=lambda r: abs(r["ate"]["rmse_m"] - med))
            fig = os.path.join(a.figures, f"{name}_ate.png")
            self.ate(gt, best["stats"]["trajectory"], align, os.path.join(work, "figure_ate.json"),
                     plot=fig, title=f"{name}: evp-slam-run async, run {best['k'] + 1} of "
                     f"{len(runs)} (median ATE)", plane="xz" if name == "kitti07" else None)
            length = best["ate"]["gt_length_m"]
            rows.append({
                "name": name, "what": what, "align": align, "runs": len(runs), "pace": a.pace,
                "rmse_median_m": med, "rmse_min_m": min(rmse), "rmse_max_m": max(rmse),
                "rmse_all_m": rmse,
                "percent_of_path": 100.0 * med / length if length > 0 else None,
                "path_m": length, "frames": best["stats"]["frames"],
                "tracked_percent_median": statistics.median(
                    100.0 * r["stats"]["frames_tracked"] / max(1, r["stats"]["frames"]) for r in runs),
                "tracked_min": min(r["stats"]["frames_tracked"] for r in runs),
                "tracked_after_init_percent_median": statistics.median(
                    100.0 * r["stats"]["frames_tracked"] /
                    max(1, r["stats"]["frames"] - max(0, r["stats"]["init_frame"])) for r in runs),
                "init_frame_median": statistics.median(r["stats"]["init_frame"] for r in runs),
                "resets_max": max(r["stats"].get("resets", 0) for r in runs),
                "scale_median": statistics.median(r["ate"].get("scale", 1.0) for r in runs),
                "seed_m": seed,
                "figure": os.path.relpath(fig, os.path.dirname(a.out)),
                "track_ms_median": statistics.median(r["stats"]["track_ms_median"] for r in runs),
                "track_ms_p95": statistics.median(r["stats"]["track_ms_p95"] for r in runs),
                "track_ms_mean": statistics.median(r["stats"]["track_ms_mean"] for r in runs),
                "track_thread_cpu_ms_median": statistics.median(
                    r["stats"].get("track_thread_cpu_ms_median", float("nan")) for r in runs),
                "track_thread_cpu_ms_p95": statistics.median(
                    r["stats"].get("track_thread_cpu_ms_p95", float("nan")) for r in runs),
                "wall_s": statistics.median(r["stats"]["wall_s"] for r in runs),
                "cpu_s": statistics.median(r["stats"]["cpu_s"] for r in runs),
                "peak_rss_mb": max(r["stats"]["peak_rss_mb"] for r in runs),
                # Mean local mapping per keyframe in the async runs, from the library's counters
                # (absent when the library does not count mapping.us.*).
                "async_mapping_ms_mean": statistics.median(
                    [r["stats"]["mapping_counter_ms_mean"]["total"] for r in runs
                     if "total" in r["stats"].get("mapping_counter_ms_mean", {})] or [float("nan")]),
                "async_mapping_steps_ms": {k: statistics.median(
                    r["stats"]["mapping_counter_ms_mean"].get(k, 0.0) for r in runs)
                    for k in runs[0]["stats"].get("mapping_counter_ms_mean", {})},
                # Loop closing (library counters, evp-slam-run --stats): loops closed per run and
                # the wall time of each closed loop; mean detection time per keyframe.
                "loop_closures_median": statistics.median(
                    r["stats"].get("loop_closures", 0) for r in runs),
                "loop_ms_median": statistics.median(
                    [r["stats"]["loop_ms_median"] for r in runs
                     if r["stats"].get("loop_ms_median") is not None] or [float("nan")]),
                "loop_ms_max": max(
                    [r["stats"]["loop_ms_max"] for r in runs
                     if r["stats"].get("loop_ms_max") is not None] or [float("nan")]),
                "loop_keyframe_ms_mean": statistics.median(
                    r["stats"].get("loop_keyframe_ms_mean", float("nan")) for r in runs),
                "sync": None if not sync else {
                    "rmse_m": sync_ate["rmse_m"] if sync_ate else None,
                    "frames_tracked": sync["frames_tracked"], "frames": sync["frames"],
                    "track_ms_median": sync["track_ms_median"], "track_ms_p95": sync["track_ms_p95"],
                    "mapping_ms_median": sync.get("mapping_ms_median"),
                    "mapping_ms_p95": sync.get("mapping_ms_p95"),
                    "mapping_ms_mean": sync.get("mapping_ms_mean"),
                    "mapping_keyframes_timed": sync.get("mapping_keyframes_timed"),
                    "track_cpu_ms_median": sync.get("track_cpu_ms_median"),
                    "track_cpu_ms_p95": sync.get("track_cpu_ms_p95"),
                    "keyframe_cpu_ms_median": sync.get("keyframe_cpu_ms_median"),
                    "keyframes": sync["keyframes"], "wall_s": sync["wall_s"], "cpu_s": sync["cpu_s"]},
            })
        self.results["accuracy"] = rows

    def loop(self):
        """Loop closing on, on each rendered scenario: loops closed, time, ATE."""
        a = self.a
        cfg = ["--config", os.path.join(ROOT, "bench", "loop_closing.yaml")]
        rows = []
        for name, scenario, _, _ in SCENARIOS:
            if a.scenarios and name not in a.scenarios:
                continue
            ds = self.render(name, scenario, 300 if a.quick else None)
            if not ds:
                continue
            work = os.path.join(a.work, "loop", name)
            runs = []
            for k in range(1 if a.quick else LOOP_RUNS):
                s = self.slam_run(f"loop{k}", ds, work, "async", cfg, paced=True)
                if not s:
                    continue
                e = self.ate(["--gt", os.path.join(ds, "groundtruth.txt")], s["trajectory"], "se3",
                             os.path.join(work, f"loop{k}_ate.json"))
                if not e:
                    continue
                runs.append({"stats": s, "ate": e})
                self.say(f"{name} loop run {k}: ATE {e['rmse_m']:.3f} m (se3), "
                         f"{s.get('loop_closures', 0)} loops closed, loop ms median "
                         f"{s.get('loop_ms_median')}, tracked {s['frames_tracked']}/{s['frames']}, "
                         f"{s.get('resets', 0)} resets")
            if not runs:
                continue
            st = [r["stats"] for r in runs]
            closed_ms = [x["loop_ms_median"] for x in st if x.get("loop_ms_median") is not None]
            max_ms = [x["loop_ms_max"] for x in st if x.get("loop_ms_max") is not None]
            rows.append({
                "name": name, "runs": len(runs), "pace": a.pace,
                "rmse_median_m": statistics.median(r["ate"]["rmse_m"] for r in runs),
                "rmse_all_m": [r["ate"]["rmse_m"] for r in runs],
                "closures_all": [x.get("loop_closures", 0) for x in st],
                "detected_median": statistics.median(x.get("loop_detected", 0) for x in st),
                "rejected_by_reason": [x.get("loop_rejected_by_reason", {}) for x in st],
                "resets_all": [x.get("resets", 0) for x in st],
                "tracked_percent_median": statistics.median(
                    100.0 * x["frames_tracked"] / max(1, x["frames"]) for x in st),
                "loop_ms_median": statistics.median(closed_ms) if closed_ms else None,
                "loop_ms_max": max(max_ms) if max_ms else None,
                "loop_keyframe_ms_mean": statistics.median(
                    x.get("loop_keyframe_ms_mean", float("nan")) for x in st)})
        self.results["loop"] = rows

    def latency(self):
        a = self.a
        ds = self.long_dataset()
        if not ds:
            return
        seconds = 15 if a.quick else 60
        out = os.path.join(a.work, "latency")
        shutil.rmtree(out, ignore_errors=True)
        self.say(f"latency: evp-camera -> evp-slam -> POSE for {seconds} s at 30 fps")
        code, wall = self.run(["bash", os.path.join(ROOT, "bench", "slam_latency.sh"), a.build, ds,
                               str(seconds), out], os.path.join(a.work, "latency.log"))
        with open(os.path.join(a.work, "latency.log")) as f:
            text = f.read()
        print(text.strip())
        summary_file = os.path.join(out, "summary.json")
        if code != 0 or not os.path.exists(summary_file):
            self.fail(f"latency: bench/slam_latency.sh exit {code} (see {a.work}/latency.log)")
            return
        with open(summary_file) as f:
            summary = json.load(f)
        if "skipped" in summary:
            self.notes.append("latency skipped: " + summary["skipped"])
            self.results["latency"] = summary
            return
        with open(os.path.join(out, "latency.json")) as f:
            summary["listener"] = json.load(f)
        if summary["listener"]["poses_tracked"] == 0:
            self.fail("latency: evp-slam tracked no image of the whole stream")
        self.results["latency"] = summary

    def long_dataset(self):
        if not hasattr(self, "_long"):
            self._long = self.render("long_flight", LONG_FLIGHT, 1800 if self.a.quick else None)
        return self._long

    def scaling(self):
        a = self.a
        ds = self.long_dataset()
        if not ds:
            return
        work = os.path.join(a.work, "scaling")
        self.say("scaling: the long flight, async, with a per-frame timeline")
        s = self.slam_run("length", ds, work, "async", timeline=True)
        out = {"dataset": LONG_FLIGHT}
        if s:
            e = self.ate(["--gt", os.path.join(ds, "groundtruth.txt")], s["trajectory"], "se3",
                         os.path.join(work, "length_ate.json"),
                         plot=os.path.join(a.figures, "long_flight_ate.png"),
                         title="long_flight: evp-slam-run async")
            rows = []
            with open(os.path.join(work, "length_timeline.csv")) as f:
                rows = list(csv.DictReader(f))
            windows = length_windows(rows, a.quick)
            out.update({"stats": s, "ate": e, "windows": windows, "losses": tracking_losses(rows)})
            self.plot_timeline(rows, os.path.join(a.figures, "scaling_length.png"))
        feats = []
        max_frames = 450 if a.quick else 1800
        for n in (500, 1000, 2000):
            cfg = os.path.join(work, f"features{n}.yaml")
            os.makedirs(work, exist_ok=True)
            with open(cfg, "w") as f:
                f.write(f"orb: {{num_features: {n}}}\n")
            fs = self.slam_run(f"features{n}", ds, work, "async",
                               ["--config", cfg, "--camera", os.path.join(ds, "camera.yaml"),
                                "--max-frames", str(max_frames)])
            if fs:
                fe = self.ate(["--gt", os.path.join(ds, "groundtruth.txt")], fs["trajectory"], "se3",
                              os.path.join(work, f"features{n}_ate.json"))
                feats.append({"features": n, "stats": fs, "ate_m": fe["rmse_m"] if fe else None})
            else:
                feats.append({"features": n, "failed": True})
                self.say(f"features {n}: track ms median {fs['track_ms_median']:.1f} p95 "
                         f"{fs['track_ms_p95']:.1f}, RSS {fs['peak_rss_mb']:.0f} MiB")
        out["features"] = feats
        out["features_frames"] = max_frames
        self.results["scaling"] = out

    def plot_timeline(self, rows, path):
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            self.notes.append("scaling figure not drawn: python3-matplotlib not installed")
            return
        if not rows:
            return
        t0 = float(rows[0]["t_s"])
        t = [(float(r["t_s"]) - t0) / 60 for r in rows]
        ms = [float(r["track_ms"]) for r in rows]
        win = 301
        med = []
        for i in range(len(ms)):
            seg = sorted(ms[max(0, i - win // 2): i + win // 2 + 1])
            med.append(seg[len(seg) // 2])
        fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
        ax[0].plot(t, ms, ",", color="0.6", label="per frame")
        ax[0].plot(t, med, color="C0", label="running median (10 s)")
        ax[0].set_ylabel("tracking ms / frame")
        ax[0].set_ylim(0, max(5, sorted(ms)[int(0.995 * (len(ms) - 1))] * 1.2))
        ax[0].legend(loc="upper left")
        ax[1].plot(t, [float(r["rss_mb"]) for r in rows], color="C1")
        ax[1].set_ylabel("resident memory MiB")
        ax[2].plot(t, [int(r["keyframes"]) for r in rows], color="C2", label="keyframes")
        ax2 = ax[2].twinx()
        ax2.plot(t, [int(r["map_points"]) for r in rows], color="C3", label="map points")
        ax[2].set_ylabel("keyframes", color="C2")
        ax2.set_ylabel("map points", color="C3")
        ax[2].set_xlabel("flight time, minutes")
        fig.suptitle("evp-slam-run, async mapping, 640x380, 1000 features: long_flight")
        fig.tight_layout()
        fig.savefig(path, dpi=90)
        plt.close(fig)

    def camera(self):
        a = self.a
        self.say("camera: bench/camera_bench.sh")
        log = os.path.join(a.work, "camera_bench.log")
        code, wall = self.run(["bash", os.path.join(ROOT, "bench", "camera_bench.sh"), a.build,
                               "1" if a.quick else "3"], log)
        with open(log) as f:
            lines = [l.rstrip() for l in f.readlines()[1:]]
        print("\n".join(lines))
        if code != 0:
            self.fail(f"camera: bench/camera_bench.sh exit {code} (see {log})")
        self.results["camera"] = {"exit": code, "lines": lines}

    # --- report --------------------------------------------------------------------------
    def write(self):
        a, r = self.a, self.results
        m = r["machine"]
        loads = [l for _, l in self.loads]
        f = []
        w = f.append
        w("# Benchmarks\n")
        w(f"Generated by `bench/run-all{' --quick' if a.quick else ''}` "
          f"({r['finished']}, {r['suite_wall_s'] / 60:.0f} min wall, {r['suite_cpu_s'] / 60:.0f} min "
          f"CPU of all the programs it ran), commit `{r['commit']}`.\n")
        w(f"**Machine**: {m['cores']} cores, {m['model']}, {m['memory_gib']} GiB, {m['kernel']}. "
          f"The machine is shared with other work: 1-minute load average during the run "
          f"min {min(loads) if loads else 0:.1f} / median {statistics.median(loads) if loads else 0:.1f} "
          f"/ max {max(loads) if loads else 0:.1f} (sampled every 5 s); CPU time is given beside "
          f"wall time so the figures can be judged.\n")
        refs = r.get("host_reference", {})
        if refs:
            w("**Host speed** (`evp_host_reference_bench`, run before each section: ORB extraction "
              "of a generated 640x380 image, 1000 features, one thread, CPU ms per image, median "
              "of 200): " + "; ".join(f"{k} {v['cpu_ms_median']:.2f}" for k, v in refs.items()) +
              ". Every tracking time scales with it: compare it before comparing figures taken on "
              "different days.\n")
        if a.quick:
            w("> **Quick run** (`--quick`): 1 run per dataset, short sequences; not the published "
              "figures.\n")
        for n in self.notes:
            w(f"> Note: {n}\n")
        measured = r.get("measured", {})
        if r.get("kept"):
            w("> The sections were measured at different times (`--only` reruns some and keeps "
              "the others): " + "; ".join(f"{k}: {v}" for k, v in measured.items()) + ".\n")
        acc = r.get("accuracy", [])
        if acc:
            w("## Accuracy\n")
            paced = acc[0].get("pace", "unpaced") == "camera"
            w(f"ATE RMSE after alignment (evp-eval ate), median of {len(acc[0].get('rmse_all_m', [])) or a.runs} runs of "
              f"`evp-slam-run --threading async{' --realtime' if paced else ''}` (local mapping in "
              "its own thread, as in evp-slam; "
              + ("images handed over at the camera rate, as a live camera does; " if paced else
                 "images as fast as the tracker takes them, so the mapper gets less time per "
                 "frame than live; ") +
              "runs differ through thread timing) with the min - max over the runs. Rendered "
              "flights (evp-render-flight, 640x380 at 30 fps, 1000 features, altitude and "
              "attitude telemetry) are metric and aligned rigidly (SE(3), no scale); KITTI-07 "
              "(real images, no telemetry, up to scale) with Sim(3). \"sync\" is one "
              "deterministic run with local mapping inline.\n")
            w("| dataset | seed's test | align | ATE RMSE [m] | min - max [m] | % of path | path [m] | "
              "frames | tracked | tracked after init | init frame | resets (max) | seed system [m] | "
              "sync run ATE [m] |")
            w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
            for x in acc:
                seed = f"{x['seed_m']:.3f}" if x["seed_m"] is not None else "-"
                sync = x["sync"]["rmse_m"] if x["sync"] and x["sync"]["rmse_m"] is not None else None
                w(f"| {x['name']} | {x['what']} | {x['align']} | **{x['rmse_median_m']:.3f}** | "
                  f"{x['rmse_min_m']:.3f} - {x['rmse_max_m']:.3f} | "
                  f"{x['percent_of_path']:.2f} | {x['path_m']:.1f} | {x['frames']} | "
                  f"{x['tracked_percent_median']:.1f} % | {x['tracked_after_init_percent_median']:.1f} % | "
                  f"{x['init_frame_median']:.0f} | "
                  f"{x['resets_max']} | {seed} | {'-' if sync is None else f'{sync:.3f}'} |")
            w("\n\"tracked\" counts every frame of the sequence; the rendered flights start "
              "with a 2 s hover (no parallax: the map initialises once the drone moves), so "
              "\"tracked after init\" (frames tracked / frames from the initialisation on) is "
              "the tracking rate.\n")
            w("The seed system's figures are its RMS position errors from the real field tests "
              "(indoor circle, low-texture field, textured square); ours are from rendered flights "
              "over real ground imagery of the same layout, so they compare the method, not the "
              "same images.\n")
            for x in acc:
                w(f"- {x['name']}: every run's ATE: "
                  + ", ".join(f"{v:.3f}" for v in x["rmse_all_m"]) + " m; Umeyama scale "
                  f"(median) {x['scale_median']:.3f}.")
            w("")
            for x in acc:
                w(f"### {x['name']}\n\n![{x['name']}]({x['figure']})\n")
        w("## Speed\n")
        if acc:
            w("### Tracking and local mapping (evp-slam-run)\n")
            w("Tracking = ORB extraction + pose (motion model / reference keyframe / "
              "relocalisation + local-map search + motion-only BA) per frame, milliseconds; async "
              "runs (local mapping running at the same time on the other core"
              + (", images at the camera rate" if acc[0].get("pace", "unpaced") == "camera" else
                 ", images unpaced") + "), medians over the "
              "runs of each run's median and p95. Local mapping per keyframe (triangulation, "
              "fusion, culling, local BA, scale-drift correction) is timed in the sync run, where "
              "it runs inline. Times are wall-clock inside the process (what a 30 fps stream sees; "
              "they grow when other work shares the cores); the CPU columns are the process CPU "
              "time (all threads) of each TrackImage call in the sync run: frames that made no "
              "keyframe (tracking alone) and keyframe frames (tracking + inline local mapping), "
              "which depend much less on the load; the tracking-thread CPU column is the CPU time of the thread calling TrackImage (extraction + tracking, TrackTimings::track_cpu_ms) in the async runs. Wall and CPU seconds are per run (median); the "
              "real-time budget at 30 fps is 33 ms per frame.\n")
            w("| dataset | features | frames | track ms median (async) | track ms p95 (async) | "
              "tracking-thread CPU ms median / p95 (async) | "
              "track CPU ms median / p95 (sync) | local mapping ms / keyframe median (p95, "
              "keyframes; sync) | local mapping ms / keyframe mean, wall / CPU (async) | keyframe frame CPU ms "
              "median (sync) | run wall s | run CPU s | frames/s wall | peak RSS MiB |")
            w("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
            for x in acc:
                feats = 2000 if x["name"] == "kitti07" else 1000
                s = x["sync"]
                mp = "-" if not s or s["mapping_ms_median"] is None else \
                    f"{s['mapping_ms_median']:.1f} ({s['mapping_ms_p95']:.1f}, {s['mapping_keyframes_timed']})"
                cpu = "-" if not s or s.get("track_cpu_ms_median") is None else \
                    f"{s['track_cpu_ms_median']:.1f} / {s['track_cpu_ms_p95']:.1f}"
                amp = "-" if x.get("async_mapping_ms_mean") is None or \
                    x["async_mapping_ms_mean"] != x["async_mapping_ms_mean"] else \
                    f"{x['async_mapping_ms_mean']:.1f}" + (
                        f" / {x['async_mapping_steps_ms']['cpu']:.1f}"
                        if "cpu" in (x.get("async_mapping_steps_ms") or {}) else "")
                kcpu = "-" if not s or s.get("keyframe_cpu_ms_median") is None else \
                    f"{s['keyframe_cpu_ms_median']:.1f}"
                w(f"| {x['name']} | {feats} | {x['frames']} | **{x['track_ms_median']:.1f}** | "
                  f"{x['track_ms_p95']:.1f} | {x['track_thread_cpu_ms_median']:.1f} / "
                  f"{x['track_thread_cpu_ms_p95']:.1f} | {cpu} | {mp} | {amp} | {kcpu} | {x['wall_s']:.1f} | {x['cpu_s']:.1f} | "
                  f"{x['frames'] / max(1e-9, x['wall_s']):.0f} | {x['peak_rss_mb']:.0f} |")
            steps = [(x["name"], x["async_mapping_steps_ms"]) for x in acc
                     if len(x.get("async_mapping_steps_ms") or {}) > 1]
            if steps:
                w("\nLocal mapping per keyframe by step (async runs, mean ms, library counters): " +
                  "; ".join(n + ": " + ", ".join(f"{k} {v:.1f}" for k, v in sorted(st.items()))
                            for n, st in steps) + ".")
            w("\nGoals (issue 3): median tracking at most 12 ms at 640x380 with 1000 features with "
              "local mapping running; at most 20 ms on the KITTI frames (ORB-SLAM2: about 21 ms).\n")
        loops = r.get("loop", [])
        if loops:
            def fmt(v):
                return "-" if v is None or v != v else f"{v:.1f}"
            off = {x["name"]: x["rmse_median_m"] for x in acc}
            w("### Loop closing (evp-slam-run, async, `bench/loop_closing.yaml`)\n")
            w(f"Loop closing is off by default (`loop.enabled`); these are {loops[0]['runs']} async "
              + ("(camera-rate) " if loops[0].get("pace", "unpaced") == "camera" else "(unpaced) ") +
              "runs of each rendered flight with it on. It runs in its own thread after local "
              "mapping of each keyframe: detection (bag of words, group consistency) for every "
              "keyframe, and for a detected loop the SE(3) transform, fusion and essential-graph "
              "optimisation with the map locked. ATE RMSE (SE(3), median of the runs) beside the "
              "accuracy runs' with loop closing off; loops closed in each run; wall time of one "
              "closed loop (median over the runs of each run's median, and the largest); the mean "
              "loop-closing step per keyframe, detection included.\n")
            w("| dataset | ATE on, m (runs) | ATE off, m | loops closed per run | resets per run | "
              "tracked | loop ms median | loop ms max | loop step ms / keyframe |")
            w("|---|---|---|---|---|---|---|---|---|")
            for x in loops:
                o = off.get(x["name"])
                w(f"| {x['name']} | **{x['rmse_median_m']:.3f}** ("
                  f"{', '.join(f'{v:.3f}' for v in x['rmse_all_m'])}) | "
                  f"{'-' if o is None else f'{o:.3f}'} | "
                  f"{', '.join(str(c) for c in x['closures_all'])} | "
                  f"{', '.join(str(c) for c in x['resets_all'])} | "
                  f"{x['tracked_percent_median']:.1f} % | {fmt(x['loop_ms_median'])} | "
                  f"{fmt(x['loop_ms_max'])} | {fmt(x['loop_keyframe_ms_mean'])} |")
            w("")
        lat = r.get("latency")
        if lat and "listener" in lat:
            L = lat["listener"]
            w("### End to end over LCM: evp-camera -> IMAGE -> evp-slam -> POSE\n")
            w(f"`bench/slam_latency.sh`: evp-camera publishes {lat['frames']} images of the long "
              f"flight (JPEG q90, 640x380 gray) at 30 fps with wall-clock stamps; evp-slam "
              "(`config/sim/slam.yaml`: async mapping, 1000 features, input queue of 2, no "
              "telemetry) tracks them; a listener pairs every POSE with its IMAGE. All inside a "
              "private network namespace (udpm on loopback). Latency = POSE received - IMAGE "
              "received by the listener.\n")
            w("| IMAGE->POSE median ms | p90 | p99 | max | capture->POSE median ms | p99 | images | "
              "poses | tracked | dropped at 30 fps | evp-slam stop after SIGINT |")
            w("|---|---|---|---|---|---|---|---|---|---|---|")
            w(f"| **{L['latency_ms_median']:.1f}** | {L['latency_ms_p90']:.1f} | "
              f"**{L['latency_ms_p99']:.1f}** | {L['latency_ms_max']:.1f} | "
              f"{L['capture_latency_ms_median']:.1f} | {L['capture_latency_ms_p99']:.1f} | "
              f"{L['images']} | {L['poses']} | {L['poses_tracked']} | "
              f"**{L['dropped']}** ({100.0 * L['dropped'] / max(1, L['images']):.2f} %; evp-slam "
              f"counted {L['slam_reported_dropped']}) | {lat['slam_stop_s']:.2f} s |\n")
            w("| process | wall s | CPU s (user + sys) | CPU % of one core | peak RSS MiB |")
            w("|---|---|---|---|---|")
            for p in ("camera", "slam"):
                P = lat[p]
                cpu = P["user_s"] + P["sys_s"]
                w(f"| evp-{p} | {P['wall_s']:.1f} | {cpu:.1f} ({P['user_s']:.1f} + {P['sys_s']:.1f}) | "
                  f"{100 * cpu / max(1e-9, P['wall_s']):.0f} % | {P['peak_rss_kb'] / 1024:.0f} |")
            w(f"\nLoad average at the end of this part: {lat['load']}.\n")
        elif lat:
            w(f"End-to-end latency: skipped ({lat.get('skipped')}).\n")
        sc = r.get("scaling")
        if sc and sc.get("windows"):
            s = sc["stats"]
            w("## Scaling\n")
            w(f"### Flight length\n\nOne run of `evp-slam-run --threading async --timeline` over "
              f"`{LONG_FLIGHT}` ({s['frames']} frames, {s['frames_tracked']} tracked, "
              f"{s['resets']} resets; {s['wall_s']:.0f} s wall, {s['cpu_s']:.0f} s CPU). "
              f"After a reset the system starts a new map, and the trajectory file holds the last "
              f"map only: its ATE (SE(3)) is "
              f"{sc['ate']['rmse_m'] if sc.get('ate') else float('nan'):.3f} m over "
              f"{sc['ate']['gt_length_m'] if sc.get('ate') else 0:.0f} m "
              f"({sc['ate']['pairs'] if sc.get('ate') else 0} poses), not the whole flight's. "
              f"Tracking time over the minute ending at each mark (wall; process CPU per frame "
              f"includes the mapping thread) and memory, keyframes and map points at the mark:\n")
            w("| flight time | track ms median | track ms p95 | process CPU ms / frame (mean) | "
              "tracked in window | resident MiB | keyframes | map points |")
            w("|---|---|---|---|---|---|---|---|")
            for x in sc["windows"]:
                med = "-" if x["track_ms_median"] is None else f"{x['track_ms_median']:.1f}"
                p95 = "-" if x["track_ms_p95"] is None else f"{x['track_ms_p95']:.1f}"
                cpu = "-" if x.get("process_cpu_ms_mean") is None else f"{x['process_cpu_ms_mean']:.1f}"
                w(f"| {x['minute']} min | {med} | {p95} | {cpu} | {x['tracked']}/{x['frames']} | "
                  f"{x['rss_mb']:.0f} | {x['keyframes']} | {x['map_points']} |")
            wins = sc["windows"]
            growth = ""
            if len(wins) >= 2 and wins[1]["keyframes"] > wins[0]["keyframes"]:
                per_kf = (wins[1]["rss_mb"] - wins[0]["rss_mb"]) / \
                    (wins[1]["keyframes"] - wins[0]["keyframes"])
                growth = (f" Between the {wins[0]['minute']} and {wins[1]['minute']} min marks "
                          f"resident memory grew by {per_kf:.2f} MiB per keyframe added (the map "
                          "grows with the ground flown over: no keyframe budget).")
            w(f"\nPeak RSS of the whole run: {s['peak_rss_mb']:.0f} MiB.{growth} Keyframes and map "
              "points fall at each reset (a new map); the allocator keeps the freed memory for "
              "the new map, so resident memory stays near its high-water mark after a reset.\n")
            losses = sc.get("losses") or []
            if losses:
                items = []
                for x in losses:
                    kp = "" if x.get("keypoints_before_median") is None else \
                        (f"; median keypoints extracted over the second before: "
                         f"{x['keypoints_before_median']:.0f} (run median "
                         f"{x['keypoints_run_median']:.0f})")
                    items.append(f"at {x['t_s']:.1f} s (frame {x['frame']}): {x['frames_lost']} "
                                 f"frames lost, then {x['ended']}{kp}")
                w("Tracking lost " + "; ".join(items) + ".\n")
            if os.path.exists(os.path.join(a.figures, "scaling_length.png")):
                w(f"![scaling]({os.path.relpath(os.path.join(a.figures, 'scaling_length.png'), os.path.dirname(a.out))})\n")
            w(f"![long flight]({os.path.relpath(os.path.join(a.figures, 'long_flight_ate.png'), os.path.dirname(a.out))})\n")
        if sc and sc.get("features"):
            w(f"### Number of features\n\nThe first {sc['features_frames']} frames of the long "
              "flight, async, `orb.num_features` set by a config file:\n")
            w("| features | track ms median | track ms p95 | tracking-thread CPU ms median | tracked | "
              "keyframes | map points | ATE SE(3) m | wall s | CPU s | peak RSS MiB |")
            w("|---|---|---|---|---|---|---|---|---|---|---|")
            done = {x["features"] for x in sc["features"]}
            for n in (500, 1000, 2000):
                if n not in done:
                    sc["features"].append({"features": n, "failed": True})
            for x in sorted(sc["features"], key=lambda x: x["features"]):
                if x.get("failed"):
                    w(f"| {x['features']} | no frame tracked: the map never initialised "
                      f"(see Failed runs) | | | | | | | | | |")
                    continue
                s = x["stats"]
                ate = "-" if x["ate_m"] is None else f"{x['ate_m']:.3f}"
                w(f"| {x['features']} | {s['track_ms_median']:.1f} | {s['track_ms_p95']:.1f} | "
                  f"{s.get('track_thread_cpu_ms_median', float('nan')):.1f} | "
                  f"{s['frames_tracked']}/{s['frames']} | {s['keyframes']} | {s['map_points']} | "
                  f"{ate} | {s['wall_s']:.1f} | {s['cpu_s']:.1f} | {s['peak_rss_mb']:.0f} |")
            w("")
        cam = r.get("camera")
        if cam:
            w("## Camera (bench/camera_bench.sh)\n")
            w("evp-camera publishing a folder of 640x380 JPEGs as fast as possible on one core, and "
              "the LCM loopback latency of an image message (evp_lcm_latency_bench), in a private "
              "network namespace:\n")
            w("```")
            w("\n".join(cam["lines"]))
            w("```\n")
        if self.failures:
            w("## Failed runs\n")
            for x in self.failures:
                w(f"- {x}")
            w("")
        w("## Reproduce\n")
        w("```sh\ncmake -S . -B build -DCMAKE_BUILD_TYPE=Release\ncmake --build build -j2 --target "
          "evp-slam-run evp-render-flight evp-eval evp-camera evp-slam evp_slam_latency_bench "
          "evp_lcm_latency_bench\nbench/run-all            # as root for the LCM parts; "
          "--quick for a short check\n```\n")
        w("Every run's inputs and outputs (rendered datasets, trajectories, stats JSON, logs) stay "
          f"in the work folder (`{a.work}`); all the figures above are in "
          f"`{os.path.relpath(os.path.join(a.figures, 'results.json'), ROOT)}`.\n")
        with open(a.out, "w") as fh:
            fh.write("\n".join(f))

    def main(self):
        a = self.a
        if a.report_only:
            # Rewrites docs/BENCHMARKS.md from results.json (after editing this script's text).
            with open(os.path.join(a.figures, "results.json")) as f:
                self.results = json.load(f)
            self.loads = [tuple(x) for x in self.results.get("load_samples", [])]
            self.failures = self.results.get("failures", [])
            self.notes = self.results.get("notes", [])
            a.quick = self.results.get("quick", a.quick)
            a.runs = self.results.get("runs", a.runs)
            timeline = os.path.join(a.work, "scaling", "length_timeline.csv")
            if self.results.get("scaling", {}).get("windows") and os.path.exists(timeline):
                with open(timeline) as f:
                    self.results["scaling"]["windows"] = length_windows(list(csv.DictReader(f)), a.quick)
            self.write()
            print(f"run-all: rewrote {a.out} from {a.figures}/results.json")
            return 1 if self.failures else 0
        for exe in ("evp-render-flight", "evp-slam-run", "evp-eval"):
            if not os.path.exists(self.exe(exe)):
                sys.exit(f"run-all: {self.exe(exe)} missing (build first, see --help)")
        os.makedirs(a.work, exist_ok=True)
        os.makedirs(a.figures, exist_ok=True)
        self.results["machine"] = self.machine()
        sampler = threading.Thread(target=self.sample_load, daemon=True)
        sampler.start()
        with open("/proc/loadavg") as f:
            self.loads.append((0.0, float(f.read().split()[0])))
        self.say(f"run-all: {self.results['machine']}, work {a.work}, {a.runs} runs"
                 f"{', quick' if a.quick else ''}")
        sections = a.only or SECTIONS
        previous = os.path.join(a.figures, "results.json")
        if a.only and os.path.exists(previous):
            # Keep the other sections of the previous run (marked with when they were measured).
            with open(previous) as f:
                old = json.load(f)
            if old.get("quick") == a.quick:
                for name in SECTIONS:
                    if name not in sections and name in old:
                        self.results[name] = old[name]
                        self.results.setdefault("kept", []).append(name)
                        self.results.setdefault("measured", {})[name] = \
                            old.get("measured", {}).get(name, old.get("finished", "?"))
                        if name in old.get("host_reference", {}):
                            self.results.setdefault("host_reference", {})[name] = \
                                old["host_reference"][name]
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True).stdout.strip() or "?"
        for name in sections:
            ref = self.host_reference()
            if ref:
                self.results.setdefault("host_reference", {})[name] = ref
                self.say(f"host reference before {name}: ORB extraction {ref['cpu_ms_median']:.2f} "
                         f"ms CPU (median of {ref['runs']})")
            getattr(self, name)()
            self.results.setdefault("measured", {})[name] = \
                f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, commit {commit}"
        self._stop.set()
        c = os.times()
        self.results["suite_cpu_s"] = c.children_user + c.children_system
        self.results["suite_wall_s"] = time.time() - self.t0
        self.results["finished"] = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        self.results["load_samples"] = self.loads
        self.results["failures"] = self.failures
        self.results["notes"] = self.notes
        self.results["commit"] = commit
        with open(os.path.join(a.figures, "results.json"), "w") as f:
            json.dump(self.results, f, indent=1, default=str)
        self.write()
        self.say(f"run-all: wrote {a.out} and {a.figures}/ in {self.results['suite_wall_s'] / 60:.1f} "
                 f"min ({self.results['suite_cpu_s'] / 60:.1f} min CPU)")
        for x in self.failures:
            print("run-all: FAILED " + x, file=sys.stderr)
        return 1 if self.failures else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="1 run, short sequences")
    ap.add_argument("--pace", choices=("camera", "unpaced"), default="camera",
                    help="async runs of the accuracy and loop sections: images at the camera "
                         "rate (evp-slam-run --realtime, as live; default) or as fast as possible")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--runs", type=int, default=None, help="runs per dataset (5; --quick 1)")
    ap.add_argument("--work", default=None, help="work folder (/tmp/evp-bench[-quick])")
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "BENCHMARKS.md"))
    ap.add_argument("--figures", default=os.path.join(ROOT, "docs", "images", "bench"))
    ap.add_argument("--only", nargs="*", choices=SECTIONS,
                    help="run only these sections, keep the others from the last results.json")
    ap.add_argument("--scenarios", nargs="*", default=None,
                    help="accuracy: only these datasets (indoor_circle football_field paved_square "
                         "crop_rows_lawnmower kitti07)")
    ap.add_argument("--loop-closing", action="store_true",
                    help="rendered scenarios with loop closing on (bench/loop_closing.yaml; it is "
                         "off by default)")
    ap.add_argument("--reuse-runs", action="store_true",
                    help="run no SLAM: assemble from the runs already in the work folder")
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite the Markdown from results.json without running anything")
    a = ap.parse_args()
    a.build = os.path.abspath(a.build)
    if a.runs is None:
        a.runs = 1 if a.quick else 5
    if a.work is None:
        a.work = "/tmp/evp-bench-quick" if a.quick else "/tmp/evp-bench"
    a.out = os.path.abspath(a.out)
    a.figures = os.path.abspath(a.figures)
    return Suite(a).main()


if __name__ == "__main__":
    sys.exit(main())
