#!/usr/bin/env python3
"""MPC control-solve time against the horizon and the legs, two builds side by side.

Reads Google Benchmark JSON files of bench/mpc_bench (BM_ControlSolveScaling,
run with --benchmark_repetitions and --benchmark_out_format=json) and draws
the median solve time per horizon, one line per leg count and build.

  tools/plot_mpc_scaling.py --before base.json --after new.json --out docs/img/mpc-scaling.png \
      [--before-label 3d80459] [--after-label "this build"]
"""
import argparse
import json
import re
import sys


def medians(path):
    """{(legs, steps): (median real time in us, iterations per solve)} of BM_ControlSolveScaling."""
    with open(path) as f:
        data = json.load(f)
    out = {}
    for b in data.get("benchmarks", []):
        if b.get("aggregate_name") != "median":
            continue
        m = re.match(r"BM_ControlSolveScaling/legs:(\d+)/steps:(\d+)", b["name"])
        if not m:
            continue
        t = b["real_time"]
        unit = b.get("time_unit", "us")
        t *= {"ns": 1e-3, "us": 1.0, "ms": 1e3, "s": 1e6}[unit]
        out[(int(m.group(1)), int(m.group(2)))] = (t, b.get("iters", 0.0))
    if not out:
        sys.exit(f"plot_mpc_scaling: no BM_ControlSolveScaling medians in {path}")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--before", required=True, help="Google Benchmark JSON of the build before")
    ap.add_argument("--after", required=True, help="Google Benchmark JSON of the build after")
    ap.add_argument("--before-label", default="before")
    ap.add_argument("--after-label", default="after")
    ap.add_argument("--title", default="MPC control solve (exact QP), median of repetitions")
    ap.add_argument("--out", required=True, help="PNG to write")
    a = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    before, after = medians(a.before), medians(a.after)
    legs = sorted({k[0] for k in after})
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    colors = {3: "tab:green", 4: "tab:blue", 6: "tab:red"}
    for n in legs:
        steps = sorted(s for (l, s) in after if l == n)
        c = colors.get(n, None)
        ax.plot(steps, [before[(n, s)][0] for s in steps], "--o", color=c, label=f"{n} legs, {a.before_label}")
        ax.plot(steps, [after[(n, s)][0] for s in steps], "-o", color=c, label=f"{n} legs, {a.after_label}")
        ax2.plot(steps, [before[(n, s)][0] / after[(n, s)][0] for s in steps], "-o", color=c, label=f"{n} legs")
    ax.set_xlabel("horizon (steps of 0.02 s)")
    ax.set_ylabel("solve time (us)")
    ax.set_yscale("log")
    ax.set_title(a.title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    ax2.axhline(1.0, color="k", lw=0.8)
    ax2.set_xlabel("horizon (steps of 0.02 s)")
    ax2.set_ylabel(f"speed-up ({a.before_label} time / {a.after_label} time)")
    ax2.set_title("ratio", fontsize=9)
    ax2.legend(fontsize=7)
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
