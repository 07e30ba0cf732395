"""A robot's side of the controller from Python: sensor readings through the state estimator, drive commands
out, and the same closed loop as the simulator's own run, to the bit."""

import numpy as np
import pytest

import mcts_gait as mg


def walked(start, end):
    """The horizontal distance from start to end as RunResult.distance computes it (sqrt(dx^2 + dy^2))."""
    dx, dy = end.body.position[:2] - start.body.position[:2]
    return float(np.sqrt(dx * dx + dy * dy))


def lockstep(output=mg.DriveOutput.torque):
    s = mg.ControllerSettings(output=output)
    s.timing.mode = mg.Timing.lockstep
    return s


def run_settings(duration, vx, state, output=mg.DriveOutput.torque, estimator=mg.EstimatorFilter.complementary):
    s = mg.RunSettings(duration=duration, command=mg.VelocityCommand(vx=vx), controller=lockstep(output), state=state)
    s.gait.name = "trot"
    s.estimator.filter = estimator
    return s


def python_loop(robot, s):
    """What sim::run does, written in Python: Simulation, SimulatedSensors and Controller tick by tick."""
    sim = mg.Simulation(robot, s.sim)
    start = sim.measure()
    estimated = s.state == mg.StateSource.estimated
    with mg.Controller(robot, s.controller, s.gait) as c:
        c.set_command(s.command)
        if estimated:
            sensors = mg.SimulatedSensors(robot, s.sensors)
            est = mg.EstimatorSettings(**{f: getattr(s.estimator, f) for f in mg.EstimatorSettings.fields})
            est.imu = s.sensors.imu.mount
            c.use_estimator(est)
            c.reset_estimate(start.body, start.time)
        worst = 0.0
        for _ in range(round(s.duration / s.sim.dt)):
            truth = sim.measure()
            given = sensors.read(truth) if estimated else truth
            if s.controller.output == mg.DriveOutput.joint_pd:
                drives = c.update_drives(given)
                tau = drives.torques(truth.q[: robot.leg_count], truth.qdot[: robot.leg_count])
            else:
                tau = c.update(given)
            if estimated:
                worst = max(worst, float(np.abs(c.estimate.body.velocity[:2] - truth.body.velocity[:2]).max()))
            sim.set_torques(tau)
            sim.step()
            assert not sim.fallen, sim.fall_reason
        end = sim.measure()
    return walked(start, end), worst


@pytest.mark.parametrize("state,output,estimator", [
    (mg.StateSource.estimated, mg.DriveOutput.torque, mg.EstimatorFilter.complementary),
    (mg.StateSource.estimated, mg.DriveOutput.torque, mg.EstimatorFilter.invariant_ekf),
    (mg.StateSource.truth, mg.DriveOutput.joint_pd, mg.EstimatorFilter.complementary),
    (mg.StateSource.estimated, mg.DriveOutput.joint_pd, mg.EstimatorFilter.complementary)])
def test_the_python_loop_is_the_simulators_run(quadruped, state, output, estimator):
    """Fed the simulated sensors' readings (the estimator, with either filter, inside the tick) or the truth,
    torques or drive commands out: the Python loop walks exactly as mcts_gait.run does (lockstep: the same
    distance to the bit), and the estimate stays within 0.2 m/s of the true velocity."""
    s = run_settings(2.0, 0.5, state, output, estimator)
    expected = mg.run(quadruped, s)
    assert not expected.fell
    distance, worst = python_loop(quadruped, s)
    assert distance == expected.distance
    assert distance > 0.5
    if state == mg.StateSource.estimated:
        assert 0 < worst < 0.2


def test_drive_commands_have_the_robots_shape_and_law(quadruped):
    """Shapes (legs, 3); the drive law; a swinging leg held stiff to its target, a standing one only damped
    (its force is the feed-forward torque)."""
    sim = mg.Simulation(quadruped)
    swings = 0
    with mg.Controller(quadruped, lockstep(mg.DriveOutput.joint_pd), "trot") as c:
        c.set_command(mg.VelocityCommand(vx=0.3))
        for _ in range(400):
            m = sim.measure()
            d = c.update_drives(m)
            for a in (d.q_des, d.qd_des, d.kp, d.kd, d.tau_ff):
                assert a.shape == (4, 3) and np.all(np.isfinite(a))
            assert np.all(d.kp >= 0) and np.all(d.kd > 0)
            mode = c.status.mode
            for leg in range(4):
                if mode.stance(leg):
                    np.testing.assert_array_equal(d.kp[leg], 0.0)
                else:
                    assert np.all(d.kp[leg] > 0)
                    swings += 1
            q, qd = m.q[:4], m.qdot[:4]
            tau = d.torques(q, qd)
            np.testing.assert_allclose(tau, d.kp * (d.q_des - q) + d.kd * (d.qd_des - qd) + d.tau_ff, atol=1e-9)
            sim.set_torques(tau)
            sim.step()
        assert swings > 100 and not sim.fallen
        with pytest.raises(ValueError, match="shape"):
            d.torques(q[:, :2], qd)


def test_a_bad_imu_sample_is_a_named_fault_not_a_crash(quadruped):
    """A NaN gyro sample: the estimator says imu_not_finite and coasts; the torques stay finite."""
    sim = mg.Simulation(quadruped)
    sensors = mg.SimulatedSensors(quadruped)
    with mg.Controller(quadruped, lockstep(), "trot") as c:
        c.reset_estimate(sim.measure().body, 0.0)
        for k in range(200):
            r = sensors.read(sim.measure())
            if k == 150:
                r.imu.gyro[1] = float("nan")
            tau = c.update(r)
            assert np.all(np.isfinite(tau))
            if k == 150:
                assert c.estimator_status.fault == mg.EstimatorFault.imu_not_finite
            elif k > 150:
                assert c.estimator_status.fault == mg.EstimatorFault.none
            sim.set_torques(tau)
            sim.step()
        assert not sim.fallen
    with mg.Controller(quadruped, lockstep(), "trot") as c, pytest.raises(TypeError, match="Measurement or SensorReadings"):
        c.update("readings")


