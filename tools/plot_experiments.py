#!/usr/bin/python3
"""Plot a merged `experiments` CSV.

    tools/plot_experiments.py cost-vs-speed.csv -o cost-vs-speed.png

terrain: drift (distance from the start) per scenario and gait, falls
marked. tripod: lift-offs per leg for each seed.

push-robustness: the fraction of runs that fell against the push force,
with 95 % Wilson intervals, one panel per speed, one line per gait.

omnidirectional: per gait, the fraction of runs that fell and the mean
tracking error over the grid of commands (forward x sideways x turning).

cost-vs-speed: mean MPC running cost over the steady window against the
commanded speed, one line per gait (the paper's cost-comparison figure); a
run that fell is left out of the mean and drawn as a cross in the "fell" row
under the axis (its cost covers only part of the window, or none of it).
Needs Debian's python3-matplotlib.
"""
import argparse
import csv
import statistics
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", help="merged CSV from `experiments merge`")
    ap.add_argument("-o", "--output", default=None, help="image (default: the CSV's name with .png)")
    a = ap.parse_args()
    try:
        with open(a.csv, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"plot_experiments: {e}")
    if not rows or "mean_mpc_cost" not in rows[0]:
        sys.exit(f"plot_experiments: {a.csv} is not an experiments CSV")
    experiments = {r["experiment"] for r in rows}
    out = a.output or a.csv.rsplit(".", 1)[0] + ".png"
    if experiments == {"push-robustness"}:
        plot_pushes(rows, out)
        return
    if experiments == {"terrain"}:
        plot_terrain(rows, out)
        return
    if experiments == {"tripod"}:
        plot_lift_offs(rows, out)
        return
    if experiments == {"omnidirectional"}:
        plot_omnidirectional(rows, out)
        return
    if experiments != {"cost-vs-speed"}:
        sys.exit("plot_experiments: cost-vs-speed, push-robustness, terrain, tripod and omnidirectional are plotted "
                 f"(got {sorted(experiments)})")

    ok, fell = defaultdict(list), defaultdict(list)
    for r in rows:
        key = (r["gait"], float(r["speed"]))
        (fell if r["fell"] == "1" else ok)[key].append(float(r["mean_mpc_cost"]))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    gaits = sorted({g for g, _ in list(ok) + list(fell)}, key=lambda g: (g != "mcts", g))
    top = max([statistics.mean(c) for c in ok.values()] + [1.0])
    for row, gait in enumerate(gaits):
        speeds = sorted(v for g, v in ok if g == gait)
        means = [statistics.mean(ok[(gait, v)]) for v in speeds]
        sds = [statistics.pstdev(ok[(gait, v)]) for v in speeds]
        ax.errorbar(speeds, means, yerr=sds, marker="o", capsize=3, label=gait, lw=2.5 if gait == "mcts" else 1.2)
        y = -0.08 * top * (row + 1)
        for (g, v), costs in fell.items():
            if g == gait:
                ax.plot([v], [y], "x", color=ax.lines[-1].get_color(), ms=9, mew=2)
        ax.text(ax.get_xlim()[0] if False else min(v for _, v in list(ok) + list(fell)) - 0.25, y, f"fell ({gait})",
                va="center", fontsize=7)
    ax.set_xlabel("commanded speed (m/s)")
    ax.set_ylabel("mean MPC running cost over the steady window")
    ax.axhline(0, color="black", lw=0.5)
    ax.set_xlim(min(v for _, v in list(ok) + list(fell)) - 0.3, max(v for _, v in list(ok) + list(fell)) + 0.1)
    ax.set_title("MCTS against fixed gaits (crosses below the axis: runs that fell)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot_experiments: wrote {out}")


