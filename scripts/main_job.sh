#!/usr/bin/env bash
# The product's main job on a fresh machine. Until the swarm runs end to end
# (hardware-in-the-loop issue), it is (1) the core's benchmark: XCS-GD
# learning the 6-bit multiplexer (N = 400, 10 seeds), and (2) the simulator:
# the non-learning baselines on the paper's five scenarios, with figures
# (runs/main_job/sim/<scenario>/), in the optimised `release` build. Each
# run's last stdout line is one JSON object; summary lines follow.
#   scripts/main_job.sh [extra xcs_bench flags]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-debian.sh --host
cmake --preset release > /dev/null
cmake --build --preset release --target xcs_bench swarm_sim_cli
out=runs/main_job
mkdir -p "$out/sim"
: > "$out/mux6.jsonl"
for seed in 1 2 3 4 5 6 7 8 9 10; do
  build/release/sim/xcs_bench mux --bits 6 --pop 400 --problems 5000 --seed "$seed" "$@" \
    | tail -n 1 | tee -a "$out/mux6.jsonl"
done
python3 - "$out/mux6.jsonl" <<'PY'
import json, statistics, sys
runs = [json.loads(line) for line in open(sys.argv[1])]
acc = [r["final_accuracy"] for r in runs]
rate = [r["explore_problems_per_s"] for r in runs]
print(json.dumps({"env": runs[0]["env"], "seeds": len(runs),
                  "median_final_accuracy": statistics.median(acc),
                  "min_final_accuracy": min(acc),
                  "median_explore_problems_per_s": statistics.median(rate),
                  "results": sys.argv[1]}))
PY

# The simulator: potential field and Bug2 on the paper's five scenarios,
# 20 episodes each, trajectories and convergence figures per scenario.
sim_out="$out/sim"
for scenario in static dynamic u_trap narrow_channel concave_narrow; do
  for controller in apf bug2; do
    build/release/sim/swarm_sim run --scenario "sim/scenarios/$scenario.yaml" \
      --controller "$controller" --episodes 20 --seed 1 --jobs 2 --no-progress --plot \
      --out "$sim_out/$scenario/$controller" 2> "$sim_out.log" | tail -n 1 \
      || { cat "$sim_out.log" >&2; exit 1; }
  done
  /usr/bin/python3 sim/tools/plot_run.py "$sim_out/$scenario/apf" \
    "$sim_out/$scenario/bug2" --out "$sim_out/$scenario" > /dev/null
done
echo "figures: $sim_out/<scenario>/{convergence,trajectories_*}.{png,svg}"
