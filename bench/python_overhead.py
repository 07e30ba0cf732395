#!/usr/bin/env python3
"""What calling the library from Python costs: a tick, a plan and an MPC solve, from Python against C++.

    PYTHONPATH=build/release/python taskset -c 1 python3 bench/python_overhead.py --repetitions 5

ticks: both loops drive the same robot the same way: lockstep timing (the MPC
solve runs inside the tick that starts it, every 20th tick), a fixed trot (no
planner: the ticks are the controller's own), the controller fed the
simulator's truth, ODE, 2 s at 0.5 m/s.
  C++:    mcts_gait.run, which times each Controller::update in C++
          (RunResult.tick_times);
  Python: a Python loop over Simulation and Controller, timing each
          c.update(sim.measure()) call with time.perf_counter_ns (the call, the
          GIL's release and take, the torques' numpy array; the measurement
          is made before the clock starts).
plans: GaitPlanner.plan on seeded cases (standing, its velocity pushed by up
to 0.3 m/s, commands 0-2.5 m/s forward, the paper's horizon 6, no tree
reuse), each planned from Python by one planner (warmed by a first pass):
  C++:    the plan's own clock (PlanStats.time: steady_clock around
          GaitPlanner::plan_into, in C++);
  Python: time.perf_counter_ns around planner.plan(...) (the arguments'
          conversion, the GIL, the Plan copied out).
solves: Mpc.solve (the controller's 20 x 0.02 s) on the same cases with a
trot schedule; C++: MpcSolution.solve_time, Python: around mpc.solve(...).
Per repetition the p50/p99 of the ticks (the median of the plans and solves);
printed: the median over the repetitions of each, and the difference (the
overhead Python pays). Not Google Benchmark (this is Python); the statistics
are the same kind.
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


def cases(robot, count, seed):
    """(state, command) pairs: standing, the velocity pushed by up to 0.3 m/s, forward commands 0-2.5 m/s."""
    rng = mg.Rng(seed)
    out = []
    for k in range(count):
        state = mg.standing_state(robot)
        state.velocity[:2] = [0.6 * rng.random() - 0.3, 0.6 * rng.random() - 0.3]
        out.append((state, mg.VelocityCommand(vx=2.5 * k / max(1, count - 1))))
    return out


def plan_times(robot, count, seed):
    """(Python wall, C++ PlanStats.time, s, and the plan's cost) per case."""
    s = mg.PlannerSettings(reuse_tree=False)
    planner = mg.GaitPlanner(robot, s)
    clock = mg.SwingClock.standing(robot.leg_count)
    rows = []
    todo = cases(robot, count, seed)
    for state, command in todo:  # warm: the planner's tables grown, as Google Benchmark's loop has them
        planner.plan(state, clock, command)
    for state, command in todo:
        t0 = time.perf_counter_ns()
        plan = planner.plan(state, clock, command)
        rows.append(((time.perf_counter_ns() - t0) * 1e-9, plan.stats.time, plan.cost))
    return rows


def solve_times(robot, count, seed):
    """(Python wall, C++ MpcSolution.solve_time, s, and the solve's cost) per case."""
    mpc = mg.Mpc(robot)
    schedule = mg.FixedGait.named("trot", robot).schedule(0.0, mpc.settings.dt, mpc.settings.steps)
    rows = []
    for state, command in cases(robot, count, seed):
        ref = mg.make_reference(robot, state, command, mpc.settings.dt, mpc.settings.steps)
        mpc.solve(state, schedule, ref)  # warm
        t0 = time.perf_counter_ns()
        sol = mpc.solve(state, schedule, ref)
        rows.append(((time.perf_counter_ns() - t0) * 1e-9, sol.solve_time, sol.cost))
        assert sol.usable(), sol.message
    return rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--robot", default=str(HERE.parent / "examples" / "config" / "quadruped.ini"), help="robot config")
    p.add_argument("--repetitions", type=int, default=5, help="runs of each loop, alternating (default 5)")
    p.add_argument("--duration", type=float, default=2.0, help="simulated seconds a run (default 2)")
    p.add_argument("--vx", type=float, default=0.5, help="forward command, m/s (default 0.5)")
    p.add_argument("--what", default="ticks,plans,solves", help="which of ticks, plans, solves (default all)")
    p.add_argument("--cases", type=int, default=20, help="plan and solve cases (default 20)")
    p.add_argument("--seed", type=int, default=1, help="seed of the cases (default 1)")
    a = p.parse_args(argv)
    if a.repetitions < 1 or a.duration <= 0 or a.cases < 1:
        p.error("--repetitions and --cases must be >= 1 and --duration > 0")
    what = set(a.what.split(","))
    if not what or not what <= {"ticks", "plans", "solves"}:
        p.error("--what takes ticks, plans, solves (comma-separated)")
    robot = mg.RobotModel.from_file(a.robot)
    for name, f in (("plans", plan_times), ("solves", solve_times)):
        if name not in what:
            continue
        reps = []
        for k in range(a.repetitions):
            rows = f(robot, a.cases, a.seed)
            reps.append((statistics.median(r[0] for r in rows), statistics.median(r[1] for r in rows),
                         statistics.median(r[0] - r[1] for r in rows), statistics.mean(r[0] for r in rows),
                         statistics.mean(r[2] for r in rows)))
            print(f"{name} repetition {k + 1}/{a.repetitions}: Python median {reps[-1][0] * 1e3:.3f} ms", file=sys.stderr)
        py, cpp, diff, mean, cost = (statistics.median(r[i] for r in reps) for i in range(5))
        label = "GaitPlanner.plan (horizon 6)" if name == "plans" else "Mpc.solve (20 x 0.02 s, trot)"
        print(f"robot {robot.name}, {label}, {a.cases} cases, {a.repetitions} repetitions, medians:")
        print(f"  from Python {py * 1e3:8.3f} ms   in C++ {cpp * 1e3:8.3f} ms   overhead {diff * 1e6:.1f} us")
        print(f"  mean over the cases from Python {mean * 1e3:.3f} ms, mean cost {cost:.6f}"
              + ("  (mpc_bench's BM_PlanPythonCases plans the same cases from C++)" if name == "plans" else ""))
    if "ticks" not in what:
        return 0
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
