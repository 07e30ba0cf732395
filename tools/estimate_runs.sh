#!/usr/bin/env bash
# Closed loop on the estimate: N seeds (planner and sensor noise) at each
# speed, MCTS, lockstep, data-sheet sensors; prints per speed the falls and
# the mean speed error and estimator velocity RMSE over the seeds.
#
#   tools/estimate_runs.sh BUILD_DIR [SEEDS] [DURATION] [ROBOT.ini] [SPEEDS...]
#   (defaults: 20 seeds, 6 s, examples/config/quadruped.ini, 0.5 1.0 1.5 2.0 2.5;
#   STATE=truth in the environment: the same runs fed the truth;
#   ESTIMATOR=invariant_ekf: the estimator's other filter)
set -euo pipefail
if [ $# -lt 1 ] || [ "$1" = "--help" ] || [ "$1" = "-h" ]; then
  sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'
  [ $# -ge 1 ] || exit 2
  exit 0
fi
build=$(cd "$1" && pwd)
seeds=${2:-20}
duration=${3:-6}
src=$(cd "$(dirname "$0")/.." && pwd)
robot=${4:-$src/examples/config/quadruped.ini}
shift $(( $# >= 4 ? 4 : $# ))
speeds=("$@")
[ ${#speeds[@]} -gt 0 ] || speeds=(0.5 1.0 1.5 2.0 2.5)
printf '%-6s %-6s %-6s %-18s %s\n' vx runs falls "mean speed error" "mean velocity RMSE"
for v in "${speeds[@]}"; do
  falls=0; se=0; rm=0
  for s in $(seq 1 "$seeds"); do
    out=$("$build/apps/walk" --robot "$robot" --gait mcts --state "${STATE:-estimated}" --estimator "${ESTIMATOR:-complementary}" --vx "$v" --duration "$duration" \
          --seed "$s" --sensor-seed "$s" -q 2>&1 || true)
    grep -q '^fell' <<<"$out" && falls=$((falls + 1))
    e=$(grep -oE 'speed error [0-9.]+' <<<"$out" | head -1 | awk '{print $3}' || true)
    r=$(grep -oE 'velocity RMSE [0-9.]+' <<<"$out" | head -1 | awk '{print $3}' || true)
    se=$(awk -v a="$se" -v b="${e:-0}" 'BEGIN{print a+b}')
    rm=$(awk -v a="$rm" -v b="${r:-0}" 'BEGIN{print a+b}')
  done
  printf '%-6s %-6s %-6s %-18s %s\n' "$v" "$seeds" "$falls" "$(awk -v a="$se" -v n="$seeds" 'BEGIN{printf "%.3f", a/n}')" \
    "$(awk -v a="$rm" -v n="$seeds" 'BEGIN{printf "%.3f", a/n}')"
done
