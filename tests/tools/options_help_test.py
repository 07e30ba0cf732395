#!/usr/bin/env python3
"""walk, experiments and plan_bench name every shared option the same.

    options_help_test.py WALK EXPERIMENTS PLAN_BENCH

Reads the three --help texts. An option that two programs list must have
the same help in both (it is one entry of apps/options; only the
default may differ, a program may set its own), except the few options
that are each program's own under one spelling (listed below). The
spellings the options had before they were one table are no option's name
any more; plan_bench still accepts its old ones, as aliases of the new.
"""
import re
import subprocess
import sys

# Each program's own option under a spelling another program uses for another one.
OWN = {"--help", "--out", "--gait", "--seed", "--push", "--csv"}
# plan_bench's spellings before the table -> the shared option's.
OLD = {"--horizon": "--plan-horizon", "--iterations": "--plan-iterations", "--rollouts": "--plan-rollouts",
       "--stable": "--plan-stable", "--expansion-batch": "--plan-expansion-batch",
       "--rollouts-per-expansion": "--plan-rollouts-per-expansion", "--mpc-solver": "--plan-mpc-solver"}


def options_of(exe):
    """--help -> {option: its help text, whitespace folded, the default and the alias note dropped}."""
    text = subprocess.run([exe, "--help"], capture_output=True, text=True, check=True).stdout
    found, name = {}, None
    for line in text.splitlines():
        m = re.match(r"^  (?:-\w \[ )?(--[a-z-]+)(?: \])?(?: arg)?(?: \(=[^)]*\))?(.*)$", line)
        if m:
            name = m.group(1)
            found[name] = m.group(2).strip()
        elif name and line.startswith(" " * 10):
            found[name] += " " + line.strip()
        else:
            name = None
    for k, v in found.items():
        v = re.sub(r"\s+", " ", v)
        v = re.sub(r" \(also --[a-z-]+(, --[a-z-]+)*\)$", "", v)
        found[k] = v.replace("- ", "-")  # a word broken at a line's end
    return found


def main():
    exes = dict(zip(("walk", "experiments", "plan_bench"), sys.argv[1:4]))
    helps = {p: options_of(e) for p, e in exes.items()}
    bad = []
    for p, h in helps.items():
        if len(h) < 10:
            bad.append(f"{p} --help lists {len(h)} options")
    names = sorted(set().union(*[set(h) for h in helps.values()]))
    shared = 0
    for n in names:
        having = [p for p in helps if n in helps[p]]
        if len(having) < 2 or n in OWN:
            continue
        shared += 1
        texts = {helps[p][n] for p in having}
        if len(texts) > 1:
            bad.append(f"{n} has {len(texts)} helps in {', '.join(having)}:\n    " + "\n    ".join(sorted(texts)))
    for p, h in helps.items():
        for old in OLD:
            # (walk's --mpc-solver is the control MPC's own, not the planner's)
            if old in h and not (old == "--mpc-solver" and p == "walk"):
                bad.append(f"{p} lists the old spelling {old} (now {OLD[old]})")
    # The old spellings still work in plan_bench, as the new options.
    for old, new in OLD.items():
        r = subprocess.run([exes["plan_bench"], old, "x"], capture_output=True, text=True)
        if new + ":" not in r.stderr and f"'{new}'" not in r.stderr:
            bad.append(f"plan_bench {old} x: expected an error naming {new}, got: {r.stderr.strip()[:200]}")
    print(f"{shared} options shared between programs, {len(names)} in all")
    if bad:
        print("\n".join(bad))
        sys.exit(1)


if __name__ == "__main__":
    main()
