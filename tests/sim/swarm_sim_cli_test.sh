#!/usr/bin/env bash
# swarm_sim end to end: the run folder's files and summary line; same seed
# gives byte-identical episodes.csv and trajectories.csv (also with --jobs 2
# against --jobs 1), another seed differs; bench prints its JSON line; bad
# flags and scenario files exit with code 2 and name what is wrong.
#   swarm_sim_cli_test.sh SWARM_SIM SCENARIOS_DIR
set -u
sim=$1
scenarios=$2
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init

run() {  # run OUT_DIR SEED EXTRA_FLAGS...
  local out=$1
  local seed=$2
  shift 2
  "$sim" run --scenario "$scenarios/u_trap.yaml" --controller bug2 --episodes 4 --seed "$seed" \
    --step-limit 300 --out "$tmp/$out" --no-progress "$@" > "$tmp/$out.stdout" 2> "$tmp/$out.stderr"
}

run a 5 || fail "run a exited $?: $(cat "$tmp/a.stderr")"
run b 5 || fail "run b exited $?"
run c 5 --jobs 2 || fail "run c exited $?"
run d 6 || fail "run d exited $?"
for f in episodes.csv trajectories.csv summary.json scenario.json; do
  [ -s "$tmp/a/$f" ] || fail "run a wrote no $f"
done
head -n 1 "$tmp/a/episodes.csv" | grep -qx 'episode,robot,steps,reached,collisions,path_length,seed,shortest_path' ||
  fail "episodes.csv header: $(head -n 1 "$tmp/a/episodes.csv")"
head -n 1 "$tmp/a/trajectories.csv" | grep -qx 'episode,t,robot,x,y,theta,seed' ||
  fail "trajectories.csv header: $(head -n 1 "$tmp/a/trajectories.csv")"
[ "$(wc -l < "$tmp/a/episodes.csv")" -eq 17 ] || fail "episodes.csv has $(wc -l < "$tmp/a/episodes.csv") lines, want 1 + 4 x 4"
for f in episodes.csv trajectories.csv; do
  cmp -s "$tmp/a/$f" "$tmp/b/$f" || fail "same seed, different $f"
  cmp -s "$tmp/a/$f" "$tmp/c/$f" || fail "--jobs 2 changed $f"
done
cmp -s "$tmp/a/trajectories.csv" "$tmp/d/trajectories.csv" && fail "seed 6 gave seed 5's trajectories"
/usr/bin/python3 - "$tmp/a.stdout" "$tmp/a/summary.json" <<'PY' || fail "summary line"
import json, sys
line = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])
saved = json.load(open(sys.argv[2]))
for key in ("scenario", "controller", "episodes", "robots", "success_rate",
            "success_rate_last50", "mean_steps", "collisions"):
    assert key in line, key
assert line["scenario"] == "u_trap" and line["controller"] == "bug2", line
assert line["episodes"] == 4 and line["robots"] == 4, line
assert 0.0 <= line["success_rate"] <= 1.0
assert line["success_rate"] == saved["success_rate"]
PY
# --plot: the figures beside the data, the summary still the last line.
run e 5 --plot || fail "run e --plot exited $?: $(tail -n 3 "$tmp/e.stderr")"
for f in trajectories.png trajectories.svg convergence.png convergence.svg; do
  [ -s "$tmp/e/$f" ] || fail "--plot wrote no $f"
done
tail -n 1 "$tmp/e.stdout" | /usr/bin/python3 -c 'import json, sys; json.loads(sys.stdin.read())' ||
  fail "--plot: last stdout line is not the summary"
[ "$failures" -eq 0 ] && echo "ok: run files, summary line, same seed byte-identical (jobs 1 and 2), other seed differs"

"$sim" bench --scenario "$scenarios/u_trap.yaml" --seconds 0.2 > "$tmp/bench.stdout" ||
  fail "bench exited $?"
/usr/bin/python3 - "$tmp/bench.stdout" <<'PY' || fail "bench line: $(cat "$tmp/bench.stdout")"
import json, sys
line = json.loads(open(sys.argv[1]).read().strip().splitlines()[-1])
assert line["robots"] == 4 and line["rays"] == 24 and line["obstacles"] == 4, line
assert line["robot_steps_per_s"] > 0, line
PY

