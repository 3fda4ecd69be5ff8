#!/usr/bin/env bash
# HIL fault tests (issue 9), each a swarm_sim hil run with real firmware_app
# processes and one fault; each prints what it measured.
#   kill     kill -9 one firmware mid-run: the plant restarts it, it reloads
#            its saved population, rejoins the swarm, the run finishes.
#   bus      10% frame loss and a bus-off burst on one robot's bus: that robot
#            safe-stops and recovers, no other robot is affected.
#   link     (multi-host, real time) one robot's network link down for 10 s:
#            it keeps learning, leaves the swarm and rejoins, the rules it
#            published while away arrive after the link returns, and the
#            others do not follow it as leader meanwhile.
#   rogue    a rogue process publishes malformed and hostile samples on the
#            swarm's topics: no robot crashes, each rejects them, and no
#            population holds a classifier a received rule could not carry.
#   hil_faults_test.sh SWARM_SIM FIRMWARE_APP SCENARIOS_DIR SWARM_DDS SWARM_POP CASE...
set -u
sim=$1
firmware=$2
scenarios=$3
swarm_dds=$4
swarm_pop=$5
shift 5
cases=("$@")
[ "${#cases[@]}" -gt 0 ] || cases=(kill bus link rogue)
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init
hil() {  # hil NAME FLAGS...
  local name=$1
  shift
  "$sim" hil --scenario "$scenarios/u_trap.yaml" --firmware "$firmware" --out "$tmp/$name" \
    --no-progress --bus-prefix "hilfault$$-$name" --candump none "$@" \
    > "$tmp/$name.stdout" 2> "$tmp/$name.stderr"
}
population() {  # a trained population, made once: rules worth sharing from the first step
  if [ ! -s "$tmp/train/populations/seed1_robot0.swxcs" ]; then
    "$sim" run --scenario "$scenarios/u_trap.yaml" --controller xcsgd --robots 4 --episodes 40 \
      --step-limit 600 --out "$tmp/train" --trace none --save-populations --no-progress > /dev/null ||
      fail "training the population failed"
  fi
  echo "$tmp/train/populations/seed1_robot0.swxcs"
}
robot() {  # robot RUN K EXPRESSION: EXPRESSION on robot K's entry of the summary as r
  python3 -c 'import json, sys
d = json.load(open(sys.argv[1]))
r = d["hil"]["robots"][int(sys.argv[2]) - 1]
print(eval(sys.argv[3]))' "$tmp/$1/summary.json" "$2" "$3"
}

case_kill() {
  # Long enough after the restart for robot 2 to discover the others (DDS
  # announcements every second).
  hil kill --robots 4 --episodes 12 --step-limit 1000 --response-timeout 0.2 --fault kill:2@1.5 ||
    { fail "kill: the run exited $?: $(tail -5 "$tmp/kill.stderr")"; return; }
  [ "$(wc -l < "$tmp/kill/episodes.csv")" -eq 49 ] || fail "kill: the run did not finish all 12 episodes"
  [ "$(robot kill 2 'r["starts"]')" = 2 ] || fail "kill: robot 2 was started $(robot kill 2 'r["starts"]') times, want 2"
  grep -q "loaded [1-9][0-9]* classifiers" "$tmp/kill/hil/robot-2.log" ||
    fail "kill: the restarted robot 2 did not reload its population: $(grep -v '^  ' "$tmp/kill/hil/robot-2.log")"
  [ "$(robot kill 2 'r["loop"]["dds"]["members"]')" = 3 ] || fail "kill: robot 2 did not rejoin the swarm"
  for k in 1 3 4; do
    [ "$(robot kill $k 'r["starts"]')" = 1 ] || fail "kill: robot $k was restarted"
    [ "$(robot kill $k 'r["loop"]["fault_entries"]')" = 0 ] || fail "kill: robot $k faulted"
  done
  echo "kill: robot 2 restarted once, reloaded $(robot kill 2 'r["loop"]["population_loaded"]') classifiers, members $(robot kill 2 'r["loop"]["dds"]["members"]'); others unaffected"
}

case_bus() {
  hil bus --robots 4 --episodes 3 --step-limit 300 --response-timeout 0.05 \
    --fault drop:3=0.1 --fault bus-off:3@1+0.5 ||
    { fail "bus: the run exited $?: $(tail -5 "$tmp/bus.stderr")"; return; }
  [ "$(wc -l < "$tmp/bus/episodes.csv")" -eq 13 ] || fail "bus: the run did not finish"
  entries=$(robot bus 3 'r["loop"]["fault_entries"]')
  resumes=$(robot bus 3 'r["loop"]["resumes"]')
  bus_fault_steps=$(json "$tmp/bus/hil/robot-3-stats.json" 'd["fault_steps"]["bus_error_state"]')
  [ "${entries:-0}" -ge 1 ] || fail "bus: robot 3 never safe-stopped"
  [ "${resumes:-0}" -ge 1 ] || fail "bus: robot 3 never recovered"
  [ "${bus_fault_steps:-0}" -ge 1 ] || fail "bus: robot 3 did not see the bus-off"
  [ "$(robot bus 3 'r["loop"]["status"]')" != fault ] || fail "bus: robot 3 ended in a fault"
  # The others: no fault, and no answer lost beyond a slow one now and then
  # (the 50 ms answer timeout is tight for a sanitizer build under load).
  local others=""
  for k in 1 2 4; do
    [ "$(robot bus $k 'r["loop"]["fault_entries"]')" = 0 ] || fail "bus: robot $k faulted"
    local missed
    missed=$(robot bus $k 'r["response_timeouts"]')
    [ "${missed:-99}" -le 3 ] || fail "bus: robot $k missed $missed answers"
    others+=" $missed"
  done
  echo "bus: robot 3 $entries fault entries, $resumes resumes, $bus_fault_steps bus-off steps, $(robot bus 3 'r["response_timeouts"]') lost answers; robots 1, 2, 4 no fault, answers missed:$others"
}

