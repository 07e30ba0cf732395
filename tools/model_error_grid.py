#!/usr/bin/env python3
"""The model-error grid of issue 23: walk with the simulated robot differing
from the config the controller is given, and a table of falls and tracking.

    tools/model_error_grid.py [--walk build/release/apps/walk] [--duration 6]
        [--speeds 0.5,1.0,1.5,2.0] [--seeds 5] [--gaits mcts,trot] [--cases ...] [--csv runs.csv]
        [--state truth|estimated] [--measure-from ramp|walk|S] [--walk-args "..."]

Each case (--cases, default all: none, mass0.8 and mass1.2 (--sim-mass-scale),
inertia0.7 and inertia1.3 (--sim-inertia-scale), com (--sim-com-offset
0.03:0.02:0)) runs at each speed, each gait, each seed (walk --seed
1..N; a fixed gait does not use the seed, so its N runs are one run N
times), one walk at a time (lockstep: deterministic, whatever the machine's
load). A run's figures are walk's: falls (exit 1), the speed error |v_mean
- v_cmd| and the mean forward speed over the settled part (--measure-from;
a run that fell stops there), the lateral speed they imply (the command has
none), the mean yaw rate, the velocity's RMS error tick by tick (walk's "velocity
RMS error": the bias and the gait's swing around it), MPC and plan failures. The table: per gait and case, per speed, falls
of the runs, and the mean speed error and forward speed of the runs that
did not fall (and the largest speed error), all taken from --measure-from
(default: 1 s after the ramp to the speed ends); a second table, the RMS
errors. --csv keeps every run's row.
"""
import argparse
import csv
import math
import os
import re
import subprocess
import sys

CASES = {
    "none": [],
    "mass0.8": ["--sim-mass-scale", "0.8"],
    "mass1.2": ["--sim-mass-scale", "1.2"],
    "inertia0.7": ["--sim-inertia-scale", "0.7"],
    "inertia1.3": ["--sim-inertia-scale", "1.3"],
    "com": ["--sim-com-offset", "0.03:0.02:0"],
}


