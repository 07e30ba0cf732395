"""The Python package as installed: imported from the prefix alone, it walks a short stand.

Usage: consumer.py PREFIX ROBOT_INI (PYTHONPATH: the prefix's package directory only).
"""
import sys

import mcts_gait as mg

prefix, ini = sys.argv[1], sys.argv[2]
assert mg.__file__.startswith(prefix), f"mcts_gait imported from {mg.__file__}, not from {prefix}"
robot = mg.RobotModel.from_file(ini)
r = mg.run(robot, mg.RunSettings(duration=0.2))
assert r.ticks == 200 and not r.fell, mg.summary_line(r)
# The planning parts, from the installed module too: an MPC solve, a plan, a search on a Python domain.
x = mg.standing_state(robot)
sol = mg.Mpc(robot).solve(x, [mg.ContactMode.all_stance(robot.leg_count)] * 20, mg.VelocityCommand())
assert sol.status == mg.MpcStatus.ok and sol.forces.shape == (20, robot.leg_count, 3), sol.message
plan = mg.GaitPlanner(robot).plan(x, mg.SwingClock.standing(robot.leg_count), mg.VelocityCommand(vx=0.5))
assert len(plan.schedule.modes) == mg.PlannerSettings().horizon and plan.stats.mpc_solves > 0


class Pick:
    def actions(self, s):
        return [] if len(s) == 2 else [0, 1, 2]

    def apply(self, s, a):
        return s + (a,)

    def rollout(self, s, rng):
        return float(sum(s))


with mg.Search(Pick()) as search:
    assert search.run((), mg.Budget(max_iterations=50)).actions == [0, 0]
print("consumer: python: mcts_gait", mg.__version__, "from", mg.__file__)
