#!/usr/bin/env bash
# Installs the Debian packages mcts_gait builds with, skipping what is there.
# Idempotent; works as root, uses sudo otherwise. Usage: scripts/install-deps.sh
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev                                # linear algebra (include/legged)
  libboost-graph-dev libboost-program-options-dev  # Graphviz export; INI configs and --help
  libceres-dev                                 # the MPC's bounded least squares
  libode-dev                                   # the simulator of examples/
  libgtest-dev libgmock-dev                    # tests/
  libbenchmark-dev                             # bench/
  coinor-libbonmin-dev                         # bench/: the MIQP baseline (Bonmin, Ipopt, Cbc)
  python3-matplotlib                           # tools/ (plots of the CSVs)
  libjs-three                                  # tools/replay.py: three.js, inlined into the replay page
  chromium                                     # tests/tools/replay_test.py: the replay page in a real browser
  liburdfdom-dev                               # RobotModel::from_urdf (URDF import)
  clang-format                                 # scripts/check-format.sh (the tree's format; CI fails on a change)
  doxygen                                      # the API reference (cmake --build ... --target docs)
  python3-dev pybind11-dev python3-numpy python3-pytest  # the Python module (python/) and its tests
  libmujoco-dev libqhull-dev                   # the MuJoCo engine of sim/ (walk --engine mujoco);
                                               # MuJoCo's CMake package needs qhull's headers
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "install-deps: missing ${missing[*]} and not root, and no sudo to install them" >&2
  exit 1
fi

echo "install-deps: installing ${missing[*]}"
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
