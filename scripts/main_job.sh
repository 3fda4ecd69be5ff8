#!/usr/bin/env bash
# The product's main job on a fresh machine: the swarm's firmware in the loop
# on the paper's U-trap scenario with 4 robots (issue 9), in the optimised
# `release` build.
#   1. A population trained in the simulator (swarm_sim run, XCS-GD, 300
#      episodes, seed 1): runs/main_job/train/.
#   2. The HIL run: 4 firmware_app processes, each on its own simulated CAN
#      bus, sharing rules and leader estimates over Fast DDS, lock-step on
#      the plant's SYNC frames, 50 learning episodes starting from that
#      population: runs/main_job/hil_u_trap/ (summary.json, episodes.csv,
#      trajectories.csv, convergence and trajectory figures, and in hil/ each
#      robot's config, log, loop statistics, population and candump log).
#   3. HIL against the simulator on the same trained population and seeds
#      (evaluation, 100 episodes, seed 11): the success rates, their
#      difference and HIL's speed against real time:
#      runs/main_job/hil_vs_sim.json (also the last line printed).
# About 5 minutes on 2 cores once built. Everything on DDS stays inside a
# private network namespace (scripts/in-private-netns.sh).
#   scripts/main_job.sh [--episodes N] [--out DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
episodes=50
out=runs/main_job
while [ "$#" -gt 0 ]; do
  case "$1" in
    --episodes) episodes=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "main_job.sh: unknown option '$1' (--episodes N, --out DIR)" >&2; exit 2 ;;
  esac
done
bash scripts/setup-debian.sh --host
cmake --preset release > /dev/null
cmake --build --preset release --target swarm_sim_cli firmware_app
sim=build/release/sim/swarm_sim
scenario=sim/scenarios/u_trap.yaml
mkdir -p "$out"

echo "== 1. training a population in the simulator ($out/train)"
"$sim" run --scenario "$scenario" --controller xcsgd --robots 4 --episodes 300 --seed 1 \
  --out "$out/train" --trace last --save-populations --no-progress | tail -n 1
population=$out/train/populations/seed1_robot0.swxcs

echo "== 2. HIL: 4 firmware_app processes on the U-trap, $episodes episodes ($out/hil_u_trap)"
rm -rf "$out/hil_u_trap"
scripts/in-private-netns.sh "$sim" hil --scenario "$scenario" --robots 4 --episodes "$episodes" \
  --seed 1 --load "$population" --trace first-last --plot --out "$out/hil_u_trap" --no-progress |
  tail -n 1 > "$out/hil_u_trap.json"
python3 - "$out/hil_u_trap" <<'PY'
import json, sys
d = json.load(open(sys.argv[1] + "/summary.json"))
h = d["hil"]
print(json.dumps({"run": sys.argv[1], "episodes": d["episodes"], "robots": d["robots"],
                  "success_rate": d["success_rate"],
                  "success_rate_last50": d["success_rate_last50"],
                  "mean_steps": d["mean_steps"],
                  "real_time_factor": round(h["real_time_factor"], 1),
                  "rules": h["rules_delivery"],
                  "figures": [sys.argv[1] + "/convergence.png", sys.argv[1] + "/trajectories.png"]}))
PY

echo "== 3. HIL against the simulator: the same population and seeds, evaluation"
"$sim" run --scenario "$scenario" --controller xcsgd --robots 4 --episodes 100 --seed 11 \
  --load "$population" --eval --trace none --out "$out/eval_sim" --no-progress > /dev/null
rm -rf "$out/eval_hil"
scripts/in-private-netns.sh "$sim" hil --scenario "$scenario" --robots 4 --episodes 100 --seed 11 \
  --load "$population" --eval --trace none --candump none --out "$out/eval_hil" --no-progress > /dev/null
python3 - "$out" <<'PY' | tee "$out/hil_vs_sim.json"
import json, sys
out = sys.argv[1]
sim = json.load(open(out + "/eval_sim/summary.json"))
hil = json.load(open(out + "/eval_hil/summary.json"))
difference = 100.0 * (hil["success_rate"] - sim["success_rate"])
print(json.dumps({"scenario": "u_trap", "robots": 4, "episodes": 100, "seed": 11,
                  "population": out + "/train/populations/seed1_robot0.swxcs",
                  "sim_success_rate": sim["success_rate"],
                  "hil_success_rate": hil["success_rate"],
                  "difference_pp": round(difference, 2),
                  "within_5_pp": abs(difference) <= 5.0,
                  "hil_real_time_factor": round(hil["hil"]["real_time_factor"], 1),
                  "at_least_20x": hil["hil"]["real_time_factor"] >= 20.0,
                  "hil_wall_s": round(hil["hil"]["wall_s"], 1)}))
PY
