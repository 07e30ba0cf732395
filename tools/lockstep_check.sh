#!/usr/bin/env bash
# A refactor proves itself: runs a fixed list of lockstep cases with one
# build and writes what they produced, minus the wall-clock figures, into
# OUT (one file per case: the per-millisecond log and the summary).
#
#   tools/lockstep_check.sh BUILD_DIR OUT        # e.g. build/release runs/lockstep-before
#   diff -r runs/lockstep-before runs/lockstep-after && echo bit-identical
#   LOCKSTEP_ARGS="--trim-time 0" tools/lockstep_check.sh ...   # options added to every case
#   (walk's and experiments' both, split into words; not --state, which each case sets)
#
# Lockstep runs are deterministic for a seed: equal files mean the same
# states, forces, contacts, events and costs at every tick, to the log's
# six significant digits (and the summaries' own precision). The columns
# dropped are the wall-clock ones (mpc_ms, plan_ms, tick_us; experiments'
# plan_ms, mpc_ms, realtime, plan_p99_ms).
set -euo pipefail
if [ $# -ne 2 ] || [ "$1" = "--help" ] || [ "$1" = "-h" ]; then
  sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//'
  [ $# -eq 2 ] || exit 2
  exit 0
fi
build=$(cd "$1" && pwd)
out=$2
src=$(cd "$(dirname "$0")/.." && pwd)
cfg=$src/examples/config
mkdir -p "$out"
out=$(cd "$out" && pwd)
tmp=$(mktemp -d)
# walk: apps/walk in the build tree (examples/walk in builds older than apps/).
walk=$build/apps/walk
[ -x "$walk" ] || walk=$build/examples/walk
trap 'rm -rf "$tmp"' EXIT

# Keeps the columns whose header is not a wall-clock figure.
strip_columns() {  # CSV OUT COLUMN...
  local csv=$1 dst=$2
  shift 2
  python3 - "$csv" "$dst" "$@" <<'EOF'
import csv, sys
src, dst, drop = sys.argv[1], sys.argv[2], set(sys.argv[3:])
with open(src, newline="") as f, open(dst, "w", newline="") as g:
    r, w = csv.reader(f), csv.writer(g, lineterminator="\n")
    header = next(r)
    keep = [i for i, h in enumerate(header) if h not in drop]
    w.writerow([header[i] for i in keep])
    for row in r:
        w.writerow([row[i] if i < len(row) else "" for i in keep])
EOF
}

n=0
walk_case() {  # NAME ARGS...
  local name=$1
  shift
  n=$((n + 1))
  printf '%2d %-28s' "$n" "$name"
  local dir=$tmp/$name
  set +e
  # shellcheck disable=SC2086  # LOCKSTEP_ARGS: words
  # (--state: each case says what the controller is fed, whatever walk's default.)
  "$walk" --quiet --out "$dir" --state "${case_state:-truth}" "$@" ${LOCKSTEP_ARGS:-} > "$dir.stdout" 2>&1
  local rc=$?
  set -e
  {
    echo "exit $rc"
    # The summary without its wall-clock half (after '|'), and the lines before it.
    grep -E '^(fell|lift-offs|plans |event )' "$dir.stdout" | sed -E 's/  MPC solves per plan.*//' || true
    tail -n 1 "$dir.stdout" | sed -E 's/  \|  engine [a-z]+$//; s/  plan median.*\|/  |/; s/  \|  tick.*overruns [0-9]+//'
  } > "$out/$name.summary"
  strip_columns "$dir/log.csv" "$out/$name.log.csv" mpc_ms plan_ms tick_us
  tail -n 1 "$out/$name.summary"
}

experiment_case() {  # NAME EXPERIMENT CASE-ID [ARGS...]
  local name=$1 experiment=$2 id=$3
  shift 3
  n=$((n + 1))
  printf '%2d %-28s' "$n" "$name"
  # shellcheck disable=SC2086
  "$build/bench/experiments" run "$experiment" --case "$id" --csv "$tmp/$name.csv" --state truth "$@" ${LOCKSTEP_ARGS:-} \
    > "$tmp/$name.stdout" 2>&1
  # (and the columns a run fed its estimate fills, which a truth-fed case leaves at "truth" and 0)
  strip_columns "$tmp/$name.csv" "$out/$name.csv" plan_ms mpc_ms realtime plan_p99_ms state estimator est_velocity_rmse \
    est_height_rmse est_roll_rms est_pitch_rms est_drift_per_metre est_yaw_drift
  tail -n 1 "$out/$name.csv" | cut -c1-90
}

q=$cfg/quadruped.ini
for v in 0.5 1.5 2.5; do
  walk_case "quadruped-mcts-$v" --robot "$q" --gait mcts --vx "$v" --duration 4 --seed 1
  walk_case "quadruped-trot-$v" --robot "$q" --gait trot --vx "$v" --duration 4
done
walk_case quadruped-pace-1.0 --robot "$q" --gait pace --vx 1.0 --duration 3
walk_case quadruped-bound-1.0 --robot "$q" --gait bound --vx 1.0 --duration 3
walk_case quadruped-stand-push --robot "$q" --gait stand --vx 0 --duration 3 --push 1:0.2:0:80
walk_case tripod-mcts-0.5 --robot "$cfg/tripod.ini" --gait mcts --vx 0.5 --duration 4 --seed 2
walk_case tripod-trot-0.5 --robot "$cfg/tripod.ini" --gait trot --vx 0.5 --duration 3
walk_case hexapod-mcts-0.5 --robot "$cfg/hexapod.ini" --gait mcts --vx 0.5 --duration 3 --seed 1
walk_case small-quadruped-mcts-1.0 --robot "$cfg/small_quadruped.ini" --gait mcts --vx 1.0 --duration 3 --seed 1
walk_case large-quadruped-mcts-1.0 --robot "$cfg/large_quadruped.ini" --gait mcts --vx 1.0 --duration 3 --seed 1
walk_case urdf-quadruped-mcts-1.0 --robot "$cfg/quadruped_urdf.ini" --gait mcts --vx 1.0 --duration 3 --seed 1
walk_case omni-mcts --robot "$q" --gait mcts --vx 0.5 --vy 0.3 --yaw-rate 0.5 --duration 4 --seed 3
walk_case turn-in-place-mcts --robot "$q" --gait mcts --vx 0 --yaw-rate 1.0 --duration 3 --seed 1
walk_case push-mcts-0.5 --robot "$q" --gait mcts --vx 0.5 --duration 4 --push 2:0.2:20:150 --seed 1
walk_case treadmill-mcts --robot "$q" --gait mcts --vx 0 --treadmill-left 0.3 --treadmill-right 0.1 --duration 3 --seed 1
walk_case slippery-trot --robot "$q" --gait trot --vx 0.5 --slippery 0.5:3:-1:1 --slippery-friction 0.05 --duration 4
walk_case instant-mcts-1.0 --robot "$q" --gait mcts --vx 1.0 --timing instant --duration 3 --seed 1
walk_case latency-mcts-1.0 --robot "$q" --gait mcts --vx 1.0 --mpc-latency 30 --plan-latency 150 --duration 3 --seed 1
walk_case ceres-mcts-1.0 --robot "$q" --gait mcts --vx 1.0 --mpc-solver ceres --duration 2 --seed 1
case_state=estimated walk_case estimated-mcts-1.0 --robot "$q" --gait mcts --vx 1.0 --duration 3 --seed 1 --sensor-seed 1
walk_case command-surprise-mcts --robot "$q" --gait mcts --vx 1.0 --surprise command --duration 3 --seed 2
# MuJoCo: the generated model of the INI quadruped, and the MJCF quadruped as
# written (a build without MuJoCo records walk's refusal, the same each time).
walk_case mujoco-quadruped-mcts-0.5 --robot "$q" --engine mujoco --gait mcts --vx 0.5 --duration 3 --seed 1
walk_case mjcf-quadruped-trot-0.5 --robot "$cfg/mujoco_quadruped.ini" --gait trot --vx 0.5 --duration 3
experiment_case push-robustness-500 push-robustness 500
experiment_case push-robustness-4760 push-robustness 4760
experiment_case omnidirectional-772 omnidirectional 772 --seeds 20
echo "$n cases in $out"
