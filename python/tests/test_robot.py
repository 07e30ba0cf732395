"""Robot models from Python: configs, errors naming the key, frames and shapes."""
import numpy as np
import pytest

import mcts_gait as mg


def test_quadruped_from_its_ini(quadruped):
    r = quadruped
    assert r.leg_count == 4 and len(r.legs) == 4
    assert r.mass == pytest.approx(19.0)
    assert r.weight == pytest.approx(19.0 * r.gravity)
    assert r.inertia.shape == (3, 3)
    np.testing.assert_allclose(r.inertia, r.inertia.T)  # symmetric
    assert all(leg.hip.shape == (3,) for leg in r.legs)
    # Body frame: x forward, y left: the front-left hip is ahead and to the left.
    fl = next(leg for leg in r.legs if leg.name == "FL")
    assert fl.hip[0] > 0 and fl.hip[1] > 0
    t = r.gait_timing()
    assert t.tree_step == pytest.approx(0.1) and t.min_swing == pytest.approx(0.2)


def test_every_shipped_config_loads(config_dir):
    for ini in sorted(config_dir.glob("*.ini")):
        loaded = mg.load_robot(str(ini))
        assert 2 <= loaded.model.leg_count <= 6, ini.name
        assert loaded.model.mass > 0


def test_bad_config_raises_config_error_naming_the_key(quadruped, config_dir):
    text = (config_dir / "quadruped.ini").read_text()
    bad = text.replace("mass = 19", "mass = -3", 1)
    assert bad != text
    with pytest.raises(mg.ConfigError) as err:
        mg.RobotModel.from_string(bad, "mine.ini")
    assert err.value.key == "body.mass"
    assert "mine.ini" in str(err.value) and err.value.reason
    with pytest.raises(mg.ConfigError):
        mg.RobotModel.from_file("/nonexistent/robot.ini")


def test_contact_modes():
    m = mg.ContactMode.parse("1001")
    assert m.legs == 4 and m.stance(0) and not m.stance(1) and m.stance_count == 2
    assert str(m) == "1001" and m == mg.ContactMode(0b1001, 4)
    with pytest.raises(ValueError):
        mg.ContactMode(0b10000, 4)
    with pytest.raises(ValueError):
        mg.ContactMode.parse("10x1")
