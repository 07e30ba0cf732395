"""The MPC, the references and the gait planner from Python: physical facts, shapes and frames, bad input."""
import math

import numpy as np
import pytest

import mcts_gait as mg



def all_stance(robot, n):
    return [mg.ContactMode.all_stance(robot.leg_count)] * n


def test_standing_mpc_carries_the_weight(quadruped):
    """All legs down, no command: at every step the feet push up the robot's weight, with no net sideways force."""
    mpc = mg.Mpc(quadruped)
    steps = mpc.settings.steps
    sol = mpc.solve(mg.standing_state(quadruped), all_stance(quadruped, steps), mg.VelocityCommand())
    assert sol.status == mg.MpcStatus.ok and sol.usable(), sol.message
    assert sol.forces.shape == (steps, quadruped.leg_count, 3)
    assert sol.positions.shape == (steps + 1, 3) and sol.velocities.shape == (steps + 1, 3)
    assert len(sol.states) == steps + 1 and len(sol.inputs) == steps and len(sol.modes) == steps
    total = sol.forces.sum(axis=1)  # (steps, 3), world
    np.testing.assert_allclose(total[:, 2], quadruped.weight, rtol=0.02)
    np.testing.assert_allclose(total[:, :2], 0.0, atol=0.02 * quadruped.weight)
    # It stays where it stands, at the nominal height.
    np.testing.assert_allclose(sol.positions[:, 2], quadruped.nominal_height, atol=0.01)
    # The per-step inputs agree with the stacked array: column i of BodyInput.forces is leg i.
    np.testing.assert_allclose(sol.inputs[3].forces[:, : quadruped.leg_count].T, sol.forces[3])


def test_swing_legs_carry_no_force(quadruped):
    """A leg in the air is given no force; the others carry the weight between them."""
    mpc = mg.Mpc(quadruped)
    trot = mg.FixedGait.named("trot", quadruped)
    schedule = trot.schedule(0.0, mpc.settings.dt, mpc.settings.steps)
    sol = mpc.solve(mg.standing_state(quadruped), schedule, mg.VelocityCommand(vx=0.5))
    assert sol.usable(), sol.message
    for k, mode in enumerate(schedule.modes):
        for leg in range(quadruped.leg_count):
            if not mode.stance(leg):
                np.testing.assert_array_equal(sol.forces[k, leg], 0.0)
    assert [str(m) for m in sol.modes] == [str(m) for m in schedule.modes]


