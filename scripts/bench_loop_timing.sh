#!/usr/bin/env bash
# Control-loop wake-up latency of firmware_app itself (bench/firmware_bench:
# the program on a simulated CAN bus with a plant, a saved population of
# 2,000 classifiers, its loop statistics from --stats) against cyclictest
# (rt-tests), the machine's floor, in the same session: 100 Hz and 1000 Hz,
# SCHED_OTHER and SCHED_FIFO priority 80, one after the other (never two at
# once). Both lock memory (mlockall) and sleep with
# clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME). Then firmware_app's
# start-up with that population, 10 times. Writes runs/bench_loop_timing/
# (raw outputs, results.jsonl, table.md) and prints a Markdown table with the
# load average before each run.
#   scripts/bench_loop_timing.sh [--seconds S (default 60)] [--build DIR]
#     --build: a build tree with bench/firmware_bench and firmware_app/firmware_app;
#              default: a Release build in build/rel (made if missing)
# Run as root (or with CAP_SYS_NICE and CAP_IPC_LOCK) for the FIFO rows;
# without them firmware_app falls back to SCHED_OTHER and says so.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=60
build=""
while [ "$#" -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --seconds=*) seconds=${1#*=}; shift ;;
    --build) build=$2; shift 2 ;;
    --build=*) build=${1#*=}; shift ;;
    -h|--help) sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "bench_loop_timing.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "bench_loop_timing.sh: --seconds wants a whole number >= 1, not '$seconds'" >&2
  exit 2
