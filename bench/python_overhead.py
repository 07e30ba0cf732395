#!/usr/bin/env python3
"""What calling the library from Python costs: Controller.update per tick, from Python against C++.

    PYTHONPATH=build/release/python taskset -c 1 python3 bench/python_overhead.py --repetitions 5

Both loops drive the same robot the same way: lockstep timing (the MPC solve
runs inside the tick that starts it, every 20th tick), a fixed trot (no
planner: the ticks are the controller's own), the controller fed the
simulator's truth, ODE, 2 s at 0.5 m/s.
  C++:    mcts_gait.run, which times each Controller::update in C++
          (RunResult.tick_times);
  Python: a Python loop over Simulation and Controller, timing each
          c.update(sim.measure()) call with time.perf_counter_ns (the call, the
          GIL's release and take, the torques' numpy array; the measurement
          is made before the clock starts).
Per repetition the p50/p99 of the ticks; printed: the median over the
repetitions of each, and the difference (the overhead a tick pays). Not
Google Benchmark (this is Python); the statistics are the same kind.
"""
import argparse
import pathlib
import statistics
import sys
import time

import mcts_gait as mg

HERE = pathlib.Path(__file__).resolve().parent


def quantile(v, q):
    v = sorted(v)
    return v[min(len(v) - 1, int(q * len(v)))]


def settings():
    c = mg.ControllerSettings()
    c.timing.mode = mg.Timing.lockstep
    return c


def cpp_ticks(robot, duration, vx):
    s = mg.RunSettings(duration=duration, command=mg.VelocityCommand(vx=vx), controller=settings())
    s.gait.name = "trot"
    r = mg.run(robot, s)
    assert not r.fell, mg.summary_line(r)
    return list(r.tick_times)


def python_ticks(robot, duration, vx):
    sim = mg.Simulation(robot)
    ticks = []
    clock = time.perf_counter_ns
    with mg.Controller(robot, settings(), "trot") as c:
        c.set_command(mg.VelocityCommand(vx=vx))
        for _ in range(round(duration / 0.001)):
            m = sim.measure()
            t0 = clock()
            tau = c.update(m)
            ticks.append((clock() - t0) * 1e-9)
            sim.set_torques(tau)
            sim.step()
    assert not sim.fallen
    return ticks


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", default=str(HERE.parent / "examples" / "config" / "quadruped.ini"), help="robot config")
    p.add_argument("--repetitions", type=int, default=5, help="runs of each loop, alternating (default 5)")
    p.add_argument("--duration", type=float, default=2.0, help="simulated seconds a run (default 2)")
    p.add_argument("--vx", type=float, default=0.5, help="forward command, m/s (default 0.5)")
    a = p.parse_args(argv)
    if a.repetitions < 1 or a.duration <= 0:
        p.error("--repetitions must be >= 1 and --duration > 0")
    robot = mg.RobotModel.from_file(a.robot)
    rows = {"C++": [], "Python": []}
    for k in range(a.repetitions):
        for name, f in (("C++", cpp_ticks), ("Python", python_ticks)):
            t = f(robot, a.duration, a.vx)
            rows[name].append((quantile(t, 0.5), quantile(t, 0.99)))
        print(f"repetition {k + 1}/{a.repetitions}: C++ p50 {rows['C++'][-1][0] * 1e6:.1f} us, "
              f"Python p50 {rows['Python'][-1][0] * 1e6:.1f} us", file=sys.stderr)
    med = {n: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v)) for n, v in rows.items()}
    print(f"robot {robot.name}, trot, lockstep, truth, ODE, {a.duration} s at {a.vx} m/s, {a.repetitions} repetitions")
    for n, (p50, p99) in med.items():
        print(f"  Controller.update from {n:6s}: p50 {p50 * 1e6:7.1f} us  p99 {p99 * 1e6:7.1f} us")
    print(f"  overhead of a Python tick: p50 {(med['Python'][0] - med['C++'][0]) * 1e6:.1f} us")


if __name__ == "__main__":
    sys.exit(main())
