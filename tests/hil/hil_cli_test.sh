#!/usr/bin/env bash
# swarm_sim hil end to end with real firmware_app processes: the run folder
# (swarm_sim run's files, each robot's loop statistics, candump logs, the
# generated configs, the manifest, the swarm monitor's lines), lock-step
# faster than real time, the populations saved and loaded, attach mode, and
# bad flags (exit 2, naming what is wrong).
#   hil_cli_test.sh SWARM_SIM FIRMWARE_APP SCENARIOS_DIR
set -u
sim=$1
firmware=$2
scenarios=$3
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init
hil_bus_prefix="hiltest$$" # hil NAME FLAGS...: cli_test_helpers.sh's run into $tmp/NAME

# 1. Lock-step, 3 robots, 3 episodes of at most 150 steps, saving populations.
hil a --robots 3 --episodes 3 --step-limit 150 --seed 4 --save-populations ||
  fail "run a exited $?: $(tail -5 "$tmp/a.stderr")"
for f in episodes.csv trajectories.csv summary.json scenario.json hil/manifest.json hil/swarm.jsonl; do
  [ -s "$tmp/a/$f" ] || fail "run a wrote no $f"
done
[ "$(wc -l < "$tmp/a/episodes.csv")" -eq 10 ] ||
  fail "episodes.csv has $(wc -l < "$tmp/a/episodes.csv") lines, want 1 + 3 x 3"
tail -n 1 "$tmp/a.stdout" | python3 -c 'import json, sys; json.loads(sys.stdin.read())' ||
  fail "the last stdout line is not the summary JSON"
[ "$(json "$tmp/a/summary.json" 'd["hil"]["clock"]')" = lock-step ] || fail "clock is not lock-step"
[ "$(json "$tmp/a/summary.json" 'd["hil"]["real_time_factor"] > 1')" = True ] ||
  fail "lock-step was not faster than real time: $(json "$tmp/a/summary.json" 'd["hil"]["real_time_factor"]')"
for k in 1 2 3; do
  i=$((k - 1))
  for f in "robot-$k.yaml" "robot-$k.log" "robot-$k-stats.json" "robot-$k.pop" "robot-$k.swmap" "robot-$k-can.log"; do
    [ -s "$tmp/a/hil/$f" ] || fail "no hil/$f"
  done
  [ -s "$tmp/a/populations/seed4_robot$i.swxcs" ] || fail "no populations/seed4_robot$i.swxcs"
  # The firmware's map (persistence.map_file) loads in swarm_sim.
  cmp -s "$tmp/a/hil/robot-$k.swmap" "$tmp/a/populations/seed4_robot$i.swmap" ||
    fail "populations/seed4_robot$i.swmap is not robot $k's map"
  # Every step answered, and the firmware stepped once per SYNC.
  [ "$(json "$tmp/a/summary.json" "d['hil']['robots'][$i]['response_timeouts']")" = 0 ] ||
    fail "robot $k missed answers"
  steps=$(json "$tmp/a/summary.json" "d['hil']['robots'][$i]['steps']")
  [ "$(json "$tmp/a/hil/robot-$k-stats.json" 'd["sync_frames"]')" = "$steps" ] ||
    fail "robot $k's firmware took $(json "$tmp/a/hil/robot-$k-stats.json" 'd["sync_frames"]') SYNC frames for $steps steps"
  [ "$(json "$tmp/a/summary.json" "d['hil']['robots'][$i]['exit']")" = "exit 0" ] ||
    fail "robot $k's firmware did not exit cleanly"
  [ "$(json "$tmp/a/hil/robot-$k-stats.json" 'd["dds"]["members"]')" = 2 ] ||
    fail "robot $k did not see the 2 others in the swarm"
  # candump -L lines: the plant's SYNC and the robot's motor frames.
  grep -Eq "^\([0-9]+\.[0-9]{6}\) robot$k 080#[0-9A-F]{16}$" "$tmp/a/hil/robot-$k-can.log" ||
    fail "robot-$k-can.log has no SYNC line"
  grep -Eq "^\([0-9]+\.[0-9]{6}\) robot$k 200#[0-9A-F]{12}$" "$tmp/a/hil/robot-$k-can.log" ||
    fail "robot-$k-can.log has no motor line"
  bad=$(grep -Evc "^\([0-9]+\.[0-9]{6}\) robot$k [0-9A-F]{3}#([0-9A-F]{2})*$" "$tmp/a/hil/robot-$k-can.log")
  [ "$bad" -eq 0 ] || fail "robot-$k-can.log has $bad lines that are not candump -L"
  grep -q "seed: " "$tmp/a/hil/robot-$k.yaml" || fail "robot-$k.yaml has no learner seed"
