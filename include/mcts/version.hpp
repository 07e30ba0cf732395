// Library version, parsed by CMake for the package version file.
#pragma once

#define MCTS_GAIT_VERSION_MAJOR 0
#define MCTS_GAIT_VERSION_MINOR 1
#define MCTS_GAIT_VERSION_PATCH 0
