#!/usr/bin/env bash
# swarm_dds end to end against stand-in robot processes (swarm_test_robot)
# on domains 74..76: echo prints the robots' rules, states and estimates as
# JSON lines with the validators' verdict; members lists the robots, and
# another partition sees none of them; members --watch sees a robot join and
# leave, and echo reports its instance losing its writer; bad topics, flags,
# profiles files and profiles exit 2 and name the problem; echo --count with
# nothing publishing exits 1 at the timeout; SIGTERM and SIGINT end it with 0.
# Runs inside a private network namespace in CI (scripts/in-private-netns.sh);
# outside one, the loopback participant profile keeps DDS on this machine.
#   swarm_dds_cli_test.sh SWARM_DDS SWARM_TEST_ROBOT PROFILES_FILE
set -euo pipefail
dds=$1
robot=$2
profiles=$3
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init
domain=74        # the robots
empty_domain=75  # nobody publishes here
watch_domain=76  # a robot that joins and leaves
partition="dds_cli_$$"
net=(--domain "$domain" --partition "$partition" --profiles "$profiles")

# run NAME ARGS...: swarm_dds ARGS with stdout in $tmp/NAME.out and stderr
# in $tmp/NAME.err; its exit code in rc.
run() { run_captured "$1" "$dds" "${@:2}"; }

# check NAME PYTHON: runs the Python snippet with `lines`, the JSON lines of
# $tmp/NAME.out (each must parse).
check() {
  local name=$1
  /usr/bin/python3 - "$tmp/$name.out" "$2" <<'PY' || fail "$name: $(head -c 600 "$tmp/$name.out")"
import json, sys
lines = [json.loads(text) for text in open(sys.argv[1]).read().splitlines()]
exec(sys.argv[2])
PY
}

# expect_bad_usage "FRAGMENT" ARGS...: swarm_dds ARGS exits 2 with FRAGMENT on stderr.
expect_bad_usage() { expect_exit_saying bad 2 "$1" "$dds" "${@:2}"; }

# start_robot NAME ARGS...: cli_test_helpers.sh's, with robot=$robot.

# --- bad usage (no DDS needed) ------------------------------------------------
expect_bad_usage "swarm/nope not in" echo swarm/nope "${net[@]}"
expect_bad_usage "--bogus" echo swarm/rules --bogus "${net[@]}"
expect_bad_usage "cannot read '$tmp/missing.xml'" members --profiles "$tmp/missing.xml"
printf '<dds><profiles>' > "$tmp/broken.xml"
expect_bad_usage "'$tmp/broken.xml' is not a valid Fast DDS profiles file" \
  echo swarm/state --profiles "$tmp/broken.xml"
expect_bad_usage "'no.such.profile' is not a participant profile" \
  members "${net[@]}" --participant-profile no.such.profile
expect_bad_usage "--discovery-server" members "${net[@]}" --discovery-server localhost
expect_bad_usage "--domain" echo swarm/rules --domain 300
expect_bad_usage "--count" echo swarm/rules --count 0
expect_bad_usage "subcommand is required"

# --- two robots: echo, members, partitions --------------------------------------
# They run longer than the checks need and are stopped at the end.
start_robot r1 --robot 1 "${net[@]}" --rules 3 --run-s 60
start_robot r2 --robot 2 "${net[@]}" --rules 3 --run-s 60

run rules echo swarm/rules --count 3 --timeout 10 "${net[@]}"
[ "$rc" -eq 0 ] || fail "echo swarm/rules --count 3 exited $rc: $(cat "$tmp/rules.err")"
check rules '
assert len(lines) == 3, len(lines)
for rule in lines:
    assert rule["origin_robot"] in (1, 2), rule
    assert rule["valid"] is True and rule["rejection"] == "accepted", rule
    assert rule["instance_state"] == "alive", rule
    assert rule["condition_length"] == 22 and len(rule["condition"]) == 22, rule
    assert len(rule["condition_value"]) == 4 and len(rule["condition_care"]) == 4, rule
    assert len(rule["policy_parameters"]) == 8 and rule["policy_parameter_count"] == 1, rule
    assert 0 <= rule["action"] < 7 and rule["numerosity"] == 3 and rule["fitness"] == 0.5, rule
'
[ "$failures" -eq 0 ] && echo "ok: echo swarm/rules --count 3 printed 3 valid rules"

# The same rules judged by a robot whose conditions are 16 bits long.
run short echo swarm/rules --count 1 --timeout 10 --condition-length 16 "${net[@]}"
[ "$rc" -eq 0 ] || fail "echo --condition-length 16 exited $rc: $(cat "$tmp/short.err")"
check short '
assert len(lines) == 1 and lines[0]["valid"] is False, lines
assert lines[0]["rejection"] == "condition length differs from the receiver'"'"'s", lines
'

run state echo swarm/state --count 1 --timeout 10 "${net[@]}"
[ "$rc" -eq 0 ] || fail "echo swarm/state --count 1 exited $rc: $(cat "$tmp/state.err")"
check state '
assert len(lines) == 1, lines
state = lines[0]
assert state["robot"] in (1, 2) and state["status"] == "DRIVING", state
assert state["valid"] is True and len(state["pose"]) == 3, state
'

