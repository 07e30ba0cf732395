#!/usr/bin/env python3
"""A gait source written in Python: a trot, driving the controller in the simulator.

    PYTHONPATH=build/release/python python3 python/examples/python_trot.py --vx 0.5

The diagonal legs (hips front-left/rear-right, front-right/rear-left, told
apart by the sign of hip x times hip y) swing together, each pair half the
period. The controller asks the source inside its tick (answers_at_once) on
the MPC's grid; the run is lockstep, the controller fed the simulator's
truth, in ODE. Prints walk's summary line.
"""
import argparse
import pathlib
import sys

import mcts_gait as mg

HERE = pathlib.Path(__file__).resolve().parent


class Trot(mg.GaitSource):
    """A trot of `period` seconds sampled every `dt`, each answer one period beyond the MPC's horizon."""

    def __init__(self, robot, period=0.4, dt=0.02, mpc_horizon=0.4):
        self.dt = dt
        self.period_s = period
        self.steps = round((period + mpc_horizon) / dt)
        # Phase offset per leg: one diagonal 0, the other half a period.
        self.offsets = [0.0 if leg.hip[0] * leg.hip[1] > 0 else 0.5 for leg in robot.legs]
        self.legs = robot.leg_count

    def period(self):
        return self.dt

    def horizon(self):
        return self.steps * self.dt

    def answers_at_once(self):
        return True

    def plan(self, request):
        modes = []
        for k in range(self.steps):
            t = request.time + k * self.dt
            bits = 0
            for i, offset in enumerate(self.offsets):
                phase = (t / self.period_s + offset) % 1.0
                if phase < 0.5:  # the first half of its cycle in stance
                    bits |= 1 << i
            modes.append(mg.ContactMode(bits, self.legs))
        return mg.ContactSchedule(dt=self.dt, modes=modes)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", default=str(HERE.parent.parent / "examples" / "config" / "quadruped.ini"),
                   help="a four-legged robot's config")
    p.add_argument("--vx", type=float, default=0.5, help="forward speed command, m/s (default 0.5)")
    p.add_argument("--duration", type=float, default=5.0, help="simulated seconds (default 5)")
    p.add_argument("--period", type=float, default=0.4, help="the trot's period, s (default 0.4)")
    a = p.parse_args(argv)
    robot = mg.RobotModel.from_file(a.robot)
    if robot.leg_count != 4:
        print(f"python_trot: {a.robot}: a trot needs 4 legs, this robot has {robot.leg_count}", file=sys.stderr)
        return 2
    s = mg.RunSettings(duration=a.duration, command=mg.VelocityCommand(vx=a.vx))
    source = Trot(robot, period=a.period, dt=s.controller.mpc.dt, mpc_horizon=s.controller.mpc.steps * s.controller.mpc.dt)
    try:
        r = mg.run(robot, s, gait_source=source)
    except ValueError as e:
        print(f"python_trot: {e}", file=sys.stderr)
        return 2
    print("lift-offs per leg:", " ".join(f"{leg.name} {r.lift_offs[i]}" for i, leg in enumerate(robot.legs)),
          f" plan failures {r.plan_failures}")
    print(mg.summary_line(r))
    return 1 if r.fell else 0


if __name__ == "__main__":
    sys.exit(main())