def test_a_schedule_on_another_grid_is_sampled_at_each_step(quadruped):
    """A plan's schedule (0.1 s a mode) given to the 0.02 s MPC: step k solves for the mode at k x 0.02 s,
    the last mode held past the schedule's end; a schedule without a usable dt is refused."""
    plan = mg.GaitPlanner(quadruped).plan(mg.standing_state(quadruped), mg.SwingClock.standing(quadruped.leg_count),
                                          mg.VelocityCommand(vx=1.0))
    short = mg.ContactSchedule(dt=plan.schedule.dt, modes=plan.schedule.modes[:3])  # 0.3 s of a 0.4 s horizon
    mpc = mg.Mpc(quadruped)
    sol = mpc.solve(mg.standing_state(quadruped), short, mg.VelocityCommand(vx=1.0))
    dt = mpc.settings.dt
    expected = [short.modes[min(int(round(k * dt / short.dt, 9) // 1), 2)] for k in range(mpc.settings.steps)]
    assert [str(m) for m in sol.modes] == [str(m) for m in expected]
    assert str(sol.modes[-1]) == str(short.modes[-1])
    for bad in (0.0, float("nan"), -0.1):
        with pytest.raises(ValueError, match="dt"):
            mpc.solve(mg.standing_state(quadruped), mg.ContactSchedule(dt=bad, modes=short.modes), mg.VelocityCommand())
        with pytest.raises(ValueError, match="dt"):
            mg.ContactSchedule(dt=bad, modes=short.modes).at(0.0)


def test_command_is_in_the_heading_frame(quadruped):
    """Facing +y (yaw 90 degrees), a forward command moves the references and the prediction along world +y."""
    state = mg.standing_state(quadruped, yaw=math.pi / 2)
    ref = mg.make_reference(quadruped, state, mg.VelocityCommand(vx=0.5), dt=0.02, steps=20)
    assert len(ref.steps) == 21
    v = np.array([r.velocity for r in ref.steps])
    p = np.array([r.position for r in ref.steps])
    np.testing.assert_allclose(v[:, 0], 0.0, atol=1e-9)  # nothing along world x
    assert np.all(np.diff(v[:, 1]) >= -1e-12) and 0.3 < v[-1, 1] <= 0.5 + 1e-12  # towards 0.5 m/s along world y
    np.testing.assert_allclose(p[:, 0], p[0, 0], atol=1e-9)
    assert p[-1, 1] > p[0, 1] + 0.05
    mpc = mg.Mpc(quadruped)
    sol = mpc.solve(state, mg.FixedGait.named("trot", quadruped).schedule(0.0, 0.02, 20), ref)
    assert sol.usable(), sol.message
    assert sol.velocities[-1, 1] > 0.2 and abs(sol.velocities[-1, 0]) < 0.1


def test_the_mpc_answers_bad_numbers_with_a_status(quadruped):
    """A NaN state or a wrong count of modes is a status and a message, not an exception."""
    mpc = mg.Mpc(quadruped)
    bad = mg.standing_state(quadruped)
    bad.velocity[0] = float("nan")
    sol = mpc.solve(bad, all_stance(quadruped, mpc.settings.steps), mg.VelocityCommand())
    assert sol.status == mg.MpcStatus.invalid_input and not sol.usable() and sol.message
    short = mpc.solve(mg.standing_state(quadruped), all_stance(quadruped, 3), mg.VelocityCommand())
    assert short.status == mg.MpcStatus.invalid_input and short.message
    with pytest.raises(TypeError, match="reference"):
        mpc.solve(mg.standing_state(quadruped), all_stance(quadruped, 20), "forward")
    with pytest.raises(TypeError, match="modes"):
        mpc.solve(mg.standing_state(quadruped), [1, 2, 3], mg.VelocityCommand())


def test_bad_mpc_and_planner_settings_name_the_field(quadruped):
    with pytest.raises(mg.SettingsError) as e:
        mg.Mpc(quadruped, mg.MpcSettings(steps=0))
    assert "steps" in e.value.field
    with pytest.raises(mg.SettingsError) as e:
        mg.GaitPlanner(quadruped, mg.PlannerSettings(horizon=0))
    assert "horizon" in e.value.field
    with pytest.raises(ValueError, match="air_time"):
        mg.SwingClock(mg.ContactMode.parse("1111"), [0.1, 0, 0, 0])  # a leg in stance has no air time
    with pytest.raises(ValueError):
        mg.FixedGait.named("gallop-ish", quadruped)


def test_ceres_is_selectable_and_agrees_with_the_qp(quadruped):
    """The same problem on the Ceres solver: its cost is the exact QP's within 2 %."""
    state = mg.standing_state(quadruped)
    schedule = mg.FixedGait.named("trot", quadruped).schedule(0.0, 0.02, 20)
    qp = mg.Mpc(quadruped).solve(state, schedule, mg.VelocityCommand(vx=0.5))
    ceres = mg.Mpc(quadruped, mg.MpcSettings(solver=mg.CeresSettings())).solve(state, schedule, mg.VelocityCommand(vx=0.5))
    assert qp.status == mg.MpcStatus.ok and ceres.usable(), ceres.message
    assert ceres.cost == pytest.approx(qp.cost, rel=0.02)
    assert ceres.cost >= qp.cost * (1 - 1e-9)  # the QP's optimum is exact


def test_a_plan_keeps_the_planners_rules(quadruped):
    """A plan: horizon modes on the tree grid, at least two legs down, a lifted leg up for the minimum swing time,
    and the cost it reports is the cost of its schedule."""
    planner = mg.GaitPlanner(quadruped)
    s = planner.settings
    plan = planner.plan(mg.standing_state(quadruped), mg.SwingClock.standing(quadruped.leg_count), mg.VelocityCommand(vx=1.0))
    modes = plan.schedule.modes
    assert len(modes) == s.horizon and plan.schedule.dt == pytest.approx(s.dt)
    assert all(m.stance_count >= 2 for m in modes)
    swing_steps = round(s.min_swing_time / s.dt)
    for leg in range(quadruped.leg_count):
        down = [m.stance(leg) for m in modes]
        for k in range(1, len(down)):
            if down[k - 1] and not down[k]:  # lifted at k: stays up swing_steps steps (or to the horizon's end)
                assert not any(down[k:k + swing_steps]), f"leg {leg}: {''.join('1' if d else '0' for d in down)}"
    assert plan.stats.mpc_solves > 0 and plan.stats.time > 0 and plan.stats.stop
    assert any(m.stance_count < quadruped.leg_count for m in modes)  # at 1 m/s it steps
    # Its cost, solved afresh (no cache) by another planner asked the same question.
    fresh = mg.GaitPlanner(quadruped, mg.PlannerSettings(cache=False, budget=mg.Budget(max_iterations=1)))
    fresh.plan(mg.standing_state(quadruped), mg.SwingClock.standing(quadruped.leg_count), mg.VelocityCommand(vx=1.0))
    assert fresh.evaluate(modes) == pytest.approx(plan.cost, rel=1e-9)
    with pytest.raises(ValueError, match="modes"):
        fresh.evaluate(modes[:-1])
    with pytest.raises(ValueError, match="no plan yet"):
        mg.GaitPlanner(quadruped).evaluate(modes)


def test_standing_still_is_free_and_found(quadruped):
    """Asked for nothing from a standing start, the planner stands: every leg down and J = 0."""
    planner = mg.GaitPlanner(quadruped)
    plan = planner.plan(mg.standing_state(quadruped), mg.SwingClock.standing(quadruped.leg_count), mg.VelocityCommand())
    assert all(m.stance_count == quadruped.leg_count for m in plan.schedule.modes)
    assert plan.cost == pytest.approx(0.0, abs=1e-6)


def test_plans_are_deterministic(quadruped):
    """Two planners, the same question: the same schedule and cost to the last bit."""
    clock = mg.SwingClock(mg.ContactMode.parse("1001"), [0.0, 0.1, 0.1, 0.0])
    state = mg.standing_state(quadruped)
    state.velocity[:] = [0.8, 0.1, 0.0]
    a = mg.GaitPlanner(quadruped).plan(state, clock, mg.VelocityCommand(vx=1.0))
    b = mg.GaitPlanner(quadruped).plan(state, clock, mg.VelocityCommand(vx=1.0))
    assert [str(m) for m in a.schedule.modes] == [str(m) for m in b.schedule.modes]
    assert a.cost == b.cost
    # The legs that were in the air (0.1 s < 0.2 s) may not land at the first step.
    assert not a.schedule.modes[0].stance(1) and not a.schedule.modes[0].stance(2)


def test_a_time_limit_is_a_deadline_and_an_endless_one_none(quadruped):
    s = mg.PlannerSettings(budget=mg.Budget(max_iterations=20))
    x, clock, v = mg.standing_state(quadruped), mg.SwingClock.standing(quadruped.leg_count), mg.VelocityCommand(vx=1.0)
    for endless in (float("inf"), 1e10):
        p = mg.GaitPlanner(quadruped, s).plan(x, clock, v, time_limit=endless)
        assert p.stats.iterations == 20 and p.stats.stop != "time_limit"
    tight = mg.GaitPlanner(quadruped, s).plan(x, clock, v, time_limit=1e-6)
    assert tight.stats.stop == "time_limit" and tight.stats.iterations < 20
    assert len(tight.schedule.modes) == s.horizon  # completed: an answer all the same
    for bad in (-1.0, float("nan")):
        with pytest.raises(ValueError, match="time_limit"):
            mg.GaitPlanner(quadruped, s).plan(x, clock, v, time_limit=bad)


def test_every_robot_plans(config_dir):
    """Any leg count: each shipped robot plans a schedule of its own legs with its weight carried."""
    planned = set()
    for path in sorted(config_dir.glob("*.ini")):
        try:
            robot = mg.RobotModel.from_file(str(path))
        except mg.ConfigError:
            continue  # a config the model does not read (a simulator-only file)
        planned.add(robot.leg_count)
        plan = mg.GaitPlanner(robot).plan(mg.standing_state(robot), mg.SwingClock.standing(robot.leg_count),
                                          mg.VelocityCommand(vx=0.5))
        assert all(m.legs == robot.leg_count for m in plan.schedule.modes), path.name
        sol = mg.Mpc(robot).solve(mg.standing_state(robot), all_stance(robot, 20), mg.VelocityCommand())
        assert sol.forces.shape == (20, robot.leg_count, 3), path.name
        assert sol.usable(), (path.name, sol.message)
        # Newton in the prediction: the feet's total force is m (a + g), a the predicted CoM acceleration.
        acc = np.diff(sol.velocities, axis=0) / mg.Mpc(robot).settings.dt
        np.testing.assert_allclose(sol.forces.sum(axis=1) / robot.mass - [0.0, 0.0, robot.gravity], acc, atol=1e-9,
                                   err_msg=path.name)
        # Standing, the weight is carried: the mean lift over the horizon is m g within 3 %.
        assert sol.forces.sum(axis=1)[:, 2].mean() == pytest.approx(robot.weight, rel=0.03), path.name
    assert planned >= {3, 4, 6}, planned  # the tripod, the quadrupeds and the hexapod all planned
