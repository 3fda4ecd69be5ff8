#!/usr/bin/env bash
# swarm_dds rogue against two stand-in robots (swarm_test_robot) on domain
# 77: the rogue writes every hostile kind (and a flood) on swarm/rules,
# swarm/leader and swarm/state; both robots stay alive, count a rejection of
# every hostile rule kind (as the rogue's own verdict names it, and the
# spoofed origin as "claims the receiver's robot id"), reject leader and
# state samples, and take in no hostile rule: each robot's control loop gets
# exactly the other's 20 rules and, after the attack, the 3 of a robot that
# joins then. Kinds the library's validators accept (the rogue's
# "accepted_by_validators") must be none, and no forged id may become a
# member. Bad flags exit 2.
# Runs inside a private network namespace in CI (scripts/in-private-netns.sh);
# outside one, the loopback participant profile keeps DDS on this machine.
#   swarm_dds_rogue_test.sh SWARM_DDS SWARM_TEST_ROBOT PROFILES_FILE
set -euo pipefail
dds=$1
robot=$2
profiles=$3
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init
domain=77
partition="dds_rogue_$$"
net=(--domain "$domain" --partition "$partition" --profiles "$profiles")

# run NAME ARGS...: swarm_dds ARGS, stdout in $tmp/NAME.out, stderr in
# $tmp/NAME.err, its exit code in rc.
run() { run_captured "$1" "$dds" "${@:2}"; }

# expect_bad_usage "FRAGMENT" ARGS...: swarm_dds ARGS exits 2 with FRAGMENT on stderr.
expect_bad_usage() { expect_exit_saying bad 2 "$1" "$dds" "${@:2}"; }

# start_robot NAME ARGS...: cli_test_helpers.sh's, with robot=$robot.

# rules_from NAME ORIGIN: rules robot NAME's control loop took from ORIGIN.
rules_from() {
  grep -c "\"event\":\"rule\",\"robot\":[0-9]*,\"origin\":$2," "$tmp/$1.out" || true
}

# --- bad usage (no DDS needed) ------------------------------------------------
expect_bad_usage "--count" rogue --count 0 "${net[@]}"
expect_bad_usage "--rate" rogue --rate 0 "${net[@]}"
expect_bad_usage "--robot-id" rogue --robot-id 0 "${net[@]}"
expect_bad_usage "--condition-length" rogue --condition-length 257 "${net[@]}"
expect_bad_usage "--bogus" rogue --bogus "${net[@]}"
# A profiles file without endpoint profiles (its participant: shared memory only).
cat > "$tmp/no_writers.xml" << 'XML'
<?xml version="1.0" encoding="UTF-8" ?>
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor><transport_id>shm</transport_id><type>SHM</type></transport_descriptor>
    </transport_descriptors>
    <participant profile_name="swarm.participant.loopback">
      <rtps>
        <userTransports><transport_id>shm</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
XML
expect_bad_usage "has no data_writer profile 'swarm/rules'" \
  rogue --count 1 --domain "$domain" --partition "other_$partition" --profiles "$tmp/no_writers.xml"

# --- two robots under attack ----------------------------------------------------
# Each publishes 20 valid rules over 4 s, before, during and after the attack.
start_robot r1 --robot 1 "${net[@]}" --rules 20 --rule-period-ms 200 --run-s 60 --print-rules
r1_pid=$robot_pid
start_robot r2 --robot 2 "${net[@]}" --rules 20 --rule-period-ms 200 --run-s 60 --print-rules
r2_pid=$robot_pid

run rogue rogue --count 200 --wait-readers 2 "${net[@]}"
[ "$rc" -eq 0 ] || fail "rogue --count 200 exited $rc: $(cat "$tmp/rogue.err")"
/usr/bin/python3 - "$tmp/rogue.out" << 'PY' || fail "rogue summary: $(head -c 600 "$tmp/rogue.out")"
import json, sys
lines = [json.loads(text) for text in open(sys.argv[1]).read().splitlines()]
assert len(lines) == 1, lines
s = lines[0]
assert s["total"] == 200 and sum(s["written"].values()) == 200, s
assert 0 < s["flood"] < 200 and s["write_failures"] == 0, s
kinds = s["written"]
assert len(kinds) >= 40 and all(n > 0 for n in kinds.values()), kinds
assert {k.split("_")[0] for k in kinds} == {"rule", "leader", "state"}, kinds
assert set(s["verdicts"]) == set(kinds), s["verdicts"]
assert s["accepted_by_validators"] == [], "the validators accept: %s" % s["accepted_by_validators"]
PY
[ "$failures" -eq 0 ] && echo "ok: rogue wrote 200 samples of every kind, a flood among them"