case_link() {
  local pop
  pop=$(population)
  hil link --robots 4 --episodes 1 --step-limit 300 --multi-host --real-time --load "$pop" \
    --fault link-down:2@5+10 ||
    { fail "link: the run exited $?: $(tail -5 "$tmp/link.stderr")"; return; }
  ip netns list | grep -q "^swhil" && fail "link: network namespaces left behind: $(ip netns list)"
  python3 - "$tmp/link" <<'PY' || fail "link: see above"
import json, sys
run = sys.argv[1]
summary = json.load(open(run + "/summary.json"))
events = [json.loads(line) for line in open(run + "/hil/swarm.jsonl")]
problems = []
left = [e["t"] for e in events if e["event"] == "left" and e["robot"] == 2]
joined = [e["t"] for e in events if e["event"] == "joined" and e["robot"] == 2]
if not left or not 5.0 <= left[0] <= 12.0:
    problems.append("robot 2 did not leave the swarm between 5 and 12 s: %s" % left)
if not any(t >= 15.0 for t in joined):
    problems.append("robot 2 did not rejoin after 15 s: %s" % joined)
before = [e["sequence"] for e in events if e["event"] == "rule" and e["origin"] == 2 and e["t"] < 5.0]
after = [e for e in events if e["event"] == "rule" and e["origin"] == 2 and e["t"] >= 15.0]
during = [e for e in events if e["event"] == "rule" and e["origin"] == 2 and 5.5 < e["t"] < 15.0]
first_after = min((e["sequence"] for e in after), default=None)
if during:
    problems.append("rules of robot 2 arrived while its link was down: %s" % during[:3])
if not after:
    problems.append("no rule of robot 2 arrived after the link returned")
# Rules robot 2 published while away arrive in a burst when the link returns.
burst = [e for e in after if e["t"] < 17.0]
if len(burst) < 2:
    problems.append("robot 2's rules from its time away did not arrive at once: %s" % after[:5])
led_by_2 = [e for e in events if e["event"] == "estimate" and e["robot"] != 2
            and e["leader"] == 2 and 9.0 < e["t"] < 15.0]
if led_by_2:
    problems.append("robots followed robot 2 as leader while it was away: %s" % led_by_2[:3])
r2 = summary["hil"]["robots"][1]["loop"]
others = [summary["hil"]["robots"][i]["loop"]["decisions"] for i in (0, 2, 3)]
if r2["decisions"] < 0.8 * min(others):
    problems.append("robot 2 stopped learning while away: %d decisions, others %s" % (r2["decisions"], others))
for p in problems:
    print("link:", p)
print("link: robot 2 left at %s s, rejoined at %s s; %d rules before, %d after (first sequence %s, %d within 2 s); %d decisions (others %s)"
      % (left[:1], [t for t in joined if t >= 15.0][:1], len(before), len(after), first_after, len(burst), r2["decisions"], others))
sys.exit(1 if problems else 0)
PY
}