fi
command -v cyclictest > /dev/null || { echo "bench_loop_timing.sh: cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }

if [ -z "$build" ]; then
  cmake -S . -B build/rel -G Ninja -DCMAKE_BUILD_TYPE=Release -DSWARM_WITH_DDS=OFF \
    -DSWARM_BUILD_TESTS=OFF > /dev/null
  ninja -C build/rel -j2 firmware_bench firmware_app > /dev/null
  build=build/rel
fi
bench=$build/bench/firmware_bench
firmware=$build/firmware_app/firmware_app

# rt-tests 2.x always uses clock_nanosleep and dropped -n; 1.x needs -n.
cyclic_sleep=()
cyclictest --help 2>&1 | grep -q -- '--nanosleep' && cyclic_sleep=(-n)
hist_us=100000  # cyclictest's histogram: 1 us bins up to 100 ms, as far as ours reaches

out=runs/bench_loop_timing
mkdir -p "$out"
: > "$out/runs.tsv"
load1() { cut -d' ' -f1 /proc/loadavg; }

echo "# $(date -u +%FT%TZ) $(uname -r), $(nproc) CPUs, ${seconds} s per run" | tee "$out/session.txt"
echo "# uptime before: $(uptime)" | tee -a "$out/session.txt"
for rate in 100 1000; do
  interval_us=$((1000000 / rate))
  for policy in other fifo; do
    ours=("$bench" --firmware "$firmware" --rate-hz "$rate" --seconds "$seconds")
    cyclic=(cyclictest -m "${cyclic_sleep[@]}" -t1 -i "$interval_us" -D "$seconds" -q -h "$hist_us")
    if [ "$policy" = fifo ]; then
      ours+=(--fifo 80)
      cyclic+=(-p 80)
    fi
    name="${rate}hz_${policy}"
    load=$(load1)
    echo "## $name: ours (load $load)" >&2
    "${ours[@]}" > "$out/ours_$name.json" 2> "$out/ours_$name.stderr"
    printf '%s\t%s\t%s\tours\t%s\n' "$rate" "$policy" "$load" "$out/ours_$name.json" >> "$out/runs.tsv"
    load=$(load1)
    echo "## $name: cyclictest (load $load)" >&2
    "${cyclic[@]}" > "$out/cyclictest_$name.txt" 2> "$out/cyclictest_$name.stderr"
    printf '%s\t%s\t%s\tcyclictest\t%s\n' "$rate" "$policy" "$load" "$out/cyclictest_$name.txt" >> "$out/runs.tsv"
  done
done
echo "## start-up with a saved population of 2000 classifiers, 10 starts (load $(load1))" >&2
"$bench" --firmware "$firmware" --starts 10 --population 2000 > "$out/startup.json"
echo "# uptime after: $(uptime)" | tee -a "$out/session.txt"

python3 - "$out" "$seconds" <<'PY'
import json, math, re, sys

out, seconds = sys.argv[1], int(sys.argv[2])

def cyclictest_result(path):
    """Summary and percentiles of a `cyclictest -q -h MAX` run (one thread).
    Its histogram bin i holds latencies in [i, i+1) us (it truncates to us),
    so a quantile is reported as the bin's upper edge i + 1, as ours is."""
    bins, summary = {}, {}
    for line in open(path):
        m = re.match(r"^(\d+)\s+(\d+)\s*$", line)
        if m:
            bins[int(m.group(1))] = int(m.group(2))
            continue
        m = re.match(r"^# (Total|Min Latencies|Avg Latencies|Max Latencies|Histogram Overflows):\s+(\d+)", line)
        if m:
            summary[m.group(1)] = int(m.group(2))
    overflows = summary.get("Histogram Overflows", 0)
    count = sum(bins.values()) + overflows
    def quantile(q):
        rank = max(1, math.ceil(q * count - 1e-9 * count))
        cumulative = 0
        for b in sorted(bins):
            cumulative += bins[b]
            if cumulative >= rank:
                return float(b + 1)
        return float(summary["Max Latencies"])  # in the overflow: the maximum
    return {
        "p50": quantile(0.50), "p99": quantile(0.99), "p999": quantile(0.999),
        "max": float(summary["Max Latencies"]), "mean": float(summary["Avg Latencies"]),
        "min": float(summary["Min Latencies"]), "steps": count, "overruns": None,
        "histogram_overflows": overflows,
    }

rows = []
for line in open(f"{out}/runs.tsv"):
    rate, policy, load, tool, path = line.rstrip("\n").split("\t")
    if tool == "ours":
        r = json.loads(open(path).read())
        lat = r["latency_us"]
        row = {k: lat[k] for k in ("p50", "p99", "p999", "max", "mean", "min")}
        row.update(steps=r["steps"], overruns=r["overruns"],
                   skipped_deadlines=r["skipped_deadlines"], granted=r["policy"],
                   memory_locked=r["memory_locked"], warnings=r["warnings"])
    else:
        row = cyclictest_result(path)
        # It skips missed periods silently; the shortfall against the nominal
        # count is roughly how many it missed (start and stop blur it a little).
        row["missed_periods_approx"] = max(0, int(rate) * seconds - row["steps"])
        row["granted"] = "SCHED_FIFO" if policy == "fifo" else "SCHED_OTHER"
    row.update(rate_hz=int(rate), policy=policy, tool=tool, load1=float(load), seconds=seconds)
    rows.append(row)

with open(f"{out}/results.jsonl", "w") as f:
    for row in rows:
        f.write(json.dumps(row) + "\n")

def fmt(v):
    return "n/a" if v is None else (f"{v:.0f}" if v >= 100 else f"{v:.1f}")

lines = [
    f"Wake-up latency, us ({seconds} s per run; p50/p99/p99.9: upper edge of 1 us bins; "
    "load: 1-min load average before the run)",
    "",
    "| rate | policy | tool | p50 | p99 | p99.9 | max | mean | steps | overruns | load |",
    "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
]
for r in rows:
    policy = "SCHED_FIFO 80" if r["policy"] == "fifo" else "SCHED_OTHER"
    if r["granted"] != ("SCHED_FIFO" if r["policy"] == "fifo" else "SCHED_OTHER"):
        policy += f" (got {r['granted']})"
    tool = "firmware_app" if r["tool"] == "ours" else "cyclictest"
    if r["overruns"] is None:
        overruns = f"n/a (~{r['missed_periods_approx']} missed)"
    else:
        overruns = f"{r['overruns']} ({r['skipped_deadlines']} skipped)"
    lines.append(
        f"| {r['rate_hz']} Hz | {policy} | {tool} | {fmt(r['p50'])} | {fmt(r['p99'])} | "
        f"{fmt(r['p999'])} | {fmt(r['max'])} | {fmt(r['mean'])} | {r['steps']} | {overruns} | "
        f"{r['load1']:.2f} |")
lines.append("")
lines.append("Overruns: steps that ended past the next deadline (deadlines skipped). cyclictest "
             "skips missed periods without counting them; ~missed = rate x seconds - its cycles.")
startup = json.loads(open(f"{out}/startup.json").read())
o, i = startup["spawn_to_first_motor_frame_s"], startup["main_to_first_step_s"]
lines.append("")
lines.append(f"Start-up with a saved population of {startup['population']} classifiers, "
             f"{startup['starts']} starts: spawn to the first motor frame on the bus median "
             f"{o['median']*1e3:.0f} ms (max {o['max']*1e3:.0f} ms); main() to the first control "
             f"step median {i['median']*1e3:.0f} ms (max {i['max']*1e3:.0f} ms).")
text = "\n".join(lines)
open(f"{out}/table.md", "w").write(text + "\n")
print()
print(text)
for r in rows:
    for w in r.get("warnings", []):
        print(f"warning ({r['rate_hz']} Hz {r['policy']}, {r['tool']}): {w}")
PY