for pid in "$r1_pid" "$r2_pid"; do
  kill -0 "$pid" 2> /dev/null || fail "a robot died under the attack (pid $pid)"
done
[ "$failures" -eq 0 ] && echo "ok: both robots are alive after the attack"

# After the attack: a robot joins and publishes; the two still take valid rules.
start_robot r3 --robot 3 "${net[@]}" --rules 3 --wait-members 2 --run-s 60
for _ in $(seq 300); do
  if [ "$(rules_from r1 2)" -ge 20 ] && [ "$(rules_from r2 1)" -ge 20 ] &&
    [ "$(rules_from r1 3)" -ge 3 ] && [ "$(rules_from r2 3)" -ge 3 ]; then
    break
  fi
  sleep 0.1
done
for pid in "${pids[@]}"; do
  kill -TERM "$pid" 2> /dev/null || true
done
for pid in "${pids[@]}"; do
  rc=0
  wait "$pid" || rc=$?
  [ "$rc" -eq 0 ] || fail "robot (pid $pid) exited $rc after SIGTERM"
done
pids=()

/usr/bin/python3 - "$tmp/rogue.out" "$tmp/r1.out" "$tmp/r2.out" << 'PY' || fail "robots' counters"
import json, sys
rogue = json.loads(open(sys.argv[1]).read())
verdicts = rogue["verdicts"]
def summary(path):
    lines = [json.loads(t) for t in open(path).read().splitlines()]
    summaries = [l for l in lines if l.get("event") == "summary"]
    assert len(summaries) == 1, path
    return lines, summaries[0]
robots = {1: summary(sys.argv[2]), 2: summary(sys.argv[3])}
failed = False
def check(condition, message):
    global failed
    if not condition:
        print("FAIL:", message)
        failed = True
for robot, (lines, s) in robots.items():
    other = 3 - robot
    # No hostile rule reached the control loop: a spoofed origin would add
    # to "1" or "2", the rogue's own id (666) would show up.
    check(s["rules_by_origin"] == {str(other): 20, "3": 3},
          f"robot {robot} took rules by origin {s['rules_by_origin']}, wanted {other}: 20, 3: 3")
    check(s["rules_received"] == 23, f"robot {robot} received {s['rules_received']} rules, not 23")
    rejected = s["rules_rejected_by_kind"]
    check(rejected["sender claims the receiver's robot id"] >= 1,
          f"robot {robot} rejected no rule that claims its id: {rejected}")
    for kind, verdict in verdicts.items():
        if kind.startswith("rule_"):
            check(rejected.get(verdict, 0) >= 1,
                  f"robot {robot}: no rejection '{verdict}' ({kind}): {rejected}")
    rule_samples = sum(n for k, n in rogue["written"].items() if k.startswith("rule_"))
    check(0 < s["rules_rejected"] <= rule_samples,
          f"robot {robot} rejected {s['rules_rejected']} of {rule_samples} hostile rules")
    for topic in ("estimates", "states"):
        total = sum(s[topic + "_rejected_by_kind"].values())
        check(total > 0, f"robot {robot} rejected no {topic}: {s}")
# Leader and state samples are kept one per instance: a robot may miss one;
# between them the two saw every kind the validators reject.
for prefix, topic in (("leader_", "estimates"), ("state_", "states")):
    for kind, verdict in verdicts.items():
        if kind.startswith(prefix) and verdict != "accepted":
            seen = sum(s[topic + "_rejected_by_kind"].get(verdict, 0) for _, s in robots.values())
            check(seen >= 1, f"no robot rejected {topic} as '{verdict}' ({kind})")
for robot, (lines, s) in robots.items():
    forged = sorted({l["member"] for l in lines if l.get("event") == "joined"} - {1, 2, 3})
    check(not forged, f"robot {robot} took forged ids {forged} as swarm members")
    print(f"robot {robot}: rules rejected {s['rules_rejected']}, estimates rejected "
          f"{sum(s['estimates_rejected_by_kind'].values())}, states rejected "
          f"{sum(s['states_rejected_by_kind'].values())}, estimates accepted "
          f"{s['estimates_received']}, states accepted {s['states_received']}")
sys.exit(1 if failed else 0)
PY
[ "$failures" -eq 0 ] && echo "ok: both robots rejected every hostile kind, took no hostile rule, still exchange rules"

finish_checks "all swarm_dds rogue checks passed"
