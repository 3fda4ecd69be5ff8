#!/usr/bin/env bash
# Transport benchmark (bench/transport_bench.py): rule-sharing latency,
# delivered rules/s, loss and the sustained rate for N robot processes
# (swarm_test_robot, one SwarmNode each) on one DDS domain, against a
# 2-robot latency floor and N robots with rules off, measured in the same
# run; optionally resident memory over a long run. Runs inside a private
# network namespace (scripts/in-private-netns.sh), DDS domains 80..89.
#   scripts/bench_transport.sh [--robots 4,16] [--seconds 20]
#     [--rate RULES_PER_S_PER_ROBOT | --rate 10,50,100,200,500]
#     [--rss-minutes 0] [--out runs/bench_transport] [transport_bench.py flags]
#   scripts/bench_transport.sh --security-compare [--robots 4] [--rate 50] [--repeats 3]
#     DDS Security off vs on, same run (issue #10)
# Builds swarm_test_robot (Release) in $SWARM_BENCH_BUILD (default build/h),
# one compile job at a time (shared machine).
set -euo pipefail
cd "$(dirname "$0")/.."
build=${SWARM_BENCH_BUILD:-build/h}
if [ ! -f "$build/build.ninja" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DSWARM_WERROR=ON > /dev/null
fi
ninja -C "$build" -j1 swarm_test_robot > /dev/null
exec scripts/in-private-netns.sh /usr/bin/python3 bench/transport_bench.py \
  --robot-bin "$build/tests/transport/swarm_test_robot" \
  --profiles transport/profiles/swarm_profiles.xml "$@"
