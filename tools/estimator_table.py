#!/usr/bin/env python3
"""The estimator's accuracy and the closed loop on it, per filter and speed.

Runs `walk --state estimated` (lockstep, data-sheet sensors unless told
otherwise) for every filter x speed x seed and prints a markdown table: falls,
mean speed error, and the estimator's velocity RMSE, height RMSE, roll/pitch
RMS, horizontal drift (% of the path) and yaw drift, each the mean (and the
worst) over the seeds.

  tools/estimator_table.py BUILD_DIR [--filters complementary,invariant_ekf]
      [--speeds 0.5,1.5,2.5] [--seeds 5] [--duration 20] [--robot INI]
      [--jobs 2] [--walk-args "..."]
"""
import argparse
import concurrent.futures
import os
import re
import subprocess
import sys

FIELDS = {
    "velocity RMSE": r"velocity RMSE ([0-9.]+) m/s",
    "height RMSE": r"height RMSE ([0-9.]+) mm",
    "roll": r"roll/pitch RMS ([0-9.]+)/",
    "pitch": r"roll/pitch RMS [0-9.]+/([0-9.]+) deg",
    "drift %": r"\(([0-9.]+) % of the path\)",
    "yaw drift": r"yaw drift ([0-9.]+) deg",
    "speed error": r"speed error ([0-9.]+) m/s",
}


def run(walk, robot, filt, speed, seed, duration, extra):
    cmd = [walk, "--robot", robot, "--gait", "mcts", "--state", "estimated", "--estimator", filt,
           "--vx", str(speed), "--duration", str(duration), "--seed", str(seed), "--sensor-seed", str(seed), "-q"]
    cmd += extra
    out = subprocess.run(cmd, capture_output=True, text=True).stdout
    row = {"fell": bool(re.search(r"^fell", out, re.M))}
    for k, pat in FIELDS.items():
        m = re.search(pat, out)
        row[k] = float(m.group(1)) if m else float("nan")
    return filt, speed, seed, row


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("build")
    p.add_argument("--filters", default="complementary,invariant_ekf")
    p.add_argument("--speeds", default="0.5,1.5,2.5")
    p.add_argument("--seeds", type=int, default=5)
    p.add_argument("--duration", type=float, default=20)
    p.add_argument("--robot", default=os.path.join(os.path.dirname(__file__), "..", "examples", "config", "quadruped.ini"))
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--walk-args", default="", help="more walk options, one string")
    a = p.parse_args()
    walk = os.path.join(a.build, "examples", "walk")
    if not os.access(walk, os.X_OK):
        sys.exit(f"estimator_table: no walk at {walk}: build the release preset first")
    filters = a.filters.split(",")
    speeds = [float(s) for s in a.speeds.split(",")]
    jobs = [(f, v, s) for f in filters for v in speeds for s in range(1, a.seeds + 1)]
    results = {}
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as ex:
        futs = [ex.submit(run, walk, a.robot, f, v, s, a.duration, a.walk_args.split()) for f, v, s in jobs]
        for i, fu in enumerate(concurrent.futures.as_completed(futs), 1):
            f, v, s, row = fu.result()
            results[(f, v, s)] = row
            print(f"[{i}/{len(jobs)}] {f} {v} m/s seed {s}: {'fell' if row['fell'] else 'walked'}", file=sys.stderr)
    print(f"robot {os.path.basename(a.robot)}, MCTS, lockstep, fed its estimate, {a.duration:g} s, seeds 1-{a.seeds}"
          + (f", walk {a.walk_args}" if a.walk_args else ""))
    print()
    print("| filter | vx (m/s) | falls | speed error (m/s) | velocity RMSE (m/s) | height RMSE (mm) "
          "| roll / pitch RMS (deg) | drift (% of path) | yaw drift (deg) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for f in filters:
        for v in speeds:
            rows = [results[(f, v, s)] for s in range(1, a.seeds + 1)]

            def stat(k, digits):
                xs = [r[k] for r in rows if r[k] == r[k]]
                if not xs:
                    return "-"
                return f"{sum(xs) / len(xs):.{digits}f} ({max(xs):.{digits}f})"

            print(f"| {f} | {v:g} | {sum(r['fell'] for r in rows)}/{len(rows)} | {stat('speed error', 3)} "
                  f"| {stat('velocity RMSE', 3)} | {stat('height RMSE', 1)} | {stat('roll', 2)} / {stat('pitch', 2)} "
                  f"| {stat('drift %', 1)} | {stat('yaw drift', 2)} |")
    print()
    print("each cell: the mean over the seeds (the worst)")


if __name__ == "__main__":
    main()