# expect_bad_input "FRAGMENT" ARGS...: swarm_sim ARGS exits 2 with FRAGMENT on stderr.
expect_bad_input() { expect_exit_saying bad 2 "$1" "$sim" "${@:2}"; }
printf 'arena: {width: 10, height: 5}\nstep_limit: 100\nrobots:\n  - {start: [1, 1, 0], goal: [8, 4]}\n  - {start: [1, 1.2, 0], goal: [8, 4]}\n' > "$tmp/overlap.yaml"
printf 'arena: {width: 10, height: 5}\nstep_limit: 100\nrobots:\n  - {start: [1, 1, 0], goal: [8, 4], sped: 2}\n' > "$tmp/typo.yaml"
printf 'arena: {width: 10, height: 5\n' > "$tmp/syntax.yaml"
expect_bad_input "overlap.yaml:5:" run --scenario "$tmp/overlap.yaml" --controller bug2 --out "$tmp/x"
expect_bad_input "typo.yaml:4: robot 1: unknown key 'sped'" run --scenario "$tmp/typo.yaml" --controller bug2 --out "$tmp/x"
expect_bad_input "syntax.yaml:" run --scenario "$tmp/syntax.yaml" --controller bug2 --out "$tmp/x"
expect_bad_input "missing.yaml:0: cannot open" run --scenario "$tmp/missing.yaml" --controller bug2 --out "$tmp/x"
expect_bad_input "unknown controller 'nope'" run --scenario "$scenarios/u_trap.yaml" --controller nope --out "$tmp/x"
expect_bad_input "--episodes" run --scenario "$scenarios/u_trap.yaml" --controller bug2 --episodes 0 --out "$tmp/x"
expect_bad_input "--robots" run --scenario "$scenarios/u_trap.yaml" --controller bug2 --robots 300 --out "$tmp/x"
expect_bad_input "--trace" run --scenario "$scenarios/u_trap.yaml" --controller bug2 --trace some --out "$tmp/x"
expect_bad_input "no free start" run --scenario "$scenarios/u_trap.yaml" --controller bug2 --robots 250 --out "$tmp/x"
expect_bad_input "--out" run --scenario "$scenarios/u_trap.yaml" --controller bug2

# A learning controller: save its populations, load one, evaluate.
"$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 3 --step-limit 200 \
  --save-populations --out "$tmp/learn" --no-progress > /dev/null 2> "$tmp/learn.err" ||
  fail "xcsgd run exited $?: $(cat "$tmp/learn.err")"
[ -s "$tmp/learn/populations/seed1_robot0.swxcs" ] || fail "--save-populations wrote no population"
"$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 2 --step-limit 200 \
  --load "$tmp/learn/populations/seed1_robot0.swxcs" --eval --out "$tmp/eval" --no-progress \
  > "$tmp/eval.out" 2> "$tmp/eval.err" || fail "--load --eval exited $?: $(cat "$tmp/eval.err")"
tail -n 1 "$tmp/eval.out" | grep -q '"evaluation":true' || fail "--eval not in the summary"
expect_bad_input "not a population file" run --scenario "$scenarios/static.yaml" --controller xcsgd --load "$scenarios/static.yaml" --out "$tmp/x"
expect_bad_input "does not learn" run --scenario "$scenarios/static.yaml" --controller bug2 --load "$tmp/learn/populations/seed1_robot0.swxcs" --out "$tmp/x"
expect_bad_input "--eval needs a learning controller" run --scenario "$scenarios/static.yaml" --controller apf --eval --out "$tmp/x"

# The robots' maps are saved beside their populations; an evaluation can
# start every robot from one (--load-map), and the summary names it.
[ -s "$tmp/learn/populations/seed1_robot0.swmap" ] || fail "--save-populations wrote no map"
map="$tmp/learn/populations/seed1_robot0.swmap"
"$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 2 --step-limit 200 \
  --load "$tmp/learn/populations/seed1_robot0.swxcs" --load-map "$map" --eval \
  --out "$tmp/eval_map" --no-progress > "$tmp/eval_map.out" 2> "$tmp/eval_map.err" ||
  fail "--load-map exited $?: $(cat "$tmp/eval_map.err")"