def run_walk(walk, gait, vx, seed, duration, extra, robot, measure_from):
    cmd = [walk, "--gait", gait, "--vx", str(vx), "--seed", str(seed), "--duration", str(duration), "-q"] + extra
    if measure_from is not None:
        cmd += [f"--measure-from={measure_from:g}"]
    if robot:
        cmd += ["--robot", robot]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in (0, 1):
        sys.exit(f"model_error_grid: {' '.join(cmd)}: exit {r.returncode}\n{r.stderr}")
    out = r.stdout
    speed_error = float(re.search(r"speed error ([-\d.e+na]+) m/s", out).group(1))
    forward = float(re.search(r"mean forward speed ([-\d.e+na]+) m/s", out).group(1))
    yaw_rate = float(re.search(r"mean yaw rate ([-\d.e+na]+) rad/s", out).group(1))
    rms = float(re.search(r"velocity RMS error ([-\d.e+na]+) m/s", out).group(1))
    failures = re.search(r"MPC failures (\d+)  plan failures (\d+)", out)
    fell = r.returncode == 1
    reason = re.search(r"^fell: (.*)$", out, re.M)
    # The command has no lateral part: speed error^2 = (forward - vx)^2 + lateral^2.
    lateral = math.sqrt(max(0.0, speed_error ** 2 - (forward - vx) ** 2))
    return {"fell": fell, "speed_error": speed_error, "velocity_rms_error": rms, "forward_speed": forward, "lateral_speed": lateral,
            "yaw_rate": yaw_rate, "mpc_failures": int(failures.group(1)), "plan_failures": int(failures.group(2)),
            "fall_reason": reason.group(1) if reason else "", "command": " ".join(cmd)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    src = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap.add_argument("--walk", default=os.path.join(src, "build/release/apps/walk"))
    ap.add_argument("--robot", default="", help="robot config (default: walk's, the quadruped)")
    ap.add_argument("--duration", type=float, default=6.0, help="s per run")
    ap.add_argument("--speeds", default="0.5,1.0,1.5,2.0", help="vx commands, m/s")
    ap.add_argument("--seeds", type=int, default=5, help="seeds 1..N per case, speed and gait")
    ap.add_argument("--gaits", default="mcts,trot")
    ap.add_argument("--cases", default=",".join(CASES), help="of: " + ", ".join(CASES))
    ap.add_argument("--csv", default="", help="every run's row")
    ap.add_argument("--state", default="truth", choices=["truth", "estimated"],
                    help="what the controller is fed (walk --state; estimated: data-sheet sensors, sensor seed = seed)")
    def window_start(text):
        if text in ("ramp", "walk"):
            return text
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not ramp, walk or a number of seconds")

    ap.add_argument("--measure-from", default="ramp", type=window_start,
                    help="s from which a run's figures are taken: a number, 'ramp' (default: 1 s after the command "
                         "shaper's ramp to the speed ends, |vx| / 1.5 m/s^2 + 1 s, so that the ramp, the same for "
                         "every gait, is not counted as tracking) or 'walk' (walk's own, 1 s)")
    ap.add_argument("--walk-args", default="",
                    help="more walk options for every run, one string (e.g. \"--trim-time 2\")")
    a = ap.parse_args()
    speeds = [float(v) for v in a.speeds.split(",")]

    def measure_from(vx):
        if a.measure_from == "walk":
            return None
        if a.measure_from == "ramp":
            return abs(vx) / 1.5 + 1.0  # the command shaper's ramp, ControllerSettings::max_acceleration
        return a.measure_from

    for vx in speeds:
        start = measure_from(vx)
        if start is not None and start >= a.duration:
            sys.exit(f"model_error_grid: --measure-from: the figures at {vx:g} m/s would start at {start:g} s, "
                     f"not before the run's end (--duration {a.duration:g})")
    gaits = a.gaits.split(",")
    cases = a.cases.split(",")
    for c in cases:
        if c not in CASES:
            sys.exit(f"model_error_grid: unknown case '{c}' (known: {', '.join(CASES)})")
    rows = []
    total = len(cases) * len(speeds) * len(gaits) * a.seeds
    for case in cases:
        for gait in gaits:
            for vx in speeds:
                for seed in range(1, a.seeds + 1):
                    state = ["--state", a.state] + (["--sensor-seed", str(seed)] if a.state == "estimated" else [])
                    r = run_walk(a.walk, gait, vx, seed, a.duration, CASES[case] + state + a.walk_args.split(), a.robot,
                                 measure_from(vx))
                    r.update({"case": case, "gait": gait, "vx": vx, "seed": seed})
                    rows.append(r)
                    print(f"[{len(rows)}/{total}] {case} {gait} vx {vx} seed {seed}: "
                          f"{'FELL (' + r['fall_reason'] + ')' if r['fell'] else 'ok'}  speed error "
                          f"{r['speed_error']:.3f}  RMS {r['velocity_rms_error']:.3f}  forward "
                          f"{r['forward_speed']:.3f}", file=sys.stderr, flush=True)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=["case", "gait", "vx", "seed", "fell", "speed_error", "velocity_rms_error",
                                              "forward_speed",
                                              "lateral_speed", "yaw_rate", "mpc_failures", "plan_failures",
                                              "fall_reason", "command"])
            w.writeheader()
            w.writerows(rows)
    if isinstance(a.measure_from, str):
        window = {"ramp": "from 1 s after the ramp to the speed", "walk": "from 1 s"}[a.measure_from]
    else:
        window = f"from {a.measure_from:g} s"
    print(f"model-error grid: {a.duration:g} s runs, figures {window}, seeds 1..{a.seeds}, lockstep; per cell: "
          "falls/runs, then the "
          "mean speed error (largest) / mean forward speed / mean |lateral speed|, m/s, of the runs that stood "
          "(and the MPC and plan failures, if any)")
    def table(cell):
        """One row per gait and case, one column per speed; cell(runs of the cell, the ones that stood)."""
        print("| gait | case | " + " | ".join(f"vx {v:g}" for v in speeds) + " |")
        print("|---|---|" + "---|" * len(speeds))
        for gait in gaits:
            for case in cases:
                cells = []
                for vx in speeds:
                    sel = [r for r in rows if r["case"] == case and r["gait"] == gait and r["vx"] == vx]
                    cells.append(cell(sel, [r for r in sel if not r["fell"]]))
                print(f"| {gait} | {case} | " + " | ".join(cells) + " |")

    def tracking(sel, stood):
        falls = len(sel) - len(stood)
        if not stood:
            return f"{falls}/{len(sel)}, -"
        err = sum(r["speed_error"] for r in stood) / len(stood)
        worst = max(r["speed_error"] for r in stood)
        fwd = sum(r["forward_speed"] for r in stood) / len(stood)
        lat = sum(r["lateral_speed"] for r in stood) / len(stood)
        failed = sum(r["mpc_failures"] + r["plan_failures"] for r in sel)
        return (f"{falls}/{len(sel)}, {err:.3f} ({worst:.3f}) / {fwd:.2f} / {lat:.2f}" +
                (f", {failed} failures" if failed else ""))

    def rms_error(sel, stood):
        rms = [r["velocity_rms_error"] for r in stood]
        return f"{sum(rms) / len(rms):.3f} ({max(rms):.3f})" if rms else "-"

    table(tracking)
    print()
    print("The velocity's RMS error, tick by tick (the bias and the gait's swing around it): mean (largest) of "
          "the runs that stood, m/s")
    table(rms_error)


if __name__ == "__main__":
    main()
