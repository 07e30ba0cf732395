#!/usr/bin/env bash
# The README's two commands:
#   scripts/quickstart.sh demo   install what is missing, build, run the main demo
#   scripts/quickstart.sh test   install what is missing, build with -Werror, run the
#                                tests, then again under ASan+UBSan and (threaded
#                                tests) ThreadSanitizer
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
    step "demo: MCTS (UCB1 + negamax) plays Connect Four against a random player"
    ./build/release/examples/connect_four --iterations 2000 --seed 1
    ;;
  test)
    scripts/install-deps.sh
    build release
    step "tests (release, -Werror)"
    ctest --preset release -j "$jobs"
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
