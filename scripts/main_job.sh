#!/usr/bin/env bash
# The product's main job on a fresh machine. Until the swarm runs end to end
# (hardware-in-the-loop issue), it is (1) the core's benchmark: XCS-GD
# learning the 6-bit multiplexer (N = 400, 10 seeds), and (2) the paper's
# experiments with 3 seeds (scripts/paper_experiments.sh: XCS-GD, XCS, the
# strength LCS, Q-learning, APF and Bug2 on the five scenarios, with
# figures, in runs/main_job/paper/), in the optimised `release` build.
#   scripts/main_job.sh [extra xcs_bench flags]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-debian.sh --host
cmake --preset release > /dev/null
cmake --build --preset release --target xcs_bench swarm_sim_cli
out=runs/main_job
mkdir -p "$out"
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

# The paper's experiments (issue 5), 3 seeds: every learner and baseline on
# the five scenarios (comparison.md/.json and figures per scenario), sharing
# on and off with 4 robots, and a saved population evaluated; the tables'
# rows follow.
bash scripts/paper_experiments.sh --seeds 3 --out "$out/paper"
for scenario in static dynamic u_trap narrow_channel concave_narrow; do
  echo "== $scenario ($out/paper/$scenario/comparison.md)"
  grep '^| [a-z]' "$out/paper/$scenario/comparison.md" | grep -v '^| controller'
done
