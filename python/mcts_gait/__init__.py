"""mcts_gait from Python: robot models, the settings, the controller, the MPC, the planner, the search, the simulator.

A legged robot chooses its own gait: a Monte Carlo Tree Search picks which legs
touch the ground, each candidate scored by a single-rigid-body MPC. The C++
library does the work; this package hands it numpy arrays and Python
exceptions.

    import mcts_gait as mg
    robot = mg.RobotModel.from_file("examples/config/quadruped.ini")
    s = mg.RunSettings(duration=5.0, command=mg.VelocityCommand(vx=1.5))
    result = mg.run(robot, s, log=True)
    print(mg.summary_line(result), result.log["vx"].shape)

The parts one by one: Controller (update(measurement) -> torques), Mpc
(solve on a state and a contact sequence), GaitPlanner (plan), FixedGait,
Simulation (stepped from Python), and Search, the generic MCTS on a
planning problem written in Python (slow: for prototyping). help() on each
says what every argument is.

Errors: SettingsError (`field` names the setting), ConfigError (`key`,
`reason`), SimError; all subclasses of ValueError. Settings classes take
their fields as keywords; `Class.fields` lists them.
"""

import copy as _copy
import csv as _csv
import os as _os
import tempfile as _tempfile

from ._core import *  # noqa: F401,F403  (the compiled classes and functions)
from ._core import __version__  # noqa: F401
from . import _core

__all__ = [name for name in dir(_core) if not name.startswith("_")] + ["GaitSource", "read_log", "run"]


class GaitSource:
    """A gait source written in Python: subclass it (or write any object with these methods).

    The controller asks plan(request) every period() seconds for the contact
    schedule from request.time on; each answer must cover horizon() seconds
    (at least one period plus the MPC's horizon, 20 x 0.02 s by default).
    Give it to Controller(robot, settings, gait=source) or to
    run(robot, settings, gait_source=source).

    plan(request) gets a GaitRequest (time, state, clock, command, reference)
    and returns a ContactSchedule (dt, modes), or (schedule, cost). An
    exception it raises is the source's failure: the controller follows the
    rest of its last schedule and counts it (ControllerStatus.plan_failures),
    it does not crash. answers_at_once() True (a function of time, like a
    fixed gait): asked inside the tick, its answer taking effect at once;
    False (default): asked as the plan job, with its latency (threaded
    timing: on the plan thread, which takes the GIL for each question).

    Slow: a Python call per question (see docs/results.md, "The generic
    search on a Python domain", for the figure).
    """

    def period(self):
        """Seconds between questions (a multiple of the MPC's dt)."""
        raise NotImplementedError

    def horizon(self):
        """Seconds every answer covers from its start."""
        raise NotImplementedError

    def plan(self, request):
        """The ContactSchedule from request.time on (or (schedule, cost))."""
        raise NotImplementedError

    def answers_at_once(self):
        """True for a source that answers in bounded time (asked inside the tick)."""
        return False


def read_log(path):
    """A run's CSV log as a dict of 1-D numpy arrays, one per column (log_columns() names them).

    Every column is a float64 array except `mode` (the contact mode, a string of
    '0' and '1' per tick) and other text columns, which are arrays of str.
    """
    import numpy as np

    with open(path, newline="") as f:
        rows = list(_csv.reader(f))
    if not rows:
        raise ValueError(f"{path}: an empty log (no header)")
    header, body = rows[0], rows[1:]
    columns = {}
    for j, name in enumerate(header):
        values = [r[j] for r in body]
        try:
            columns[name] = np.array([float(v) for v in values], dtype=np.float64)
        except ValueError:
            columns[name] = np.array(values, dtype=str)
    return columns


def run(robot, settings, log=False, gait_source=None):
    """The robot walks in the simulator under the controller: the run `walk` makes.

    robot: a RobotModel (or a LoadedRobot from load_robot, whose MJCF model, if
    any, MuJoCo then simulates). settings: a RunSettings. log: True reads the
    CSV log back into result.log (a dict of numpy arrays, read_log); with
    settings.log_path empty it goes to a temporary file, removed after.
    gait_source: a gait source written in Python (GaitSource) instead of
    settings.gait. Raises SettingsError / SimError naming a bad setting. The
    GIL is released while the robot walks (a Python gait source takes it for
    each question).
    """
    if isinstance(robot, _core.LoadedRobot):
        if robot.mjcf and not settings.sim.mjcf:
            settings = _copy.copy(settings)  # nested fields are views: these change the copy only
            settings.sim.engine = _core.Engine.mujoco
            settings.sim.mjcf = robot.mjcf
        robot = robot.model
    temporary = None
    if log and not settings.log_path:
        fd, temporary = _tempfile.mkstemp(prefix="mcts_gait_log_", suffix=".csv")
        _os.close(fd)
        settings = _copy.copy(settings)
        settings.log_path = temporary
    try:
        if gait_source is None:
            result = _core.run(robot, settings)
        else:
            result = _core._run_with_gait_source(robot, settings, gait_source)
        if log:
            result.log = read_log(settings.log_path)
        return result
    finally:
        if temporary is not None and _os.path.exists(temporary):
            _os.remove(temporary)