def test_readings_have_the_documented_shapes(quadruped):
    sensors = mg.SimulatedSensors(quadruped, mg.SensorSettings.ideal())
    sim = mg.Simulation(quadruped)
    r = sensors.read(sim.measure())
    assert r.joints.q.shape == (6, 3) and r.joints.qdot.shape == (6, 3)
    assert r.imu.gyro.shape == (3,) and r.imu.accel.shape == (3,) and r.imu.orientation.shape == (3, 3)
    # Standing still, ideal sensors: the accelerometer reads +g up (specific force), the encoders the true angles.
    np.testing.assert_allclose(r.imu.accel, [0, 0, quadruped.gravity], atol=1e-6)
    np.testing.assert_allclose(r.joints.q[:4], sim.measure().q[:4], atol=1e-12)


def test_an_estimator_written_in_python(quadruped):
    """A Python estimator that answers the truth makes the run the truth-fed one, to the bit; one that raises is
    the controller's fallback for a lost estimate (a warning with its text), not a crash."""
    s = run_settings(2.0, 0.5, mg.StateSource.truth)
    expected = mg.run(quadruped, s)
    sim = mg.Simulation(quadruped, s.sim)
    start = sim.measure()

    class Oracle:
        resets = 0

        def reset(self, initial, time):
            self.resets += 1

        truth = None

        def update(self, readings, scheduled):
            assert isinstance(scheduled, mg.ContactMode)
            return self.truth

    oracle = Oracle()
    sensors = mg.SimulatedSensors(quadruped)
    with mg.Controller(quadruped, s.controller, s.gait) as c:
        c.set_command(s.command)
        c.use_estimator(oracle)
        c.reset_estimate(start.body, 0.0)
        for _ in range(2000):
            oracle.truth = sim.measure()
            sim.set_torques(c.update(sensors.read(oracle.truth)))
            sim.step()
    assert oracle.resets == 1
    end = sim.measure()
    assert walked(start, end) == expected.distance

    class Broken:
        def reset(self, initial, time):
            pass

        def update(self, readings, scheduled):
            raise RuntimeError("IMU driver gone")

    sim = mg.Simulation(quadruped)
    with mg.Controller(quadruped, lockstep(), "trot") as c:
        c.use_estimator(Broken())
        with pytest.warns(RuntimeWarning, match="IMU driver gone"):
            tau = c.update(sensors.read(sim.measure()))
        assert np.all(np.isfinite(tau))
        assert c.status.estimator_fault == mg.EstimatorFault.lost
        assert c.status.event == "measurement not finite: zero torques"
        np.testing.assert_array_equal(tau, 0.0)
        with pytest.raises(TypeError, match="reset"):
            c.use_estimator(object())


def test_the_joint_map_round_trips_and_signs_the_torques(quadruped):
    """A robot whose joints come in another order, with flipped signs and zero offsets: its readings map to the
    library's angles and back exactly; torques and drive targets go out in its order and signs."""
    legs = [[tuple(x) for x in [[((3 * i + j) * 5) % 12, -1.0 if (i + j) % 2 else 1.0, 0.1 * j - 0.05 * i]
                                for j in range(3)]] for i in range(4)]
    jm = mg.JointMap(legs)
    assert jm.legs == 4 and jm.joints[1][2] == legs[1][2]
    rng = np.random.default_rng(3)
    q, qd = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    q_robot, qd_robot = jm.to_robot(q, qd)
    assert q_robot.shape == (12,)
    for i in range(4):
        for j in range(3):
            index, sign, offset = legs[i][j]
            assert q_robot[index] == pytest.approx(sign * q[i, j] + offset, abs=1e-15)
            assert qd_robot[index] == pytest.approx(sign * qd[i, j], abs=1e-15)
            assert jm.library_joint(index) == [i, j]
    q2, qd2 = jm.to_library(q_robot, qd_robot)
    np.testing.assert_allclose(q2, q, atol=1e-14)
    np.testing.assert_allclose(qd2, qd, atol=1e-14)
    tau = rng.normal(size=(4, 3))
    tau_robot = jm.torques_to_robot(tau)
    for i in range(4):
        for j in range(3):
            index, sign, _ = legs[i][j]
            assert tau_robot[index] == sign * tau[i, j]
    # The drives: the robot's PD law on its own readings gives sign x the library's torque.
    sim = mg.Simulation(quadruped)
    with mg.Controller(quadruped, lockstep(mg.DriveOutput.joint_pd), "trot") as c:
        m = sim.measure()
        d = c.update_drives(m)
    out = jm.drives_to_robot(d)
    qr, qdr = jm.to_robot(m.q[:4], m.qdot[:4])
    robot_tau = out["kp"] * (out["q_des"] - qr) + out["kd"] * (out["qd_des"] - qdr) + out["tau_ff"]
    np.testing.assert_allclose(robot_tau, jm.torques_to_robot(d.torques(m.q[:4], m.qdot[:4])), atol=1e-9)
    # A map that uses a robot joint twice is refused, naming the field.
    bad = [list(leg) for leg in legs]
    bad[0][0] = (legs[0][1][0], 1.0, 0.0)
    with pytest.raises(mg.SettingsError) as e:
        mg.JointMap(bad)
    assert "JointMap" in e.value.field
    assert quadruped.joint_map.legs == 4
