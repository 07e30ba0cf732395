#!/usr/bin/python3
"""Plot a plan_bench CSV: MCTS vs the exhaustive optimum and, from a
`plan_bench --miqp` run, the Bonmin MIQP (mean and standard deviation of
cost and time, like the paper's MIQP-vs-MCTS figure) and, when
the CSV has cost_cut*/ms_cut* columns, cost and time against the expansion
limit (the paper's last figure).

usage: tools/plot_plan_bench.py plan_bench.csv [-o plan_bench.png]
Needs Debian's python3-matplotlib (scripts/install-deps.sh installs it).
"""
import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def mean_std(xs):
    xs = [x for x in xs if not math.isnan(x)]
    if not xs:
        return float("nan"), float("nan")
    m = sum(xs) / len(xs)
    return m, math.sqrt(sum((x - m) ** 2 for x in xs) / len(xs))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", default=None, help="PNG to write (default: the CSV's name with .png)")
    args = ap.parse_args()
    try:
        with open(args.csv, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"plot_plan_bench: cannot read {args.csv}: {e}")
    if not rows:
        sys.exit(f"plot_plan_bench: {args.csv} has no cases")
    for key in ("mcts_cost", "exact_cost", "plan_ms", "exact_ms"):
        if key not in rows[0]:
            sys.exit(f"plot_plan_bench: {args.csv} has no column '{key}' (not a plan_bench CSV?)")
    num = lambda r, k: float(r[k]) if r[k] not in ("", "nan") else float("nan")
    cuts = sorted({int(k[len("cost_cut"):]) for k in rows[0] if k.startswith("cost_cut")})

    fig, axes = plt.subplots(1, 3 if cuts else 2, figsize=(13 if cuts else 9, 4))
    # One bar per method: (label, cost column, time column, colour).
    methods = [("enumeration", "exact_cost", "exact_ms", "#888"), ("MCTS", "mcts_cost", "plan_ms", "#2a7")]
    if "miqp_cost" in rows[0]:
        methods.insert(1, ("MIQP (Bonmin)", "miqp_cost", "miqp_ms", "#36c"))
    methods = [m for m in methods if not math.isnan(mean_std([num(r, m[1]) for r in rows])[0])]
    labels = [m[0] for m in methods]
    colours = [m[3] for m in methods]
    cost = [mean_std([num(r, m[1]) for r in rows]) for m in methods]
    time = [mean_std([num(r, m[2]) for r in rows]) for m in methods]
    axes[0].bar(labels, [c[0] for c in cost], yerr=[c[1] for c in cost], capsize=6, color=colours)
    axes[0].set_ylabel("cost J (mean, std)")
    axes[0].set_title(f"(a) cost over {len(rows)} cases")
    axes[1].bar(labels, [t[0] for t in time], yerr=[t[1] for t in time], capsize=6, color=colours)
    axes[1].set_ylabel("solve time, ms (mean, std; log scale)")
    axes[1].set_yscale("log")
    axes[1].set_title("(b) time")
    if cuts:
        ratio = [mean_std([num(r, f"cost_cut{c}") / num(r, "mcts_cost") for r in rows]) for c in cuts]
        ms = [mean_std([num(r, f"ms_cut{c}") for r in rows]) for c in cuts]
        ax = axes[2]
        ax.errorbar(cuts, [100 * (m - 1) for m, _ in ratio], yerr=[100 * s for _, s in ratio], marker="o", capsize=4,
                    label="cost above unbounded, %")
        ax.set_xlabel("expansions allowed")
        ax.set_ylabel("cost above unbounded search, %")
        ax2 = ax.twinx()
        ax2.plot(cuts, [m for m, _ in ms], "s--", color="#c60", label="plan time, ms")
        ax2.set_ylabel("plan time, ms", color="#c60")
        ax.set_title("(c) limited expansions")
    fig.tight_layout()
    out = args.output or (args.csv.rsplit(".", 1)[0] + ".png")
    fig.savefig(out, dpi=110)
    print(f"plot_plan_bench: wrote {out}")


if __name__ == "__main__":
    main()
