#!/usr/bin/env bash
# World-step benchmark of the simulator (release build, single thread):
# the U-trap scenario with its 4 robots, with 8 rays (the simulator issue's
# target, measured before the scenarios got 24) and with its own 24, then
# robots x obstacles over the benchmark forests (sim/scenarios/bench/). Writes
# runs/bench_sim/results.jsonl and prints a Markdown table.
#   scripts/bench_sim.sh [SECONDS per point, default 2]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-2}
cmake --preset release > /dev/null
cmake --build --preset release --target swarm_sim_cli > /dev/null
sim=build/release/sim/swarm_sim
out=runs/bench_sim
mkdir -p "$out"
: > "$out/results.jsonl"
"$sim" bench --scenario sim/scenarios/u_trap.yaml --rays 8 --seconds "$seconds" | tee -a "$out/results.jsonl"
"$sim" bench --scenario sim/scenarios/u_trap.yaml --seconds "$seconds" | tee "$out/u_trap_own_rays.jsonl"
for obstacles in 10 100 1000; do
  for robots in 4 16 64 256; do
    "$sim" bench --scenario "sim/scenarios/bench/forest_${obstacles}.yaml" --robots "$robots" \
      --seconds "$seconds" | tee -a "$out/results.jsonl"
  done
done
python3 - "$out/results.jsonl" <<'PY'
import json, sys
rows = [json.loads(line) for line in open(sys.argv[1])]
u = rows[0]
own = json.loads(open(sys.argv[1].replace("results.jsonl", "u_trap_own_rays.jsonl")).read())
for r in (u, own):
    print(f"\nU-trap, {r['robots']} robots, {r['rays']} rays: {r['robot_steps_per_s']:,.0f} robot-steps/s")
print()
forest = rows[1:]
robots = sorted({r["robots"] for r in forest})
obstacles = sorted({r["static_obstacles"] for r in forest})
print("| robot-steps/s | " + " | ".join(f"{n} robots" for n in robots) + " |")
print("|---|" + "---:|" * len(robots))
for o in obstacles:
    cells = []
    for n in robots:
        r = next(x for x in forest if x["robots"] == n and x["static_obstacles"] == o)
        cells.append(f"{r['robot_steps_per_s'] / 1e6:.2f} M")
    print(f"| {o} obstacles | " + " | ".join(cells) + " |")
PY