tail -n 1 "$tmp/eval_map.out" | grep -qF "\"loaded_map\":\"$map\"" || fail "--load-map not in the summary"
tail -n 1 "$tmp/eval.out" | grep -qF '"loaded_map":""' || fail "no loaded_map in a summary without --load-map"
expect_bad_input "not a map file (bad magic)" run --scenario "$scenarios/static.yaml" --controller xcsgd --load-map "$tmp/learn/populations/seed1_robot0.swxcs" --out "$tmp/x"
head -c 100 "$map" > "$tmp/short.swmap"
expect_bad_input "short.swmap: truncated" run --scenario "$scenarios/static.yaml" --controller xcsgd --load-map "$tmp/short.swmap" --out "$tmp/x"
expect_bad_input "cannot read the file" run --scenario "$scenarios/static.yaml" --controller xcsgd --load-map "$tmp/none.swmap" --out "$tmp/x"
expect_bad_input "controller 'bug2' keeps no map" run --scenario "$scenarios/static.yaml" --controller bug2 --load-map "$map" --out "$tmp/x"
# One map a robot: robot i's own.
maps="$tmp/learn/populations/seed1_robot0.swmap,$tmp/learn/populations/seed1_robot1.swmap,$tmp/learn/populations/seed1_robot2.swmap"
"$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 1 --step-limit 100 \
  --load-map "$maps" --eval --load "$tmp/learn/populations/seed1_robot0.swxcs" \
  --out "$tmp/eval_maps" --no-progress > /dev/null 2> "$tmp/eval_maps.err" ||
  fail "--load-map with one map a robot exited $?: $(cat "$tmp/eval_maps.err")"
expect_bad_input "2 maps for 3 robots" run --scenario "$scenarios/static.yaml" --controller xcsgd --load-map "$map,$map" --out "$tmp/x"
expect_bad_input "empty name in the list" run --scenario "$scenarios/static.yaml" --controller xcsgd --load-map "$map," --out "$tmp/x"
# A map a robot's first episode would drop is refused, not run as an empty map.
sed 's/radius: 0.2,/radius: 0.25,/' "$scenarios/static.yaml" > "$tmp/static_r25.yaml"
expect_bad_input "robot 0 (seed 1): the map is for a robot of radius 0.200 m, this one's is 0.250 m" run --scenario "$tmp/static_r25.yaml" --controller xcsgd --load-map "$map" --out "$tmp/x"
sed 's/width: 10.0, height: 10.0/width: 30.0, height: 30.0/; s/goal: \[9.0, 9.0\]/goal: [25.0, 25.0]/' "$scenarios/static.yaml" > "$tmp/static_far.yaml"
expect_bad_input "robot 0 (seed 1): the robot's goal (25.00, 25.00) is not on the map" run --scenario "$tmp/static_far.yaml" --controller xcsgd --load-map "$map" --out "$tmp/x"
expect_bad_input "--guidance goal steers without a map" run --scenario "$scenarios/static.yaml" --controller xcsgd --guidance goal --load-map "$map" --out "$tmp/x"
# Robot i gets the i-th map: given in reverse, each robot's map after one
# short episode keeps the geometry (header bytes 16-47) of the map it got.
rmaps="$tmp/learn/populations/seed1_robot2.swmap,$tmp/learn/populations/seed1_robot1.swmap,$tmp/learn/populations/seed1_robot0.swmap"
"$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 1 --step-limit 20 \
  --load-map "$rmaps" --save-populations --out "$tmp/eval_rmaps" --no-progress > /dev/null 2> "$tmp/eval_rmaps.err" ||
  fail "--load-map in reverse exited $?: $(cat "$tmp/eval_rmaps.err")"
for i in 0 1 2; do
  given="$tmp/learn/populations/seed1_robot$((2 - i)).swmap"
  cmp -s <(head -c 48 "$given" | tail -c 32) <(head -c 48 "$tmp/eval_rmaps/populations/seed1_robot$i.swmap" | tail -c 32) ||
    fail "robot $i did not start from the map given for it ($given)"
done
cmp -s <(head -c 48 "$tmp/learn/populations/seed1_robot0.swmap" | tail -c 32) \
  <(head -c 48 "$tmp/learn/populations/seed1_robot2.swmap" | tail -c 32) &&
  fail "robots 0 and 2 have maps of the same geometry: the check above proves nothing"