done
grep -q '"event":"joined","robot":3' "$tmp/a/hil/swarm.jsonl" || fail "the monitor did not see robot 3 join"

"$sim" run --scenario "$scenarios/u_trap.yaml" --controller xcsgd --episodes 1 --step-limit 50 \
  --load-map "$tmp/a/populations/seed4_robot0.swmap" --out "$tmp/map_in_sim" --no-progress \
  > /dev/null 2> "$tmp/map_in_sim.err" || fail "the firmware's map does not load in swarm_sim: $(cat "$tmp/map_in_sim.err")"

# 1b. Starting from saved maps, one a robot: each firmware loads its own.
hil maps --robots 2 --episodes 1 --step-limit 30 \
  --load-map "$tmp/a/populations/seed4_robot0.swmap,$tmp/a/populations/seed4_robot1.swmap" ||
  fail "run maps exited $?: $(tail -5 "$tmp/maps.stderr")"
for k in 1 2; do
  cells=$(json "$tmp/maps/hil/robot-$k-stats.json" 'd["map_cells_loaded"]')
  [ "${cells:-0}" -gt 0 ] || fail "robot $k loaded no map cells from --load-map"
done
expect_hil_refused "--load-map with 3 maps for 2 robots" "3 maps for 2 robots" --robots 2 --episodes 1 \
  --load-map "$tmp/a/populations/seed4_robot0.swmap,$tmp/a/populations/seed4_robot1.swmap,$tmp/a/populations/seed4_robot2.swmap"

# 2. Starting from a saved population: the firmware loads it.
hil b --robots 2 --episodes 1 --step-limit 50 --load "$tmp/a/populations/seed4_robot0.swxcs" --eval \
  --guidance goal --commit-motion off --stall-recovery off --movers on || fail "run b exited $?: $(tail -5 "$tmp/b.stderr")"
loaded=$(json "$tmp/b/hil/robot-1-stats.json" 'd["population_loaded"]')
[ "${loaded:-0}" -gt 0 ] || fail "robot 1 loaded no classifiers from --load"
[ "$(json "$tmp/b/summary.json" 'd["evaluation"]')" = True ] || fail "--eval not in the summary"
grep -q "evaluation: true" "$tmp/b/hil/robot-1.yaml" || fail "--eval not in the generated config"
grep -q "guidance: goal" "$tmp/b/hil/robot-1.yaml" || fail "--guidance not in the generated config"
grep -q "commit_motion: false" "$tmp/b/hil/robot-1.yaml" || fail "--commit-motion not in the generated config"
grep -q "stall_recovery: false" "$tmp/b/hil/robot-1.yaml" || fail "--stall-recovery not in the generated config"
[ "$(json "$tmp/b/hil/robot-1-stats.json" 'd["stall_recoveries"]')" = 0 ] ||
  fail "robot 1's stall recovery acted with --stall-recovery off (or its stats lack stall_recoveries)"
