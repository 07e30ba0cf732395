#!/usr/bin/env python3
"""The quadruped walks on MCTS-planned gaits in the simulator, from Python; plots its gait diagram and velocity.

    PYTHONPATH=build/release/python python3 python/examples/walk_quadruped.py --vx 1.5 --out runs/python

Writes gait.png (which legs stand, tick by tick, and the trunk's forward
velocity against the command) and prints walk's summary line. The run is
`walk --state truth`'s: lockstep timing, the controller fed the simulator's
truth (walk's own default is its estimate), ODE.
"""
import argparse
import pathlib
import sys

import mcts_gait as mg

HERE = pathlib.Path(__file__).resolve().parent


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", default=str(HERE.parent.parent / "examples" / "config" / "quadruped.ini"),
                   help="robot config (INI, or one naming a URDF or an MJCF model)")
    p.add_argument("--vx", type=float, default=1.5, help="forward speed command, m/s (default 1.5)")
    p.add_argument("--duration", type=float, default=5.0, help="simulated seconds (default 5)")
    p.add_argument("--seed", type=int, default=1, help="the planner's seed (default 1)")
    p.add_argument("--gait", default="mcts", help="mcts, or a fixed gait: " + ", ".join(mg.fixed_gait_names()))
    p.add_argument("--out", default="runs/python", help="directory for gait.png (default runs/python)")
    a = p.parse_args(argv)

    loaded = mg.load_robot(a.robot)
    s = mg.RunSettings(duration=a.duration, command=mg.VelocityCommand(vx=a.vx), progress=True)
    s.gait.name = a.gait
    s.gait.planner.search.seed = a.seed
    try:
        r = mg.run(loaded, s, log=True)
    except ValueError as e:  # SettingsError, SimError: the message names the field
        print(f"walk_quadruped: {e}", file=sys.stderr)
        return 2
    print(mg.summary_line(r))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log, robot = r.log, loaded.model
    t = log["t"]
    fig, (ax_gait, ax_v) = plt.subplots(2, 1, figsize=(10, 5), sharex=True, gridspec_kw={"height_ratios": [1, 1]})
    for i, leg in enumerate(robot.legs):
        down = log[f"touch{i}"] > 0.5
        ax_gait.fill_between(t, i - 0.4, i + 0.4, where=down, step="post", color="0.2", linewidth=0)
    ax_gait.set_yticks(range(robot.leg_count), [leg.name for leg in robot.legs])
    ax_gait.set_ylim(-0.6, robot.leg_count - 0.4)
    engine = "MuJoCo" if loaded.mjcf else "ODE"
    ax_gait.set_title(f"{robot.name}, gait {a.gait}, {a.vx} m/s (lockstep, fed the truth, {engine}): feet on the ground (dark)")
    ax_v.plot(t, log["vx"], label="trunk vx (world)")
    ax_v.plot(t, log["cmd_vx"], "--", label="command (tracked)")
    ax_v.set_xlabel("t (s)")
    ax_v.set_ylabel("m/s")
    ax_v.legend(loc="lower right")
    fig.tight_layout()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "gait.png", dpi=100)
    print(f"gait diagram: {out / 'gait.png'}")
    return 1 if r.fell else 0


if __name__ == "__main__":
    sys.exit(main())