run leader echo swarm/leader --count 2 --timeout 10 "${net[@]}"
[ "$rc" -eq 0 ] || fail "echo swarm/leader --count 2 exited $rc: $(cat "$tmp/leader.err")"
check leader '
assert len(lines) == 2, lines
for estimate in lines:
    assert estimate["robot"] in (1, 2), estimate
    assert estimate["time_to_target"] == 10.0 + estimate["robot"], estimate
    assert estimate["valid"] is True and len(estimate["position"]) == 2, estimate
'
[ "$failures" -eq 0 ] && echo "ok: echo swarm/state and swarm/leader"

# members here, and in another partition of the same domain, side by side.
"$dds" members --timeout 4 "${net[@]}" > "$tmp/members.out" 2> "$tmp/members.err" &
members_pid=$!
"$dds" members --timeout 4 --domain "$domain" --partition "other_$partition" \
  --profiles "$profiles" > "$tmp/other.out" 2> "$tmp/other.err" &
other_pid=$!
run other_rules echo swarm/rules --timeout 3 --domain "$domain" --partition "other_$partition" \
  --profiles "$profiles"
[ "$rc" -eq 0 ] || fail "echo in another partition exited $rc: $(cat "$tmp/other_rules.err")"
[ -s "$tmp/other_rules.out" ] && fail "another partition heard rules: $(head -n 2 "$tmp/other_rules.out")"
rc=0
wait "$members_pid" || rc=$?
[ "$rc" -eq 0 ] || fail "members exited $rc: $(cat "$tmp/members.err")"
check members 'assert lines == [{"members": [1, 2], "count": 2}], lines'
rc=0
wait "$other_pid" || rc=$?
[ "$rc" -eq 0 ] || fail "members in another partition exited $rc: $(cat "$tmp/other.err")"
check other 'assert lines == [{"members": [], "count": 0}], lines'
[ "$failures" -eq 0 ] && echo "ok: members lists robots 1 and 2; another partition sees nothing"

# --- a robot joins and leaves -----------------------------------------------------
watch_net=(--domain "$watch_domain" --partition "$partition" --profiles "$profiles")
"$dds" members --watch --timeout 9 "${watch_net[@]}" > "$tmp/watch.out" 2> "$tmp/watch.err" &
watch_pid=$!
"$dds" echo swarm/state --timeout 9 "${watch_net[@]}" > "$tmp/lost.out" 2> "$tmp/lost.err" &
lost_pid=$!
sleep 1
start_robot r3 --robot 3 "${watch_net[@]}" --run-s 2
rc=0
wait "$watch_pid" || rc=$?
[ "$rc" -eq 0 ] || fail "members --watch exited $rc: $(cat "$tmp/watch.err")"
check watch '
assert [(e["event"], e["robot"]) for e in lines] == [("joined", 3), ("left", 3)], lines
assert 0 < lines[0]["t"] < lines[1]["t"] < 9, lines
'
rc=0
wait "$lost_pid" || rc=$?
[ "$rc" -eq 0 ] || fail "echo swarm/state --timeout 9 exited $rc: $(cat "$tmp/lost.err")"
check lost '
data = [l for l in lines if "valid" in l]
assert data and all(l["robot"] == 3 and l["instance_state"] == "alive" for l in data), lines
last = lines[-1]
assert last["robot"] == 3 and last["instance_state"] == "not_alive_no_writers", last
assert last["reason"] in ("writer gone", "liveliness lost") and "valid" not in last, last
'
[ "$failures" -eq 0 ] && echo "ok: members --watch saw robot 3 join and leave; echo saw its writer go"

# --- nothing publishing, signals, the default profiles file ----------------------
empty_net=(--domain "$empty_domain" --partition "$partition")
run none echo swarm/rules --count 1 --timeout 1 "${empty_net[@]}" --profiles "$profiles"
if [ "$rc" -ne 1 ] || ! grep -qF "timeout: received 0 of 1 samples" "$tmp/none.err"; then
  fail "echo --count 1 with nothing publishing -> exit $rc, stderr: $(cat "$tmp/none.err")"
fi
[ -s "$tmp/none.out" ] && fail "echo with nothing publishing printed: $(cat "$tmp/none.out")"

for how in TERM:echo INT:members; do
  signal=${how%%:*}
  if [ "${how#*:}" = echo ]; then
    "$dds" echo swarm/rules "${empty_net[@]}" > "$tmp/signal.out" 2> "$tmp/signal.err" &
  else
    "$dds" members --watch "${empty_net[@]}" > "$tmp/signal.out" 2> "$tmp/signal.err" &
  fi
  pid=$!
  pids+=("$pid")
  sleep 1
  kill -s "$signal" "$pid"
  rc=0
  wait "$pid" || rc=$?
  [ "$rc" -eq 0 ] || fail "SIG$signal to swarm_dds ${how#*:} -> exit $rc: $(cat "$tmp/signal.err")"
done
# No --profiles: the profiles file of the source tree.
run default members --timeout 0.5 "${empty_net[@]}"
[ "$rc" -eq 0 ] || fail "members with the default profiles file exited $rc: $(cat "$tmp/default.err")"
check default 'assert lines == [{"members": [], "count": 0}], lines'
[ "$failures" -eq 0 ] && echo "ok: --count timeout exits 1; SIGTERM and SIGINT exit 0; default profiles"

finish_checks "all swarm_dds checks passed"
