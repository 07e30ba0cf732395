"""The simulated closed loop from Python: the same run as `walk` (lockstep: equal to the digit), the log as arrays."""
import csv
import pathlib
import re
import subprocess

import numpy as np
import pytest

import mcts_gait as mg

WALL_CLOCK_COLUMNS = {"mpc_ms", "plan_ms", "tick_us"}  # the only columns a lockstep run does not repeat


def deterministic_part(summary):
    """The summary's figures a lockstep run repeats: all but its wall-clock times."""
    head = re.match(r"(distance .* falls \d+)", summary).group(1)
    tail = re.search(r"(late plans .*max leg extension [0-9.]+)", summary).group(1)
    return head + " ... " + tail


def g(x):
    """A double as C++'s ostream writes it by default (six significant digits, %g)."""
    return f"{x:g}"


def walk_lines(robot, r):
    """walk's lift-off and plans lines, from a RunResult."""
    lifts = " ".join(f"{leg.name} {r.lift_offs[i]}" for i, leg in enumerate(robot.legs))
    line = (f"lift-offs per leg: {lifts}  mean forward speed {g(r.mean_forward_speed)} m/s  mean yaw rate "
            f"{g(r.mean_yaw_rate)} rad/s  velocity RMS error {g(r.velocity_rms_error)} m/s  mean MPC cost {g(r.mean_mpc_cost)}  MPC failures {r.mpc_failures}  "
            f"plan failures {r.plan_failures}")
    solves = r.plan_solves
    plans = f"plans {len(solves)}  MPC solves per plan: median {g(float(np.median(solves)))}  max {g(solves.max())}"
    return line, plans


def without_wall_clock(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    keep = [i for i, h in enumerate(rows[0]) if h not in WALL_CLOCK_COLUMNS]
    return [[row[i] for i in keep] for row in rows]


@pytest.mark.parametrize("vx", [1.5])
def test_the_same_run_as_walk(tmp_path, config_dir, walk_executable, vx):
    """The issue's check: 5 s at 1.5 m/s on MCTS gaits, seed 1, from Python and from walk: the same figures and log."""
    ini = config_dir / "quadruped.ini"
    out = tmp_path / "walk"
    walk = subprocess.run([walk_executable, "--robot", str(ini), "--gait", "mcts", "--vx", str(vx), "--duration", "5",
                           "--seed", "1", "--state", "truth", "--out", str(out), "-q"], capture_output=True, text=True,
                          check=True)
    lines = walk.stdout.splitlines()

    robot = mg.RobotModel.from_file(str(ini))
    s = mg.RunSettings(duration=5.0, command=mg.VelocityCommand(vx=vx))
    s.gait.planner.search.seed = 1
    s.log_path = str(tmp_path / "python.csv")
    r = mg.run(robot, s)

    assert not r.fell
    assert deterministic_part(mg.summary_line(r)) == deterministic_part(lines[-1])
    line, plans = walk_lines(robot, r)
    assert line in lines, "\n".join(lines)
    assert plans in lines, "\n".join(lines)
    assert without_wall_clock(s.log_path) == without_wall_clock(out / "log.csv")


def test_the_log_as_numpy_arrays(quadruped):
    s = mg.RunSettings(duration=0.5, command=mg.VelocityCommand(vx=0.5))
    r = mg.run(quadruped, s, log=True)
    assert set(mg.log_columns(4)) == set(r.log)
    ticks = round(0.5 / s.sim.dt)
    for name in ("t", "x", "vx", "f0z", "q3k"):
        assert r.log[name].shape == (ticks,) and r.log[name].dtype == np.float64
    assert np.all(np.diff(r.log["t"]) > 0)
    # World frame, z up: the trunk stands near its nominal height; stance forces push up.
    assert abs(np.median(r.log["z"]) - quadruped.nominal_height) < 0.05
    assert np.median(r.log["f0z"] + r.log["f1z"] + r.log["f2z"] + r.log["f3z"]) == pytest.approx(quadruped.weight, rel=0.2)
    assert r.ticks == ticks and len(r.tick_times) == ticks
    assert all(isinstance(m, mg.ContactMode) for m in r.modes)
    assert not hasattr(s, "log")  # the settings were not changed: the temporary log was the run's own


def test_a_loaded_mjcf_robot_runs_in_mujoco(config_dir):
    if not mg.engine_available(mg.Engine.mujoco):
        pytest.skip("this build has no MuJoCo")
    loaded = mg.load_robot(str(config_dir / "mujoco_quadruped.ini"))
    assert loaded.mjcf.endswith(".xml")
    s = mg.RunSettings(duration=0.3)
    r = mg.run(loaded, s)
    assert not r.fell and r.ticks == 300
    assert s.sim.mjcf == "" and s.sim.engine == mg.Engine.ode  # the run's copy took the model, not the caller's settings


@pytest.mark.parametrize("python_source", [False, True])
def test_progress_reaches_python_stdout(quadruped, capsys, python_source):
    """progress=True writes its lines to sys.stdout (what a notebook shows), from a run with a C++ gait source
    and from one with a Python gait source alike; off, nothing is written."""
    class Stand(mg.GaitSource):
        def period(self):
            return 0.02

        def horizon(self):
            return 0.5

        def answers_at_once(self):
            return True

        def plan(self, request):
            return mg.ContactSchedule(dt=0.02, modes=[mg.ContactMode.all_stance(4)] * 25)

    s = mg.RunSettings(duration=1.0, progress=True, progress_every=0.5)
    s.gait.name = "stand"
    source = Stand() if python_source else None
    r = mg.run(quadruped, s, gait_source=source)
    assert not r.fell
    out = capsys.readouterr().out
    assert re.search(r"^t 0\.50 s .*\n^t 1\.00 s ", out, re.M), out
    s.progress = False
    mg.run(quadruped, s, gait_source=source)
    assert capsys.readouterr().out == ""
