#!/usr/bin/env bash
# Compares two builds of swarm_test_robot with the transport benchmark
# (bench/transport_bench.py), alternating A and B in one run so that both
# see the same machine: per repeat, A then B, each with a 1 kHz robot loop
# (rules at 10 and 50/s per robot: latency and CPU) and with a 50 Hz loop
# (rules at 10/s: CPU). Inside a private network namespace.
#   scripts/bench_transport_ab.sh A_BIN B_BIN [--repeats 3] [--robots 4] [--seconds 10]
#     [--out runs/bench_transport_ab]
# Output: OUT/{a,b}_{1k,50}_N.log (the benchmark's JSON lines) and a table of
# the medians with the ratios B / A on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
usage() { echo "usage: $0 A_BIN B_BIN [--repeats N] [--robots N] [--seconds S] [--out DIR]" >&2; exit 2; }
[ $# -ge 2 ] || usage
a_bin=$1
b_bin=$2
shift 2
repeats=3 robots=4 seconds=10 out=runs/bench_transport_ab
while [ $# -gt 0 ]; do
  case $1 in
    --repeats) repeats=${2:?}; shift 2 ;;
    --robots) robots=${2:?}; shift 2 ;;
    --seconds) seconds=${2:?}; shift 2 ;;
    --out) out=${2:?}; shift 2 ;;
    *) usage ;;
  esac
done
for bin in "$a_bin" "$b_bin"; do
  [ -x "$bin" ] || { echo "$0: not an executable: $bin" >&2; exit 2; }
done
mkdir -p "$out"
bench() {  # SIDE BIN LOOP_TAG REPEAT FLAGS...
  local side=$1 bin=$2 tag=$3 rep=$4
  shift 4
  scripts/in-private-netns.sh /usr/bin/python3 bench/transport_bench.py --robot-bin "$bin" \
    --profiles transport/profiles/swarm_profiles.xml --robots "$robots" --seconds "$seconds" \
    --all-rates --out "$out/${side}_${tag}_$rep" "$@" > "$out/${side}_${tag}_$rep.log" 2>&1
}
for rep in $(seq 1 "$repeats"); do
  for side in a b; do
    bin=$a_bin
    [ $side = a ] || bin=$b_bin
    bench $side "$bin" 1k "$rep" --rate 10,50
    bench $side "$bin" 50 "$rep" --rate 10 --loop-hz 50
  done
done
/usr/bin/python3 - "$out" "$repeats" <<'PY'
import json, statistics, sys
out, repeats = sys.argv[1], int(sys.argv[2])
runs = {}
for side in "ab":
    for tag in ("1k", "50"):
        for rep in range(1, repeats + 1):
            for line in open(f"{out}/{side}_{tag}_{rep}.log"):
                if not line.startswith("{"):
                    continue
                d = json.loads(line)
                if "cpu_percent_of_one_core" not in d:
                    continue
                lat = d.get("latency_us") or {}
                runs.setdefault((tag, d["config"]), {}).setdefault(side, []).append(
                    (d["cpu_percent_of_one_core"], lat.get("p50"), lat.get("p99"), d.get("lost")))
def med(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None
def cell(a, b, scale=1.0, unit=""):
    if a is None or b is None:
        return ""
    return f"{a / scale:.2f} / {b / scale:.2f}{unit} ({b / a:.2f})"
print("| loop, config | p50 A / B (B/A) | p99 A / B (B/A) | CPU % A / B (B/A) | lost A, B |")
print("|---|---|---|---|---|")
for (tag, config), sides in sorted(runs.items()):
    a, b = sides.get("a", []), sides.get("b", [])
    m = lambda rows, i: med([r[i] for r in rows])
    latency = tag == "1k"  # at 50 Hz the loops' phases set the latency
    print(f"| {tag}, {config} | {cell(m(a, 1), m(b, 1), 1000, ' ms') if latency else ''} | "
          f"{cell(m(a, 2), m(b, 2), 1000, ' ms') if latency else ''} | {cell(m(a, 0), m(b, 0))} | "
          f"{sum(r[3] or 0 for r in a)}, {sum(r[3] or 0 for r in b)} |")
PY
