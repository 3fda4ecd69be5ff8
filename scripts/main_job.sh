#!/usr/bin/env bash
# The product's main job on a fresh machine. Until the swarm runs end to end
# (hardware-in-the-loop issue), it is the core's benchmark: XCS-GD learning
# the 6-bit multiplexer (N = 400, 10 seeds), in the optimised `release` build.
# Each run's last stdout line is one JSON object; a summary line follows.
#   scripts/main_job.sh [extra xcs_bench flags]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup-debian.sh --host
cmake --preset release > /dev/null
cmake --build --preset release --target xcs_bench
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
