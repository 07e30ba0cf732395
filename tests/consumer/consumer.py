"""The Python package as installed: imported from the prefix alone, it walks a short stand.

Usage: consumer.py PREFIX ROBOT_INI (PYTHONPATH: the prefix's package directory only).
"""
import sys

import mcts_gait as mg

prefix, ini = sys.argv[1], sys.argv[2]
assert mg.__file__.startswith(prefix), f"mcts_gait imported from {mg.__file__}, not from {prefix}"
r = mg.run(mg.RobotModel.from_file(ini), mg.RunSettings(duration=0.2))
assert r.ticks == 200 and not r.fell, mg.summary_line(r)
print("consumer: python: mcts_gait", mg.__version__, "from", mg.__file__)
