#!/usr/bin/env bash
# The source paper's experiments (issue 5): on each of the five paper
# scenarios, every learner (xcsgd, xcs, lcs, qlearn) and the baselines (apf,
# bug2) on the same seeds, XCS-GD steering by the goal's bearing instead of
# its map (<scenario>_goal/), then XCS-GD with 4 robots with rule sharing on
# and off. Each `swarm_sim experiment` writes comparison.md/.json and the
# figures into runs/paper/<scenario>/ (and <scenario>_share4_on|off/); the
# last part of each scenario evaluates a saved XCS-GD population (the best
# of the robots of training seed S, --train-seed, default 1, on validation
# seeds 2001-2003) in every robot, exploit only, on new start jitter (seeds
# 1001...): robot i's map starts from the map robot i saved in training
# (<scenario>_eval/), and again from an empty map (<scenario>_eval_nomap/).
# --movers on|off goes to every XCS-GD run (the mover tracker, default off),
# --stall-recovery on|off to the validation and evaluation runs (default
# on). Uses the `release` build.
#   scripts/paper_experiments.sh [--seeds K] [--episodes E] [--jobs J]
#                                [--movers on|off] [--stall-recovery on|off]
#                                [--train-seed S] [--evaluation-only]
#                                [--out DIR] [scenario ...]
set -euo pipefail
cd "$(dirname "$0")/.."
seeds=10 episodes=300 jobs=2 evaluation_only=0 out=runs/paper movers=off train_seed=1 stall_recovery=on
scenarios=()
while (($#)); do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --movers) movers=$2; shift 2 ;;
    --train-seed) train_seed=$2; shift 2 ;;
    --stall-recovery) stall_recovery=$2; shift 2 ;;
    --evaluation-only) evaluation_only=1; shift ;;
    --out) out=$2; shift 2 ;;
    -*) echo "paper_experiments.sh: unknown flag $1" >&2; exit 2 ;;
    *) scenarios+=("$1"); shift ;;
  esac
done
((${#scenarios[@]})) || scenarios=(static dynamic u_trap narrow_channel concave_narrow)
if [[ ! -x build/release/sim/swarm_sim ]]; then
  bash scripts/setup-debian.sh --host
  cmake --preset release > /dev/null
fi
cmake --build --preset release --target swarm_sim_cli > /dev/null
sim=build/release/sim/swarm_sim
mkdir -p "$out"
for scenario in "${scenarios[@]}"; do
  file="sim/scenarios/$scenario.yaml"
  if ((!evaluation_only)); then
  "$sim" experiment --scenario "$file" --controllers xcsgd,xcs,lcs,qlearn,apf,bug2 \
    --movers "$movers" --seeds "$seeds" --episodes "$episodes" --jobs "$jobs" --no-progress \
    --out "$out/$scenario" 2> "$out/$scenario.log"
  # The same learner steering by the goal's bearing (no map): the ablation.
  "$sim" experiment --scenario "$file" --controllers xcsgd --guidance goal --movers "$movers" \
    --seeds "$seeds" --episodes "$episodes" --jobs "$jobs" --no-progress --no-plot \
    --out "$out/${scenario}_goal" 2>> "$out/$scenario.log"
  for share in on off; do
    "$sim" experiment --scenario "$file" --controllers xcsgd --robots 4 --share "$share" \
      --movers "$movers" \
      --seeds "$seeds" --episodes "$episodes" --jobs "$jobs" --no-progress --no-plot \
      --out "$out/${scenario}_share4_$share" 2>> "$out/$scenario.log"
  done
  fi
  # Evaluation: train seed 1 saving every robot's population, pick the one
  # that does best on validation episodes (seeds 2001-2003), then test it
  # in every robot, exploit only, on new start jitter (seeds 1001...).
  "$sim" run --scenario "$file" --controller xcsgd --seeds 1 --seed "$train_seed" \
    --episodes "$episodes" \
    --movers "$movers" --save-populations --trace none --no-progress \
    --out "$out/${scenario}_train" > /dev/null 2>> "$out/$scenario.log"
  # Robot i's own map for robot i (another robot's map has robot i's goal,
  # where that robot waited, as an obstacle).
  maps=$(ls "$out/${scenario}_train"/populations/seed${train_seed}_robot*.swmap | sort -V | paste -sd, -)
  best="" best_rate=-1
  for population in "$out/${scenario}_train"/populations/seed${train_seed}_robot*.swxcs; do
    rate=$("$sim" run --scenario "$file" --controller xcsgd --load "$population" --eval \
      --load-map "$maps" --movers "$movers" --stall-recovery "$stall_recovery" \
      --episodes 20 --seeds 3 --seed 2001 --jobs "$jobs" --trace none --no-progress \
      --out "$out/${scenario}_validate" 2>> "$out/$scenario.log" | tail -n 1 |
      python3 -c 'import json, sys; print(json.load(sys.stdin)["success_without_contact_rate"])')
    echo "validation $scenario $(basename "$population"): $rate" >&2
    if python3 -c "import sys; sys.exit(0 if $rate > $best_rate else 1)"; then
      best=$population best_rate=$rate
    fi
  done
  "$sim" run --scenario "$file" --controller xcsgd --load "$best" --eval --episodes 50 \
    --load-map "$maps" --movers "$movers" --stall-recovery "$stall_recovery" \
    --seeds "$seeds" --seed 1001 --jobs "$jobs" --trace none --no-progress \
    --out "$out/${scenario}_eval" 2>> "$out/$scenario.log" | tail -n 1
  "$sim" run --scenario "$file" --controller xcsgd --load "$best" --eval --episodes 50 \
    --movers "$movers" --stall-recovery "$stall_recovery" \
    --seeds "$seeds" --seed 1001 --jobs "$jobs" --trace none --no-progress \
    --out "$out/${scenario}_eval_nomap" 2>> "$out/$scenario.log" | tail -n 1
done
