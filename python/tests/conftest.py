"""What the Python tests share: the shipped robot configs and the walk executable (ctest sets both)."""
import os
import pathlib

import pytest

HERE = pathlib.Path(__file__).resolve().parent
CONFIG_DIR = pathlib.Path(os.environ.get("MCTS_GAIT_CONFIG_DIR", HERE.parent.parent / "examples" / "config"))


@pytest.fixture
def config_dir():
    return CONFIG_DIR


@pytest.fixture
def quadruped():
    import mcts_gait as mg

    return mg.RobotModel.from_file(str(CONFIG_DIR / "quadruped.ini"))


@pytest.fixture
def walk_executable():
    path = os.environ.get("MCTS_GAIT_WALK", "")
    if not path:
        pytest.skip("the walk executable is not built (MCTS_GAIT_BUILD_EXAMPLES=OFF)")
    return path
