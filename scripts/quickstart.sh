#!/usr/bin/env bash
# The README's two commands:
#   scripts/quickstart.sh demo   install what is missing, build, run the main demo
#   scripts/quickstart.sh test   install what is missing, check the C++ format
#                                (clang-format), build with -Werror, run the
#                                tests and build the API reference (fails on any
#                                Doxygen warning), then the tests again under
#                                ASan+UBSan and (threaded tests) ThreadSanitizer
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)

step() { printf '\n== %s\n' "$*"; }

build() {  # build PRESET
  step "configure + build ($1)"
  cmake --preset "$1" >/dev/null
  cmake --build --preset "$1" -j "$jobs"
}

case "${1:-}" in
  demo)
    scripts/install-deps.sh
    build release
    step "demo: the quadruped walks 5 s at 1.5 m/s on MCTS-planned gaits (ODE, fed its estimate)"
    ./build/release/apps/walk --robot examples/config/quadruped.ini --gait mcts --vx 1.5 --duration 5 \
      --out runs/quadruped
    /usr/bin/python3 tools/plot_gait.py runs/quadruped/log.csv -o runs/quadruped/gait.png
    /usr/bin/python3 tools/replay.py runs/quadruped/log.csv -o runs/quadruped/replay.html
    echo "open runs/quadruped/replay.html in a browser (file:// works: the page needs no network)"
    ;;
  test)
    scripts/install-deps.sh
    step "format (clang-format; a file it would change fails)"
    scripts/check-format.sh
    build release
    step "tests (release, -Werror)"
    ctest --preset release -j "$jobs"
    step "API reference (Doxygen, a warning fails)"
    cmake --build --preset release --target docs
    build asan
    step "tests (ASan + UBSan)"
    ctest --preset asan -j "$jobs"
    build tsan
    step "multi-threaded tests (ThreadSanitizer)"
    ctest --preset tsan -j "$jobs" -R 'Thread|Throwing|Allocation|Deadline'
    ;;
  *)
    echo "usage: $0 demo|test" >&2
    exit 2
    ;;
esac
