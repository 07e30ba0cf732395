#!/usr/bin/env python3
"""Plan time against the tree horizon, the legs and the budget: runs plan_bench, writes a CSV, draws it.

  tools/plan_scaling.py --plan-bench build/release/bench/plan_bench --out-csv plan_scaling.csv \\
      --out docs/img/plan-scaling.png [--cases 20] [--horizons 3,4,6,8,10] [--iterations 10,20,40] \\
      [--robots tripod,quadruped,hexapod] [--cpu 1]
  tools/plan_scaling.py --csv plan_scaling.csv --out docs/img/plan-scaling.png   # redraw only

Each point is one plan_bench run (--cases seeded cases, no exhaustive
baseline): its median plan time and its MPC solves a plan. Pinned to --cpu
with taskset where given. Progress is printed per run.
"""
import argparse
import csv
import os
import re
import subprocess
import sys

LINE = re.compile(r"plan median ([0-9.]+) ms\s+solves/plan ([0-9.]+)")


def run_grid(a):
    here = os.path.dirname(os.path.abspath(__file__))
    config = os.path.join(os.path.dirname(here), "examples", "config")
    rows = []
    robots = a.robots.split(",")
    horizons = [int(h) for h in a.horizons.split(",")]
    iterations = [int(i) for i in a.iterations.split(",")]
    total = len(robots) * len(horizons) * len(iterations)
    n = 0
    for robot in robots:
        for it in iterations:
            for h in horizons:
                n += 1
                cmd = [a.plan_bench, "--robot", os.path.join(config, robot + ".ini"), "--cases", str(a.cases),
                       "--plan-horizon", str(h), "--plan-iterations", str(it), "--exact-max-horizon", "0",
                       "--csv", os.devnull]
                if a.cpu is not None:
                    cmd = ["taskset", "-c", str(a.cpu)] + cmd
                out = subprocess.run(cmd, capture_output=True, text=True)
                m = None
                for line in out.stdout.splitlines()[::-1]:
                    m = LINE.search(line)
                    if m:
                        break
                if out.returncode != 0 or not m:
                    sys.exit(f"plan_scaling: {' '.join(cmd)} failed:\n{out.stdout[-2000:]}\n{out.stderr[-2000:]}")
                row = {"robot": robot, "iterations": it, "horizon": h, "plan_median_ms": float(m.group(1)),
                       "solves_per_plan": float(m.group(2))}
                rows.append(row)
                print(f"[{n}/{total}] {robot} iterations {it} horizon {h}: plan median {row['plan_median_ms']} ms, "
                      f"{row['solves_per_plan']} solves a plan", flush=True)
    with open(a.out_csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {a.out_csv}")
    return rows


def read_csv(path):
    with open(path) as f:
        return [{k: (v if k == "robot" else float(v)) for k, v in r.items()} for r in csv.DictReader(f)]


def draw(rows, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    robots = sorted({r["robot"] for r in rows}, key=lambda s: ["tripod", "quadruped", "hexapod"].index(s)
                    if s in ["tripod", "quadruped", "hexapod"] else 9)
    its = sorted({int(r["iterations"]) for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    styles = {its[i]: s for i, s in enumerate(["-o", "--s", ":^", "-.v"][: len(its)])}
    colors = {"tripod": "tab:green", "quadruped": "tab:blue", "hexapod": "tab:red"}
    for robot in robots:
        for it in its:
            pts = sorted((r["horizon"], r["plan_median_ms"], r["solves_per_plan"]) for r in rows
                         if r["robot"] == robot and int(r["iterations"]) == it)
            if not pts:
                continue
            h = [p[0] for p in pts]
            axes[0].plot(h, [p[1] for p in pts], styles[it], color=colors.get(robot), label=f"{robot}, {it} expansions")
            axes[1].plot(h, [p[2] for p in pts], styles[it], color=colors.get(robot), label=f"{robot}, {it} expansions")
    axes[0].axhline(50, color="k", lw=0.8)
    axes[0].text(axes[0].get_xlim()[0], 51, " 50 ms", fontsize=7, va="bottom")
    axes[0].set_ylabel("plan time, median (ms)")
    axes[1].set_ylabel("MPC solves a plan")
    for ax in axes:
        ax.set_xlabel("tree horizon (tree steps)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=6)
    axes[0].set_title("plan_bench: plan time (one core)", fontsize=9)
    axes[1].set_title("plan_bench: rollout solves", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--plan-bench", help="plan_bench to run (omit with --csv)")
    ap.add_argument("--csv", help="draw this CSV instead of running")
    ap.add_argument("--out-csv", default="plan_scaling.csv")
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--cases", type=int, default=20)
    ap.add_argument("--horizons", default="3,4,6,8,10")
    ap.add_argument("--iterations", default="10,20,40")
    ap.add_argument("--robots", default="tripod,quadruped,hexapod")
    ap.add_argument("--cpu", type=int, default=None, help="pin plan_bench to this CPU (taskset)")
    a = ap.parse_args()
    if a.csv:
        rows = read_csv(a.csv)
    elif a.plan_bench:
        rows = run_grid(a)
    else:
        sys.exit("plan_scaling: give --plan-bench (run) or --csv (redraw)")
    draw(rows, a.out)


if __name__ == "__main__":
    main()
