"""The controller from Python: ticks from a Python loop, gait sources written in Python, failures and shutdown."""
import importlib.util
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import mcts_gait as mg

EXAMPLES = pathlib.Path(__file__).resolve().parent.parent / "examples"


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def lockstep():
    s = mg.ControllerSettings()
    s.timing.mode = mg.Timing.lockstep
    return s


def test_ticks_from_a_python_loop(quadruped):
    """The loop in Python: the simulator's truth in, the controller's torques out, a second of a trot."""
    sim = mg.Simulation(quadruped)
    with mg.Controller(quadruped, lockstep(), "trot") as c:
        c.set_command(mg.VelocityCommand(vx=0.3))
        for _ in range(1000):
            tau = c.update(sim.measure())
            assert tau.shape == (4, 3)
            sim.set_torques(tau)
            sim.step()
        st = c.status
        assert np.all(np.isfinite(tau)) and np.abs(tau).max() <= quadruped.max_joint_torque.max() + 1e-9
    assert not sim.fallen
    assert st.mpc_solves >= 45 and st.mpc_failures == 0 and not st.safe_stance
    assert st.forces.shape == (3, 6)
    assert sim.measure().body.velocity[0] > 0.05  # it walks forward (world x)
    with pytest.raises(RuntimeError, match="closed"):
        c.update(sim.measure())


def test_a_python_trot_walks(quadruped):
    Trot = load_example("python_trot").Trot
    s = mg.RunSettings(duration=2.0, command=mg.VelocityCommand(vx=0.5))
    r = mg.run(quadruped, s, gait_source=Trot(quadruped))
    assert not r.fell and r.plan_failures == 0
    assert min(r.lift_offs[:4]) >= 4
    assert r.mean_forward_speed == pytest.approx(0.5, abs=0.1)


class Failing(mg.GaitSource):
    """A trot for `good` questions, then a ValueError on every question."""

    def __init__(self, robot, good):
        self.trot = load_example("python_trot").Trot(robot)
        self.good, self.asked = good, 0

    def period(self):
        return self.trot.period()

    def horizon(self):
        return self.trot.horizon()

    def answers_at_once(self):
        return True

    def plan(self, request):
        self.asked += 1
        if self.asked > self.good:
            raise ValueError("the source's own error")
        return self.trot.plan(request)


def test_a_raising_source_is_the_documented_fallback_not_a_crash(quadruped):
    """The controller follows the rest of its last schedule, counts each failure and says why."""
    sim = mg.Simulation(quadruped)
    source = Failing(quadruped, good=10)
    events = []
    with mg.Controller(quadruped, lockstep(), source) as c:
        for _ in range(600):
            tau = c.update(sim.measure())
            if c.status.event:
                events.append(c.status.event)
            sim.set_torques(tau)
            sim.step()
        st = c.status
    assert source.asked > source.good
    assert st.plan_failures >= 1
    assert np.all(np.isfinite(tau))
    assert any("the source's own error" in e for e in events), events
    assert not sim.fallen


def test_a_source_that_returns_garbage_is_a_failure_too(quadruped):
    class Garbage(mg.GaitSource):
        def period(self):
            return 0.02

        def horizon(self):
            return 0.8

        def answers_at_once(self):
            return True

        def plan(self, request):
            return "not a schedule"

    r = mg.run(quadruped, mg.RunSettings(duration=0.3), gait_source=Garbage())
    assert r.plan_failures >= 1 and r.ticks == 300


def test_a_gait_that_is_not_a_source_is_refused(quadruped):
    with pytest.raises(TypeError, match="has no period"):
        mg.Controller(quadruped, lockstep(), object())
    with pytest.raises(mg.SettingsError) as err:
        mg.Controller(quadruped, lockstep(), "gallop")
    assert err.value.field == "GaitChoice::name"


def test_threads_with_a_python_source_shut_down_without_deadlock(tmp_path, config_dir):
    """Threaded timing: the plan thread calls a slow Python source under the GIL while Python ticks; closing, and
    dropping a controller mid-plan, return (run in a child with a timeout: a deadlock would hang it)."""
    script = tmp_path / "threads.py"
    script.write_text(textwrap.dedent(f"""
        import time
        import mcts_gait as mg

        robot = mg.RobotModel.from_file({str(config_dir / "quadruped.ini")!r})

        class Slow(mg.GaitSource):
            def __init__(self):
                self.asked = 0
            def period(self):
                return 0.1
            def horizon(self):
                return 1.0
            def plan(self, request):
                self.asked += 1
                assert request.state.position.shape == (3,)
                time.sleep(0.03)  # Python work on the plan thread, the GIL taken and released
                return mg.ContactSchedule(dt=0.02, modes=[mg.ContactMode.all_stance(4)] * 50)

        s = mg.ControllerSettings()
        s.timing.mode = mg.Timing.threaded
        for how in ("close", "drop"):
            sim = mg.Simulation(robot)
            source = Slow()
            c = mg.Controller(robot, s, source)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 0.5:
                sim.set_torques(c.update(sim.measure()))
                sim.step()
            if how == "close":
                c.close()
                c.close()  # idempotent
            else:
                del c  # collected mid-plan: its threads stop with the GIL released
            assert source.asked >= 2, source.asked
            print(how, "asked", source.asked)
        print("done")
    """))
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "done" in r.stdout
