#!/usr/bin/env bash
# The surprise detector on every robot: undisturbed 20 s walks on MCTS gaits
# (steady at 0.5, 1.5, 2.5 m/s, and a command drawn anew every 1.5 s), fed
# the truth and fed the estimate, and a 150 N push at 0.5 m/s; prints per
# run the surprises the detector started (per 10 s), the ticks it reported
# one, the planner's tree drops and falls. Lockstep: a run repeats exactly.
#
#   tools/surprise_table.sh BUILD_DIR [DURATION] [ROBOT.ini ...]   # default 20 s, every examples/config/*.ini
#
# The changing command draws forward speed in [-0.5, 1.5] m/s, sideways
# +-0.5 m/s and turning +-1 rad/s (the tripod: [0, 1.0], +-0.3, +-0.5, the
# speeds it walks on the truth).
set -euo pipefail
if [ $# -lt 1 ] || [ "$1" = "--help" ] || [ "$1" = "-h" ]; then
  sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'
  [ $# -ge 1 ] || exit 2
  exit 0
fi
build=$(cd "$1" && pwd)
duration=${2:-20}
shift $(( $# >= 2 ? 2 : 1 ))
src=$(cd "$(dirname "$0")/.." && pwd)
robots=("$@")
[ ${#robots[@]} -gt 0 ] || robots=("$src"/examples/config/*.ini)
printf '%-22s %-10s %-26s %s\n' robot state case "surprises (per 10 s), ticks, tree drops, fall"
for robot in "${robots[@]}"; do
  name=$(basename "$robot" .ini)
  range=-0.5:1.5:0.5:1.0
  [ "$name" = tripod ] && range=0:1.0:0.3:0.5
  for state in truth estimated; do
    for c in "steady 0.5|--vx 0.5" "steady 1.5|--vx 1.5" "steady 2.5|--vx 2.5" \
             "changing every 1.5 s|--vx 0.5 --command-every 1.5 --command-range $range" \
             "push 150 N at 0.5|--vx 0.5 --push 10:0.2:0:150"; do
      label=${c%%|*}
      args=${c#*|}
      # shellcheck disable=SC2086
      out=$("$build/apps/walk" --robot "$robot" --gait mcts --state "$state" --duration "$duration" --seed 1 -q $args 2>&1 || true)
      s=$(grep -E '^surprises' <<<"$out" | sed 's/^surprises //')
      f=$(grep -E '^fell' <<<"$out" | sed 's/^fell: //' || true)
      printf '%-22s %-10s %-26s %s%s\n' "$name" "$state" "$label" "$s" "${f:+  FELL: $f}"
    done
  done
done