grep -q "stall_recovery: true" "$tmp/a/hil/robot-1.yaml" || fail "the default is not stall_recovery on"
grep -q "movers: true" "$tmp/b/hil/robot-1.yaml" || fail "--movers on not in the generated config"
grep -q "movers: false" "$tmp/a/hil/robot-1.yaml" || fail "the default is not movers off"
[ "$(json "$tmp/b/summary.json" 'd["movers"]')" = on ] || fail "--movers on not in the summary"
[ "$(json "$tmp/b/summary.json" 'd["guidance"]')" = goal ] || fail "--guidance goal not in the summary"
grep -q "guidance: map" "$tmp/a/hil/robot-1.yaml" || fail "the default guidance is not map"

# 2b. A relative --out (the configs hold absolute paths).
(cd "$tmp" && "$sim" hil --scenario "$scenarios/u_trap.yaml" --firmware "$firmware" --out relative \
  --no-progress --bus-prefix "hiltest$$-rel" --robots 1 --episodes 1 --step-limit 20 \
  > rel.stdout 2> rel.stderr) || fail "a relative --out: exit $?: $(tail -3 "$tmp/rel.stderr")"
[ -s "$tmp/relative/hil/robot-1.pop" ] || fail "a relative --out: no population saved"

# 3. Attach mode: nobody starts the robots, the plant gives up and says so.
hil c --robots 2 --episodes 1 --attach --join-timeout 1
code=$?
[ "$code" -eq 1 ] || fail "attach without robots exited $code, want 1"
grep -q "did not join their bus" "$tmp/c.stderr" || fail "attach: $(cat "$tmp/c.stderr")"
grep -q -- "--config $tmp/c/hil/robot-1.yaml" "$tmp/c.stderr" || fail "attach printed no command to start robot 1"

# 3b. Attach mode with robots started by hand from the generated configs.
"$sim" hil --scenario "$scenarios/u_trap.yaml" --firmware "$firmware" --out "$tmp/d" --no-progress \
  --bus-prefix "hiltest$$-d" --robots 2 --episodes 1 --step-limit 40 --attach --join-timeout 30 \
  > "$tmp/d.stdout" 2> "$tmp/d.stderr" &
plant=$!
for _ in $(seq 100); do
  [ -s "$tmp/d/hil/robot-2.yaml" ] && break
  sleep 0.1
done
"$firmware" --config "$tmp/d/hil/robot-1.yaml" > "$tmp/d-1.log" 2>&1 &
robot1=$!
"$firmware" --config "$tmp/d/hil/robot-2.yaml" > "$tmp/d-2.log" 2>&1 &
robot2=$!
wait "$plant" || fail "attach with robots started by hand: exit $?: $(tail -3 "$tmp/d.stderr")"
[ "$(wc -l < "$tmp/d/episodes.csv" 2> /dev/null)" = 3 ] || fail "attach: the episode did not run"
kill -TERM "$robot1" "$robot2" 2> /dev/null
wait "$robot1" || fail "attach: robot 1 did not stop cleanly: $(tail -3 "$tmp/d-1.log")"
wait "$robot2" || fail "attach: robot 2 did not stop cleanly"

# 4. Bad flags: exit 2 and the reason.
expect_hil_refused "unknown fault" "unknown fault kind 'unplug'" --fault unplug:1@2
expect_hil_refused "fault robot out of range" "K must be a robot number 1..4" --fault kill:9@2
expect_hil_refused "bad probability" "P must be a probability" --fault drop:1=1.5
expect_hil_refused "link-down without multi-host" "link-down needs --multi-host" --fault link-down:1@1+2
expect_hil_refused "a learner firmware_app does not have" "method" --method lcs
expect_hil_refused "rate out of range" "rate-hz" --rate-hz 0.5
expect_hil_refused "unreadable population" "cannot read" --load "$tmp/no-such.pop"
ls /dev/shm/swarm-can-*/hiltest$$-* > /dev/null 2>&1 && echo "note: bus files stay in /dev/shm until reused"

finish_checks "hil_cli: all checks passed"
