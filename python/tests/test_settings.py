"""The settings from Python: keyword construction, the library's errors with the field named, array shapes."""
import copy

import numpy as np
import pytest

import mcts_gait as mg


def test_defaults_are_the_librarys():
    s = mg.RunSettings()
    assert s.controller.timing.mode == mg.Timing.lockstep  # a run's default: deterministic
    assert mg.ControllerSettings().timing.mode == mg.Timing.threaded  # the controller's own default
    assert s.gait.name == "mcts"
    assert s.gait.planner.horizon == 6 and s.gait.planner.search.rollouts_per_node == 9
    assert s.controller.mpc.steps == 20 and s.controller.mpc.dt == pytest.approx(0.02)
    assert mg.MpcSettings.rollout().steps == 6


def test_keywords_set_fields_and_unknown_ones_are_refused():
    s = mg.RunSettings(duration=2.5, command=mg.VelocityCommand(vx=1.0, yaw_rate=0.3))
    assert s.duration == 2.5 and s.command.vx == 1.0 and s.command.yaw_rate == 0.3 and s.command.vy == 0.0
    with pytest.raises(TypeError, match="no field 'speed'.*vx, vy, yaw_rate"):
        mg.VelocityCommand(speed=1.0)
    with pytest.raises(TypeError):
        mg.RunSettings(duration="long")
    assert "duration" in mg.RunSettings.fields
    assert repr(mg.VelocityCommand(vx=0.5)) == "VelocityCommand(vx=0.5, vy=0.0, yaw_rate=0.0)"


def test_nested_settings_are_changed_in_place():
    s = mg.RunSettings()
    s.gait.planner.horizon = 4
    s.controller.timing.mpc_latency = 0.01
    s.sim.model_error.com_offset[0] = 0.03  # an Eigen member is a view on the C++ value
    assert s.gait.planner.horizon == 4
    assert s.controller.timing.mpc_latency == 0.01
    assert s.sim.model_error.com_offset[0] == pytest.approx(0.03)
    c = copy.deepcopy(s)
    c.gait.planner.horizon = 7
    assert s.gait.planner.horizon == 4  # a copy is a C++ copy


def test_bad_values_raise_settings_error_naming_the_field():
    cases = [
        (mg.PlannerSettings(horizon=0), "PlannerSettings::horizon"),
        (mg.ControllerSettings(max_acceleration=float("nan")), "ControllerSettings::max_acceleration"),
        (mg.MpcSettings(steps=0), "MpcSettings::steps"),
        (mg.RunSettings(duration=-1.0), "RunSettings::duration"),
        (mg.GaitChoice(name="gallop"), "GaitChoice::name"),
    ]
    for settings, field in cases:
        with pytest.raises(mg.SettingsError) as err:
            settings.validate()
        assert err.value.field == field, str(err.value)
        assert field in str(err.value)
        assert isinstance(err.value, ValueError)


def test_a_run_with_a_bad_setting_raises_before_it_starts(quadruped):
    s = mg.RunSettings(duration=0.1)
    s.gait.planner.horizon = 11
    with pytest.raises(mg.SettingsError) as err:
        mg.run(quadruped, s)
    assert err.value.field == "PlannerSettings::horizon"
    s = mg.RunSettings(duration=0.1)
    s.sim.pushes = [mg.Push(start=0.05, duration=0.0, force=[10.0, 0.0, 0.0])]
    with pytest.raises(mg.SimError, match="push"):
        mg.run(quadruped, s)


def test_vectors_and_matrices_are_numpy_arrays_of_the_right_shape():
    w = mg.MpcWeights()
    assert w.position.shape == (3,) and w.foot_velocity.shape == (2,)
    assert mg.ImuMount().rotation.shape == (3, 3)
    np.testing.assert_array_equal(mg.ImuMount().rotation, np.eye(3))
    p = mg.Push(force=[0.0, 50.0, 0.0])
    assert p.force.shape == (3,) and p.force[1] == 50.0
    with pytest.raises(TypeError):
        mg.Push(force=[1.0, 2.0])  # a 3-vector, not 2
    b = mg.Budget(time_limit=0.05)
    assert b.time_limit == pytest.approx(0.05)


def test_variants_and_optionals():
    s = mg.MpcSettings()
    assert isinstance(s.solver, mg.ActiveSetSettings)
    s.solver = mg.CeresSettings(max_iterations=20)
    assert isinstance(s.solver, mg.CeresSettings) and s.solver.max_iterations == 20
    sim = mg.SimSettings()
    assert sim.treadmills is None
    sim.treadmills = mg.Treadmills(left_speed=0.5)
    assert sim.treadmills.left_speed == 0.5
    sim.treadmills = None
    assert sim.treadmills is None
