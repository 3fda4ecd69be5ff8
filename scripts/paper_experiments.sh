#!/usr/bin/env bash
# The source paper's experiments (issue 5): on each of the five paper
# scenarios, every learner (xcsgd, xcs, lcs, qlearn) and the baselines (apf,
# bug2) on the same seeds, then XCS-GD with 4 robots with rule sharing on
# and off. Each `swarm_sim experiment` writes comparison.md/.json and the
# figures into runs/paper/<scenario>/ (and <scenario>_share4/); the last
# section is the evaluation of a saved XCS-GD population with new start
# jitter (seed 1001 on). Uses the optimised `release` build.
#   scripts/paper_experiments.sh [--seeds K] [--episodes E] [--jobs J] [scenario ...]
set -euo pipefail
cd "$(dirname "$0")/.."
seeds=10 episodes=300 jobs=2
scenarios=()
while (($#)); do
  case "$1" in
    --seeds) seeds=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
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
out=runs/paper
mkdir -p "$out"
for scenario in "${scenarios[@]}"; do
  file="sim/scenarios/$scenario.yaml"
  "$sim" experiment --scenario "$file" --controllers xcsgd,xcs,lcs,qlearn,apf,bug2 \
    --seeds "$seeds" --episodes "$episodes" --jobs "$jobs" --no-progress \
    --out "$out/$scenario" 2> "$out/$scenario.log"
  for share in on off; do
    "$sim" experiment --scenario "$file" --controllers xcsgd --robots 4 --share "$share" \
      --seeds "$seeds" --episodes "$episodes" --jobs "$jobs" --no-progress --no-plot \
      --out "$out/${scenario}_share4_$share" 2>> "$out/$scenario.log"
  done
  # Evaluation: the population of seed 1's robot 0 after training, every
  # robot starting from it, exploit only, new jitter (seeds 1001...).
  "$sim" run --scenario "$file" --controller xcsgd --seeds 1 --seed 1 \
    --save-populations --trace none --no-progress --episodes "$episodes" \
    --out "$out/${scenario}_train" > /dev/null 2>> "$out/$scenario.log"
  "$sim" run --scenario "$file" --controller xcsgd --load "$out/${scenario}_train/populations/seed1_robot0.swxcs" \
    --eval --episodes 50 --seeds "$seeds" --seed 1001 --jobs "$jobs" --trace none --no-progress \
    --out "$out/${scenario}_eval" 2>> "$out/$scenario.log" | tail -n 1
done