def plot_omnidirectional(rows, out):
    """Per gait, two grids over the commands: the fraction of runs that fell,
    and the mean tracking error (heading-frame velocity, m/s) of the runs
    that stood; rows the forward speed, columns (sideways, turning)."""
    gaits = sorted({r["gait"] for r in rows}, key=lambda g: (g != "mcts", g))
    vxs = sorted({float(r["speed"]) for r in rows})
    cols = sorted({(float(r["cmd_vy"]), float(r["cmd_yaw_rate"])) for r in rows})
    fig, axes = plt.subplots(len(gaits), 2, figsize=(11, 2.2 * len(gaits) + 1), squeeze=False)
    for gi, gait in enumerate(gaits):
        falls = [[0.0] * len(cols) for _ in vxs]
        err = [[float("nan")] * len(cols) for _ in vxs]
        for i, vx in enumerate(vxs):
            for j, (vy, w) in enumerate(cols):
                sel = [r for r in rows if r["gait"] == gait and float(r["speed"]) == vx
                       and (float(r["cmd_vy"]), float(r["cmd_yaw_rate"])) == (vy, w)]
                if not sel:
                    continue
                fell = [r for r in sel if r["fell"] == "1"]
                falls[i][j] = len(fell) / len(sel)
                stood = [float(r["speed_error"]) for r in sel if r["fell"] != "1"]
                if stood:
                    err[i][j] = statistics.mean(stood)
        for k, (grid, title, cmap, vmax) in enumerate(
                [(falls, "fraction fell", "Reds", 1.0), (err, "speed error (m/s), runs that stood", "viridis", None)]):
            ax = axes[gi][k]
            im = ax.imshow(grid, cmap=cmap, vmin=0, vmax=vmax, aspect="auto", origin="lower")
            for i in range(len(vxs)):
                for j in range(len(cols)):
                    v = grid[i][j]
                    if v == v:
                        ax.text(j, i, f"{v:.2f}", ha="center", va="center", fontsize=6,
                                color="white" if (vmax and v > 0.5) else "black")
            ax.set_yticks(range(len(vxs)), [f"{v:g}" for v in vxs])
            ax.set_xticks(range(len(cols)), [f"{vy:g}\n{w:g}" for vy, w in cols], fontsize=7)
            ax.set_ylabel("forward (m/s)")
            ax.set_title(f"{gait}: {title}", fontsize=9)
            fig.colorbar(im, ax=ax, fraction=0.04)
    axes[-1][0].set_xlabel("sideways (m/s) / turning (rad/s)")
    axes[-1][1].set_xlabel("sideways (m/s) / turning (rad/s)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"plot_experiments: {out}")


def wilson(k, n, z=1.96):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * ((p * (1 - p) / n + z * z / (4 * n * n)) ** 0.5) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def plot_pushes(rows, out):
    runs = defaultdict(lambda: [0, 0])  # (speed, gait, force) -> [falls, runs]
    for r in rows:
        key = (float(r["speed"]), r["gait"], float(r["param"].rstrip("N")))
        runs[key][0] += int(r["fell"])
        runs[key][1] += 1
    speeds = sorted({k[0] for k in runs})
    fig, axes = plt.subplots(1, len(speeds), figsize=(6 * len(speeds), 4.2), squeeze=False)
    for ax, v in zip(axes[0], speeds):
        for gait in sorted({k[1] for k in runs if k[0] == v}, key=lambda g: (g != "mcts", g)):
            forces = sorted(k[2] for k in runs if k[0] == v and k[1] == gait)
            frac = [runs[(v, gait, f)][0] / runs[(v, gait, f)][1] for f in forces]
            lo_hi = [wilson(*runs[(v, gait, f)]) for f in forces]
            # (clamped at 0: at k = n the interval's upper end rounds to just below 1)
            err = [[max(0.0, p - lo) for p, (lo, _) in zip(frac, lo_hi)], [max(0.0, hi - p) for p, (_, hi) in zip(frac, lo_hi)]]
            ax.errorbar(forces, frac, yerr=err, marker="o", capsize=3, label=gait, lw=2.5 if gait == "mcts" else 1.2)
        n = runs[next(k for k in runs if k[0] == v)][1]
        # Which engine ran and what the controller was fed, where the CSV says.
        said = [", ".join(sorted({r[c] for r in rows if r.get(c)})) for c in ("engine", "state")]
        said = "".join(f", {x}" for x in said if x)
        ax.set_title(f"{v} m/s, {n} runs per point{said} (95 % Wilson intervals)")
        ax.set_xlabel("push force (N), three pushes of 0.2 s")
        ax.set_ylabel("fraction of runs that fell")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot_experiments: wrote {out}")



def plot_terrain(rows, out):
    scenarios = sorted({r["param"] for r in rows})
    fig, axes = plt.subplots(1, len(scenarios), figsize=(5 * len(scenarios), 4), squeeze=False)
    for ax, sc in zip(axes[0], scenarios):
        group = defaultdict(list)
        for r in rows:
            if r["param"] == sc:
                group[r["gait"]].append(r)
        gaits = sorted(group, key=lambda g: (g != "mcts", g))
        drift = [statistics.mean(float(r["distance"]) for r in group[g]) for g in gaits]
        bars = ax.bar(gaits, drift, color=["tab:blue" if g == "mcts" else "tab:gray" for g in gaits])
        for b, g in zip(bars, gaits):
            falls = sum(r["fell"] == "1" for r in group[g])
            label = f"{len(group[g])} runs, {falls} fell"
            if "mean_yaw_rate" in group[g][0]:
                label += f"\nyaw {statistics.mean(float(r['mean_yaw_rate']) for r in group[g]):.2f} rad/s"
            ax.annotate(label, (b.get_x() + b.get_width() / 2, b.get_height()), ha="center", va="bottom", fontsize=8)
        ax.set_title(sc)
        ax.set_ylabel("trunk drift from the start (m)")
        ax.set_ylim(0, max(drift) * 1.35 + 1e-3)
        ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot_experiments: wrote {out}")


def plot_lift_offs(rows, out):
    fig, ax = plt.subplots(figsize=(6, 4))
    width = 0.8 / len(rows)
    for j, r in enumerate(rows):
        legs = [part.split(":") for part in r["lift_offs"].split(";")]
        names = [n for n, _ in legs]
        counts = [int(c) for _, c in legs]
        xs = [i + (j - (len(rows) - 1) / 2) * width for i in range(len(legs))]
        ax.bar(xs, counts, width, label=f"seed {r['seed']}" + (" (fell)" if r["fell"] == "1" else ""))
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names)
    ax.set_ylabel("lift-offs")
    ax.set_title(f"{rows[0]['robot']} on MCTS gaits at {rows[0]['speed']} m/s: steps per leg")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"plot_experiments: wrote {out}")


if __name__ == "__main__":
    main()
