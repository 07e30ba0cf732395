#!/usr/bin/env python3
"""No option value ends walk (or experiments, plan_bench) on a signal.

    walk_options_fuzz.py EXE WORK_DIR

Every option of EXE (read from its --help) with extreme and junk values
(nan, inf, 1e308, -1e308, 0, -1, 1e-300, text, empty; for the ':' lists
each field in turn): it must exit 0 (ran), 1 (walk: the robot fell;
plan_bench: an error while planning) or 2 (the value refused, with a
message naming the option), within its time, never on a signal or an abort.
walk runs a short stand, plan_bench one case, experiments no case
(`run tripod --quick --case 99999`: the values are checked before the cases).
"""
import os
import re
import subprocess
import sys

NUMBERS = ["nan", "inf", "-inf", "1e308", "-1e308", "0", "-1", "1e-300", "abc", "", "99999999999999999999"]
LISTS = {"--push": 4, "--slippery": 4, "--sim-com-offset": 3, "--sim-inertia-scale": 3, "--mpc-velocity-weight": 3}
# A value each field of a list takes while another is fuzzed.
GOOD = {"--push": ["1", "0.1", "10", "0"], "--slippery": ["0", "1", "0", "1"], "--sim-com-offset": ["0", "0", "0"],
        "--sim-inertia-scale": ["1", "1", "1"], "--mpc-velocity-weight": ["100", "10", "10"]}
# (--robot, --config-dir: files, see the config fuzz test; --out, --csv, --log-dir: where the outputs go)
SKIP = {"--help", "--out", "--robot", "--csv", "--config-dir", "--log-dir", "--command", "--args"}
SWITCHES = {"--measured-latency", "--no-tree-reuse", "--no-cache", "--paper", "--quiet", "--quick", "--miqp",
            "--miqp-cutoff"}


def main():
    exe, work = sys.argv[1], sys.argv[2]
    program = os.path.basename(exe)
    os.makedirs(work, exist_ok=True)
    csv = os.path.join(work, "fuzz.csv")
    help_text = subprocess.run([exe, "--help"], capture_output=True, text=True).stdout
    # A switch takes no value: its --help line shows no "arg" after the name.
    switches = set(SWITCHES) | {o for o, arg in re.findall(r"^  (--[a-z-]+)(?:, -[a-z])?( arg)?", help_text, re.M)
                                if not arg}
    options = [o for o in re.findall(r"^  (--[a-z-]+)", help_text, re.M) if o not in SKIP and o not in switches]
    if len(options) < 15:
        sys.exit(f"FAIL: {program} --help lists {len(options)} options, expected more")
    runs, bad = 0, []
    for option in options:
        values = list(NUMBERS)
        if option in LISTS:
            n = LISTS[option]
            good = GOOD[option]
            values = []
            for field in range(n):
                for v in ("nan", "inf", "1e308", "-1e308", "x", ""):
                    parts = list(good)
                    parts[field] = v
                    values.append(":".join(parts))
            values += ["1:2:3", "1:2:3:4:5", ""]
            if option.startswith("--sim-"):  # also "x y z", and one number (--sim-inertia-scale: every axis)
                values += ["0.1 0 0", "1 1 1 1"] + NUMBERS
        if option in ("--gait", "--timing", "--mpc-solver", "--plan-mpc-solver"):
            values += ["nonsense", "MCTS", "trot "]
        for v in values:
            if program == "plan_bench":  # one case, no enumeration
                cmd = [exe, option, v, "--csv", csv] + ([] if option == "--cases" else ["--cases", "1"]) + \
                      ([] if option == "--exact-max-horizon" else ["--exact-max-horizon", "0"])
            elif program == "experiments":  # no case (--case: the quick one)
                cmd = [exe, "run", "tripod", "--quick", option, v, "--csv", csv] + \
                      ([] if option == "--case" else ["--case", "99999"])
            else:  # a stand, short: the values are checked whichever gait runs
                cmd = [exe, option, v] + ([] if option == "--duration" else ["--duration", "0.05"]) + \
                      ([] if option == "--gait" else ["--gait", "stand"]) + ["-q"]
            try:
                r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
            except subprocess.TimeoutExpired:
                bad.append(f"{option} '{v}': still running after 120 s")
                continue
            runs += 1
            if r.returncode not in (0, 1, 2):
                bad.append(f"{option} '{v}': exit {r.returncode}\n{r.stderr[-500:]}")
            elif r.returncode == 2 and option.split("/")[0] not in r.stderr and "unrecognised" not in r.stderr \
                    and "invalid" not in r.stderr and "required" not in r.stderr and \
                    not (program == "experiments" and "--case: 99999 is not a case" in r.stderr):
                bad.append(f"{option} '{v}': refused without naming the option: {r.stderr.strip()[:200]}")
    print(f"{program}: {runs} runs over {len(options)} options")
    if bad:
        print("\n".join(bad))
        sys.exit(1)


if __name__ == "__main__":
    main()