# Multi-host clean-up: after a failure (firmware that cannot start) and
# after SIGTERM mid-run, no namespace, bus node or firmware process is left.
case_cleanup() {
  "$sim" hil --scenario "$scenarios/u_trap.yaml" --firmware /bin/false --out "$tmp/cleanup1" \
    --no-progress --bus-prefix "hilfault$$-c1" --robots 2 --episodes 1 --multi-host --max-restarts 1 \
    > "$tmp/cleanup1.stdout" 2> "$tmp/cleanup1.stderr"
  local code=$?
  [ "$code" -eq 1 ] || fail "cleanup: a firmware that cannot start: exit $code, want 1"
  grep -q "firmware stopped" "$tmp/cleanup1.stderr" || fail "cleanup: $(tail -3 "$tmp/cleanup1.stderr")"
  "$sim" hil --scenario "$scenarios/u_trap.yaml" --firmware "$firmware" --out "$tmp/cleanup2" \
    --no-progress --bus-prefix "hilfault$$-c2" --robots 2 --episodes 50 --multi-host --real-time \
    > "$tmp/cleanup2.stdout" 2> "$tmp/cleanup2.stderr" &
  local plant=$!
  sleep 4
  kill -TERM "$plant"
  wait "$plant"
  code=$?
  [ "$code" -eq 1 ] || fail "cleanup: SIGTERM mid-run: exit $code, want 1"
  grep -q "stopped by signal 15" "$tmp/cleanup2.stderr" || fail "cleanup: $(tail -3 "$tmp/cleanup2.stderr")"
  local left
  left=$(ip netns list | grep -c "^swhil$plant-" || true)
  [ "$left" -eq 0 ] || fail "cleanup: $left namespaces of the stopped run left: $(ip netns list)"
  pgrep -f "$tmp/cleanup2/hil/robot-" > /dev/null && fail "cleanup: firmware processes left running"
  echo "cleanup: a failed and a stopped multi-host run left no namespace and no process"
  # A plant killed outright (SIGKILL: no clean-up of its own): the firmware
  # processes see their lifeline close and stop by themselves, saving
  # their populations and statistics.
  "$sim" hil --scenario "$scenarios/u_trap.yaml" --firmware "$firmware" --out "$tmp/cleanup3" \
    --no-progress --bus-prefix "hilfault$$-c3" --robots 2 --episodes 50 \
    > "$tmp/cleanup3.stdout" 2> "$tmp/cleanup3.stderr" &
  plant=$!
  local k started=0
  for _ in $(seq 300); do
    if grep -q "first control step" "$tmp/cleanup3/hil/robot-1.log" 2> /dev/null &&
      grep -q "first control step" "$tmp/cleanup3/hil/robot-2.log" 2> /dev/null; then
      started=1
      break
    fi
    sleep 0.1
  done
  [ "$started" -eq 1 ] || fail "cleanup: the robots of run 3 did not take a first step within 30 s: $(tail -3 "$tmp/cleanup3.stderr")"
  kill -KILL "$plant" || fail "cleanup: the plant of run 3 was gone before it was killed: $(tail -3 "$tmp/cleanup3.stderr")"
  wait "$plant" 2> /dev/null
  for _ in $(seq 100); do
    pgrep -f "$tmp/cleanup3/hil/robot-" > /dev/null || break
    sleep 0.1
  done
  if pgrep -f "$tmp/cleanup3/hil/robot-" > /dev/null; then
    fail "cleanup: firmware processes still run 10 s after the plant was killed"
    pkill -KILL -f "$tmp/cleanup3/hil/robot-"
  fi
  for k in 1 2; do
    grep -q "the lifeline closed" "$tmp/cleanup3/hil/robot-$k.log" ||
      fail "cleanup: robot $k's log does not say the lifeline closed: $(tail -3 "$tmp/cleanup3/hil/robot-$k.log")"
    [ -s "$tmp/cleanup3/hil/robot-$k-stats.json" ] || fail "cleanup: robot $k wrote no statistics after the plant was killed"
  done
  echo "cleanup: the firmware processes of a killed plant stopped by themselves"
}

case_rogue() {
  local pop
  pop=$(population)
  local prefix="hilfault$$-rogue"
  # The rogue joins the swarm's domain and partition (the bus prefix) while
  # the robots run in real time for 20 s.
  "$sim" hil --scenario "$scenarios/u_trap.yaml" --firmware "$firmware" --out "$tmp/rogue" \
    --no-progress --bus-prefix "$prefix" --candump none --robots 3 --episodes 1 --step-limit 200 \
    --real-time --load "$pop" > "$tmp/rogue.stdout" 2> "$tmp/rogue.stderr" &
  local plant=$!
  sleep 3
  "$swarm_dds" rogue --partition "$prefix" --participant-profile swarm.participant.loopback \
    --duration 10 > "$tmp/rogue-tool.stdout" 2> "$tmp/rogue-tool.stderr" ||
    fail "rogue: swarm_dds rogue exited $?: $(tail -3 "$tmp/rogue-tool.stderr")"
  wait "$plant" || { fail "rogue: the run exited $?: $(tail -5 "$tmp/rogue.stderr")"; return; }
  for k in 1 2 3; do
    [ "$(robot rogue $k 'r["exit"]')" = "exit 0" ] || fail "rogue: robot $k: $(robot rogue $k 'r["exit"]')"
    [ "$(robot rogue $k 'r["starts"]')" = 1 ] || fail "rogue: robot $k crashed and was restarted"
    rejected=$(robot rogue $k 'r["loop"]["dds"]["rules_rejected"]')
    [ "${rejected:-0}" -gt 0 ] || fail "rogue: robot $k rejected no rule"
    "$swarm_pop" check "$tmp/rogue/hil/robot-$k.pop" > "$tmp/check-$k.out" 2>&1 ||
      fail "rogue: robot $k's population: $(cat "$tmp/check-$k.out")"
    echo "rogue: robot $k rejected $rejected rules, took $(robot rogue $k 'r["loop"]["dds"]["rules_received"]') valid ones; population clean"
  done
  echo "rogue: $(tail -n 1 "$tmp/rogue-tool.stdout")"
}

for c in "${cases[@]}"; do
  "case_$c"
done
finish_checks "hil_faults (${cases[*]}): all checks passed"