# --guidance: the learners steer by their own map (default) or the goal's
# bearing; the summary says which.
tail -n 1 "$tmp/eval.out" | grep -q '"guidance":"map"' || fail "guidance map not in the summary"
"$sim" run --scenario "$scenarios/u_trap.yaml" --controller xcsgd --episodes 2 --step-limit 300 \
  --guidance goal --out "$tmp/goal" --no-progress > "$tmp/goal.out" 2> "$tmp/goal.err" ||
  fail "--guidance goal exited $?: $(cat "$tmp/goal.err")"
tail -n 1 "$tmp/goal.out" | grep -q '"guidance":"goal"' || fail "--guidance goal not in the summary"
expect_bad_input "--guidance" run --scenario "$scenarios/static.yaml" --controller xcsgd --guidance gps --out "$tmp/x"

# --commit-motion: evaluation keeps a motion the learner would reverse (on,
# the default) or not; the summary says which.
tail -n 1 "$tmp/eval.out" | grep -q '"commit_motion":"on"' || fail "commit_motion on not in the summary"
"$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 2 --step-limit 200 \
  --load "$tmp/learn/populations/seed1_robot0.swxcs" --eval --commit-motion off \
  --out "$tmp/eval_free" --no-progress > "$tmp/eval_free.out" 2> "$tmp/eval_free.err" ||
  fail "--commit-motion off exited $?: $(cat "$tmp/eval_free.err")"
tail -n 1 "$tmp/eval_free.out" | grep -q '"commit_motion":"off"' || fail "--commit-motion off not in the summary"
expect_bad_input "--commit-motion" run --scenario "$scenarios/static.yaml" --controller xcsgd --commit-motion maybe --out "$tmp/x"
# --stall-recovery: evaluation moves a stalled robot towards its guidance point (on, the default).
tail -n 1 "$tmp/eval.out" | grep -q '"stall_recovery":"on"' || fail "stall_recovery on not in the summary"
"$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 1 --step-limit 60 \
  --load "$tmp/learn/populations/seed1_robot0.swxcs" --eval --stall-recovery off \
  --out "$tmp/eval_stall_off" --no-progress > "$tmp/eval_stall_off.out" 2> "$tmp/eval_stall_off.err" ||
  fail "--stall-recovery off exited $?: $(cat "$tmp/eval_stall_off.err")"
tail -n 1 "$tmp/eval_stall_off.out" | grep -q '"stall_recovery":"off"' || fail "--stall-recovery off not in the summary"
tail -n 1 "$tmp/eval_stall_off.out" | grep -Eq '"stall_recoveries":0[,}]' || fail "stall recovery acted with --stall-recovery off"
tail -n 1 "$tmp/eval_stall_off.out" | grep -Eq '"decisions":[1-9][0-9]*,' || fail "no decisions counted in the summary"
expect_bad_input "--stall-recovery" run --scenario "$scenarios/static.yaml" --controller xcsgd --stall-recovery maybe --out "$tmp/x"
# --crossing-gate: with --movers on the gate times the crossing of the lanes
# of movers that go to and fro; the summary says so and counts its decisions.
"$sim" run --scenario "$scenarios/narrow_channel.yaml" --controller xcsgd --robots 1 --episodes 2 \
  --movers on --crossing-gate on --out "$tmp/gate" --no-progress > "$tmp/gate.out" 2> "$tmp/gate.err" ||
  fail "--crossing-gate on exited $?: $(cat "$tmp/gate.err")"
tail -n 1 "$tmp/gate.out" | grep -q '"crossing_gate":"on"' || fail "crossing_gate on not in the summary"
tail -n 1 "$tmp/gate.out" | grep -Eq '"gated_decisions":[1-9][0-9]*[,}]' || fail "the gate chose at no decision in narrow_channel"
tail -n 1 "$tmp/eval.out" | grep -Eq '"gated_decisions":0[,}]' || fail "the gate chose with --crossing-gate off"
expect_bad_input "--crossing-gate on: needs --movers on" run --scenario "$scenarios/static.yaml" --controller xcsgd --crossing-gate on --out "$tmp/x"
expect_bad_input "--crossing-gate on: controller 'bug2' does not learn" run --scenario "$scenarios/static.yaml" --controller bug2 --movers on --crossing-gate on --out "$tmp/x"
expect_bad_input "--crossing-gate" run --scenario "$scenarios/static.yaml" --controller xcsgd --crossing-gate maybe --out "$tmp/x"

expect_bad_input "has no population file format" run --scenario "$scenarios/static.yaml" --controller qlearn --load "$tmp/learn/populations/seed1_robot0.swxcs" --out "$tmp/x"

# experiment: two learners and a baseline on the same two seeds; the table,
# its JSON, one JSON line per controller, and the planner's shortest path in
# episodes.csv.
"$sim" experiment --scenario "$scenarios/static.yaml" --controllers xcsgd,qlearn,lcs,bug2 \
  --seeds 2 --episodes 3 --step-limit 150 --jobs 2 --no-progress --out "$tmp/exp" \
  > "$tmp/exp.out" 2> "$tmp/exp.err" || fail "experiment exited $?: $(tail -n 3 "$tmp/exp.err")"
/usr/bin/python3 - "$tmp/exp" "$tmp/exp.out" <<'PY' || fail "experiment output"
import csv, json, math, os, sys
folder, stdout = sys.argv[1], sys.argv[2]
lines = [json.loads(l) for l in open(stdout).read().splitlines()]
assert [l["controller"] for l in lines] == ["xcsgd", "qlearn", "lcs", "bug2"], lines
assert lines[0]["share"] == "on" and lines[1]["share"] == "n/a", lines
table = json.load(open(os.path.join(folder, "comparison.json")))
assert table["seeds"] == 2 and table["episodes"] == 3 and table["guidance"] == "map", table
assert [c["controller"] for c in table["controllers"]] == ["xcsgd", "qlearn", "lcs", "bug2"]
for c in table["controllers"]:
    for key in ("episodes_to_95pct_median", "success_last50_median", "mean_steps_last50_median",
                "steps_spread_last50_median", "path_ratio_last50"):
        assert key in c, (key, c)
md = open(os.path.join(folder, "comparison.md")).read()
assert "| xcsgd | on |" in md and "| bug2 | n/a |" in md, md
for name in ("convergence.png", "trajectories_static_xcsgd.png", "trajectories_static_bug2.png"):
    assert os.path.getsize(os.path.join(folder, name)) > 0, name
rows = list(csv.DictReader(open(os.path.join(folder, "bug2", "episodes.csv"))))
assert len(rows) == 2 * 3 * 3, len(rows)
for r in rows:
    shortest = float(r["shortest_path"])
    assert 5.0 < shortest < 20.0, r  # static.yaml: starts on the left, goals on the right
    if r["reached"] == "1":
        assert float(r["path_length"]) >= shortest * 0.98, r
PY
[ "$failures" -eq 0 ] && echo "ok: experiment table, JSON lines, figures, shortest paths"
expect_bad_input "unknown controller 'nope'" experiment --scenario "$scenarios/static.yaml" --controllers xcsgd,nope --out "$tmp/x"
expect_bad_input "listed twice" experiment --scenario "$scenarios/static.yaml" --controllers xcsgd,xcsgd --out "$tmp/x"
expect_bad_input "empty name" experiment --scenario "$scenarios/static.yaml" --controllers xcsgd, --out "$tmp/x"

# --transport dds: the robots share rules and estimates over Fast DDS (CI
# runs this test inside a private network namespace; the profile is
# loopback-only anyway). A build without DDS says so and exits 2.
if "$sim" run --help | grep -q -- "--transport"; then
  if "$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 2 --robots 3 \
       --transport dds --out "$tmp/dds" --no-progress > "$tmp/dds.json" 2> "$tmp/dds.err"; then
    grep -Eq '"transport": ?"dds"' "$tmp/dds/summary.json" || fail "dds run summary: $(cat "$tmp/dds/summary.json")"
    [ "$(tail -n +2 "$tmp/dds/episodes.csv" | wc -l)" -eq 6 ] || fail "dds run: episodes.csv rows"
    [ "$failures" -eq 0 ] && echo "ok: run --transport dds"
  elif grep -q "this build has no DDS" "$tmp/dds.err"; then
    echo "skip: this build has no DDS"
  else
    fail "run --transport dds: $(cat "$tmp/dds.err")"
  fi
fi

[ -e "$tmp/x" ] && fail "a rejected run created its output folder"
finish_checks "all swarm_sim checks passed"
