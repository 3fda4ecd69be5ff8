#!/usr/bin/env bash
# DDS Security end to end (issue #10), with identities from
# scripts/make-swarm-security.sh:
#  1. refusals at start: an expired certificate, permissions for another
#     swarm (another partition, same authority), the right identity on a
#     domain its governance does not cover, a key that is not the
#     certificate's: each exits 1 and names what is wrong;
#  2. two robots with valid identities exchange every rule, and a monitor
#     identity reads them, while tshark captures the loopback interface of
#     this test's network namespace (UDP only, no shared memory): the
#     capture holds no rule payload (the rules carry a marker value), no
#     type name (discovery is encrypted), the topic names only inside the
#     authentication handshake's permissions documents, and protected RTPS
#     messages;
#  3. under attack: a participant without an identity and one with an
#     identity from another authority publish rules and read the topics, a
#     rogue writes hostile samples unauthenticated: they hear each other
#     (the one without an identity reads the other unauthenticated robot's
#     rules, the foreign one its fellow's states) but nothing of the swarm,
#     and the valid robots take no sample of theirs and never count them as
#     members; an insider (robot-3's valid identity in the rogue, forging
#     every robot id) gets every forgery refused as not its sender's, and
#     robot-3's identity cannot start a robot claiming to be robot 2;
#  4. control: the same exchange without security, captured the same way,
#     shows the marker and the type name (the capture would see a payload),
#     and an impersonator's rules claiming robot 2 are taken as robot 2's.
# Runs inside a private network namespace (scripts/in-private-netns.sh; the
# README's test command does); it needs tshark and openssl.
#   swarm_security_test.sh SWARM_DDS SWARM_TEST_ROBOT PROFILES_FILE MAKE_SWARM_SECURITY
set -euo pipefail
dds=$1
robot=$2
profiles=$3
make_security=$4
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init
for tool in tshark openssl python3; do
  command -v "$tool" > /dev/null || {
    echo "FAIL: $tool is not installed (scripts/setup-debian.sh installs it)"
    exit 1
  }
done
# tshark captures this namespace's loopback: outside a private one (other
# interfaces present) the test is skipped (exit 77, ctest's SKIP_RETURN_CODE).
if ip -o link show | grep -qv ': lo:'; then
  echo "SKIP: not in a private network namespace: run it under scripts/in-private-netns.sh"
  exit 77
fi
ip link set lo up

domain=78
partition="sec_$$"
marker=873.1640625 # every valid robot's rule prediction: 8 bytes to look for in captures
udp=(--profiles "$profiles" --participant-profile swarm.participant.loopback.udp)
net=(--domain "$domain" --partition "$partition" "${udp[@]}")

# --- the material ---------------------------------------------------------------
"$make_security" init --out "$tmp/swarm" --swarm "$partition" --robots 3 --domain "$domain" \
  > "$tmp/init.out"
"$make_security" robot --out "$tmp/swarm" --robot 4 --not-before "2020-01-01" \
  --not-after "2020-01-02" > /dev/null
"$make_security" robot --out "$tmp/swarm" --robot 5 --swarm "other_$partition" > /dev/null
"$make_security" init --out "$tmp/foreign" --swarm "$partition" --robots 3 --domain "$domain" \
  > /dev/null
[ "$(grep -c '^robot-[123]: ' "$tmp/init.out")" -eq 3 ] && grep -q '^monitor: ' "$tmp/init.out" ||
  fail "init did not report robot-1..3 and monitor: $(cat "$tmp/init.out")"
for f in identity_ca.pem cert.pem key.pem permissions_ca.pem governance.p7s permissions.p7s security.yaml; do
  [ -s "$tmp/swarm/robot-1/$f" ] || fail "robot-1 has no $f"
done
[ ! -e "$tmp/swarm/robot-1/ca.key" ] && [ "$(stat -c %a "$tmp/swarm/ca/ca.key")" = 600 ] &&
  [ "$(stat -c %a "$tmp/swarm/robot-1/key.pem")" = 600 ] ||
  fail "the authority's key must stay in ca/ (0600) and robot keys must be 0600"
openssl verify -CAfile "$tmp/swarm/ca/ca.pem" "$tmp/swarm/robot-1/cert.pem" > /dev/null ||
  fail "robot-1's certificate does not verify against the swarm's authority"
grep -q "<partition>$partition</partition>" "$tmp/swarm/robot-1/permissions.xml" &&
  ! grep -q '<publish>' "$tmp/swarm/monitor/permissions.xml" ||
  fail "permissions: robot-1 must be granted partition $partition, the monitor must not publish"
# The script's own bad usage: exit 2 and a reason.
script_rc=0
"$make_security" init --out "$tmp/swarm" --swarm "$partition" > /dev/null 2> "$tmp/script.err" ||
  script_rc=$?
[ "$script_rc" -eq 2 ] && grep -q "already has an authority" "$tmp/script.err" ||
  fail "init over an existing authority: exit $script_rc, $(cat "$tmp/script.err")"
script_rc=0
"$make_security" init --out "$tmp/x" --swarm 'bad name' > /dev/null 2> "$tmp/script.err" ||
  script_rc=$?
[ "$script_rc" -eq 2 ] && grep -q -- "--swarm" "$tmp/script.err" ||
  fail "init --swarm 'bad name': exit $script_rc, $(cat "$tmp/script.err")"
for bad in "revoke|--name ID is required" "revoke --name robot-9|no such identity"; do
  script_rc=0
  # shellcheck disable=SC2086 # the words of the command line
  "$make_security" ${bad%%|*} --out "$tmp/swarm" > /dev/null 2> "$tmp/script.err" || script_rc=$?
  [ "$script_rc" -eq 2 ] && grep -q -- "${bad#*|}" "$tmp/script.err" && [ ! -e "$tmp/swarm/ca/crl.pem" ] ||
    fail "${bad%%|*}: exit $script_rc, $(cat "$tmp/script.err") (wanted exit 2, '${bad#*|}', no list)"
done
[ "$failures" -eq 0 ] && echo "ok: the authority, robot-1..3, monitor, an expired robot-4, robot-5 of another swarm, a foreign authority"

# --- 1. refusals at start ----------------------------------------------------------
# expect_refused NAME "FRAGMENT" ARGS...: swarm_test_robot ARGS exits 1 and its
# stderr has FRAGMENT.
expect_refused() {
  local name=$1 fragment=$2 rc=0
  shift 2
  timeout 60 "$robot" "$@" --run-s 5 > "$tmp/$name.out" 2> "$tmp/$name.err" || rc=$?
  if [ "$rc" -ne 1 ] || ! grep -qF -- "$fragment" "$tmp/$name.err"; then
    fail "$name: exit $rc, stderr: $(head -c 600 "$tmp/$name.err") (wanted exit 1 and '$fragment')"
  else
    echo "ok: $name refused: $(head -c 300 "$tmp/$name.err")"
  fi
}
expect_refused expired "certificate has expired" --robot 4 "${net[@]}" --security "$tmp/swarm/robot-4"
expect_refused other_swarm "partition" --robot 5 "${net[@]}" --security "$tmp/swarm/robot-5"
expect_refused other_domain "cannot create the writers" \
  --robot 1 --domain 79 --partition "$partition" "${udp[@]}" --security "$tmp/swarm/robot-1"
cp -r "$tmp/swarm/robot-1" "$tmp/wrong_key"
cp "$tmp/swarm/robot-2/key.pem" "$tmp/wrong_key/key.pem"
expect_refused wrong_key "is not the key of" --robot 1 "${net[@]}" --security "$tmp/wrong_key"
cp -r "$tmp/swarm/robot-1" "$tmp/foreign_cert"
cp "$tmp/foreign/robot-1/cert.pem" "$tmp/foreign_cert/cert.pem"
cp "$tmp/foreign/robot-1/key.pem" "$tmp/foreign_cert/key.pem"
expect_refused foreign_cert "not issued by security.identity_ca's authority" \
  --robot 1 "${net[@]}" --security "$tmp/foreign_cert"
echo_rc=0
timeout 60 "$dds" echo swarm/rules "${net[@]}" --security "$tmp/swarm/robot-5" --timeout 5 \
  > "$tmp/echo5.out" 2> "$tmp/echo5.err" || echo_rc=$?
[ "$echo_rc" -eq 1 ] && grep -q "cannot create the reader of swarm/rules" "$tmp/echo5.err" ||
  fail "swarm_dds echo with another swarm's permissions: exit $echo_rc, $(head -c 400 "$tmp/echo5.err")"

# --- helpers for the running swarm --------------------------------------------------
rules_from() { # rules_from NAME ORIGIN: rules robot NAME's control loop took from ORIGIN
  grep -c "\"event\":\"rule\",\"robot\":[0-9]*,\"origin\":$2," "$tmp/$1.out" || true
}
# wait_rules SECONDS NAME ORIGIN COUNT [NAME ORIGIN COUNT ...]
wait_rules() {
  local deadline=$(($(date +%s) + $1)) done_all
  shift
  while [ "$(date +%s)" -lt "$deadline" ]; do
    done_all=1
    local args=("$@")
    for ((i = 0; i < ${#args[@]}; i += 3)); do
      [ "$(rules_from "${args[i]}" "${args[i + 1]}")" -ge "${args[i + 2]}" ] || done_all=0
    done
    [ "$done_all" -eq 1 ] && return 0
    sleep 0.1
  done
  return 1
}
stop() { # stop PID...: SIGTERM and wait (the robots print their summary)
  for pid in "$@"; do kill "$pid" 2> /dev/null || true; done
  for pid in "$@"; do wait "$pid" 2> /dev/null || true; done
}
summary_of() { grep '"event":"summary"' "$tmp/$1.out" | tail -n 1; }
# capture_start NAME: tshark on lo into $tmp/NAME.pcapng (pid in capture_pid).
capture_start() {
  tshark -i lo -w "$tmp/$1.pcapng" -q > /dev/null 2> "$tmp/$1.tshark" &
  capture_pid=$!
  pids+=("$capture_pid")
  for _ in $(seq 200); do
    grep -q "Capturing on" "$tmp/$1.tshark" && return 0
    sleep 0.05
  done
  fail "tshark did not start: $(cat "$tmp/$1.tshark")"
}
capture_stop() {
  sleep 0.5
  kill -INT "$capture_pid" 2> /dev/null || true
  wait "$capture_pid" 2> /dev/null || true
}

# --- 2. valid identities exchange; the capture shows no payload ----------------------
capture_start secure
start_robot r1 --robot 1 "${net[@]}" --security "$tmp/swarm/robot-1" --rules 20 \
  --rule-period-ms 100 --wait-members 1 --rule-prediction "$marker" --run-s 120 --print-rules
r1=$robot_pid
start_robot r2 --robot 2 "${net[@]}" --security "$tmp/swarm/robot-2" --rules 20 \
  --rule-period-ms 100 --wait-members 1 --rule-prediction "$marker" --run-s 120 --print-rules
r2=$robot_pid
monitor_rc=0
timeout 90 "$dds" echo swarm/rules "${net[@]}" --security "$tmp/swarm/monitor" --count 5 \
  --timeout 60 > "$tmp/monitor.out" 2> "$tmp/monitor.err" || monitor_rc=$?
[ "$monitor_rc" -eq 0 ] && [ "$(grep -c '"prediction":873.1640625' "$tmp/monitor.out")" -eq 5 ] ||
  fail "the monitor identity read: exit $monitor_rc, $(head -c 400 "$tmp/monitor.out") $(head -c 400 "$tmp/monitor.err")"
wait_rules 60 r1 2 20 r2 1 20 || fail "valid robots: r1 took $(rules_from r1 2)/20 of r2's rules, r2 $(rules_from r2 1)/20 of r1's"
stop "$r1" "$r2"
capture_stop
/usr/bin/python3 - "$(summary_of r1)" "$(summary_of r2)" << 'PY' || fail "valid robots' summaries"
import json, sys
for text, other in zip(sys.argv[1:], ("2", "1")):
    s = json.loads(text)
    assert s["rules_by_origin"] == {other: 20}, s["rules_by_origin"]
    assert s["members"] == [int(other)], s["members"]
    assert s["estimates_received"] > 0 and s["states_received"] > 0, s
PY
[ "$failures" -eq 0 ] && echo "ok: robot-1 and robot-2 exchanged 20 rules each over DDS Security; the monitor read 5"

# check_capture NAME SECURE: the capture's verdict (python prints what it found).
check_capture() {
  local handshake_frames_with_topic
  handshake_frames_with_topic=$(tshark -r "$tmp/$1.pcapng" \
    -Y 'frame contains "swarm/rules" && !(frame contains "<grant")' 2> /dev/null | wc -l)
  tshark -r "$tmp/$1.pcapng" -T fields -e rtps.sm.id 2> /dev/null > "$tmp/$1.submessages"
  /usr/bin/python3 - "$tmp/$1.pcapng" "$tmp/$1.submessages" "$2" "$marker" \
    "$handshake_frames_with_topic" << 'PY'
import struct, sys
capture, submessages, secure, marker, topic_outside_handshake = sys.argv[1:]
data = open(capture, "rb").read()
pattern = struct.pack("<d", float(marker))
kinds = {}
for line in open(submessages):
    for kind in line.strip().split(","):
        if kind:
            kinds[kind] = kinds.get(kind, 0) + 1
found = {
    "bytes": len(data),
    "marker": data.count(pattern),
    "type_name": data.count(b"SharedRule"),
    "topic_frames_outside_handshake": int(topic_outside_handshake),
    "data_submessages": kinds.get("0x15", 0),
    "srtps_prefix": kinds.get("0x33", 0),
}
print("capture", found)
if secure == "yes":
    assert found["marker"] == 0, "a rule payload is in the clear"
    assert found["type_name"] == 0, "the type name is in the clear (discovery not encrypted)"
    assert found["topic_frames_outside_handshake"] == 0, "a topic name outside the handshake"
    assert found["srtps_prefix"] > 0, "no protected RTPS message was captured"
else:
    assert found["marker"] > 0 and found["type_name"] > 0 and found["data_submessages"] > 0, found
PY
}
check_capture secure yes || fail "the secure capture shows the swarm's traffic in the clear"
[ "$failures" -eq 0 ] && echo "ok: the secure capture holds no rule payload, type name or topic name in the clear"

# --- 3. under attack ---------------------------------------------------------------
start_robot r1b --robot 1 "${net[@]}" --security "$tmp/swarm/robot-1" --rules 20 \
  --rule-period-ms 200 --wait-members 1 --rule-prediction 641.25 --run-s 120 --print-rules
r1=$robot_pid
start_robot r2b --robot 2 "${net[@]}" --security "$tmp/swarm/robot-2" --rules 20 \
  --rule-period-ms 200 --wait-members 1 --rule-prediction 641.25 --run-s 120 --print-rules
r2=$robot_pid
start_robot plain3 --robot 3 "${net[@]}" --rules 40 --rule-period-ms 100 --run-s 120 --print-rules
plain3=$robot_pid
start_robot foreign3 --robot 3 "${net[@]}" --security "$tmp/foreign/robot-3" --rules 40 \
  --rule-period-ms 100 --run-s 120 --print-rules
foreign3=$robot_pid
echo_plain_rc=0 echo_foreign_rc=0 rogue_rc=0
timeout 60 "$dds" echo swarm/rules "${net[@]}" --timeout 10 > "$tmp/echo_plain.out" \
  2> "$tmp/echo_plain.err" &
echo_plain=$!
# Until it has heard 3 states (its fellow robot 3's), 60 s at most: the
# handshake with robot 3 of its own authority may take a while under load.
timeout 90 "$dds" echo swarm/state "${net[@]}" --security "$tmp/foreign/monitor" --count 3 \
  --timeout 60 > "$tmp/echo_foreign.out" 2> "$tmp/echo_foreign.err" &
echo_foreign=$!
timeout 60 "$dds" rogue "${net[@]}" --duration 6 --rate 50 > "$tmp/rogue.out" 2> "$tmp/rogue.err" ||
  rogue_rc=$?
# An insider: robot-3's valid identity in the rogue, whose writers carry the
# swarm's partition only, forging every robot id (its own among them).
insider_rc=0
# Both insiders first wait (10 s at most) until robots 1 and 2 have matched
# their writers: authenticated and discovered, however loaded the machine.
timeout 60 "$dds" rogue "${net[@]}" --security "$tmp/swarm/robot-3" --wait-readers 2 --duration 6 \
  --rate 50 > "$tmp/insider.out" 2> "$tmp/insider.err" || insider_rc=$?
# The insider again, now writing valid samples that claim robot 2.
timeout 60 "$dds" rogue "${net[@]}" --security "$tmp/swarm/robot-3" --impersonate 2 --wait-readers 2 \
  --duration 4 --rate 50 --flood 0 > "$tmp/impersonator.out" 2> "$tmp/impersonator.err" ||
  insider_rc=$?
# robot-3's identity cannot start a robot that claims to be robot 2.
expect_refused impersonation "robot-2 partition not found in rule" --robot 2 "${net[@]}" \
  --security "$tmp/swarm/robot-3"
wait "$echo_plain" || echo_plain_rc=$?
wait "$echo_foreign" || echo_foreign_rc=$?
wait_rules 60 r1b 2 20 r2b 1 20 ||
  fail "under attack: r1 took $(rules_from r1b 2)/20 of r2's rules, r2 $(rules_from r2b 1)/20 of r1's"
stop "$r1" "$r2" "$plain3" "$foreign3"
[ "$rogue_rc" -eq 0 ] || fail "the unauthenticated rogue exited $rogue_rc: $(head -c 300 "$tmp/rogue.err")"
[ "$insider_rc" -eq 0 ] || fail "the insider rogue exited $insider_rc: $(head -c 300 "$tmp/insider.err")"
# The attackers hear each other (so they were listening) but never the swarm.
/usr/bin/python3 - "$tmp/echo_plain.out" "$tmp/echo_foreign.out" << 'PY' ||
import json, sys
plain = [json.loads(line) for line in open(sys.argv[1]) if line.strip()]
foreign = [json.loads(line) for line in open(sys.argv[2]) if line.strip()]
# The rogue forges origins 1 and 2 too: the swarm's rules are told by their
# prediction, the marker (the attackers' is 100, the rogue's random).
swarm_rules = [s for s in plain if s.get("prediction") == 641.25]
from_robot_3 = [s for s in plain if s.get("origin_robot") == 3 and s.get("prediction") == 100]
foreign_robots = {s["robot"] for s in foreign if "robot" in s}
assert not swarm_rules, ("echo without an identity read the swarm's rules", swarm_rules[:2])
assert from_robot_3, "echo without an identity did not even read robot 3's rules"
assert foreign_robots == {3}, ("echo with another authority's identity read states of", sorted(foreign_robots))
print("ok: echo without an identity read none of the swarm's rules (%d of robot 3's and the "
      "rogue's), echo with another authority's identity only its fellow robot 3's states (%d)"
      % (len(plain), len(foreign)))
PY
  fail "what the attackers read: exit $echo_plain_rc/$echo_foreign_rc, $(head -c 300 "$tmp/echo_plain.err") $(head -c 300 "$tmp/echo_foreign.err")"
/usr/bin/python3 - "$(summary_of r1b)" "$(summary_of r2b)" "$(summary_of plain3)" \
  "$(summary_of foreign3)" << 'PY' || fail "summaries under attack"
import json, sys
r1, r2, plain, foreign = (json.loads(text) for text in sys.argv[1:])
insider = {"rules_rejected_by_kind": "origin is not the sender's authenticated robot",
           "estimates_rejected_by_kind": "robot id is not the sender's authenticated robot",
           "states_rejected_by_kind": "robot id is not the sender's authenticated robot"}
for s, other in ((r1, "2"), (r2, "1")):
    assert s["rules_by_origin"] == {other: 20}, ("a valid robot took", s["rules_by_origin"])
    assert s["members"] == [int(other)], ("members", s["members"])
# The insider's samples arrive (its identity is valid): robot 1 refuses
# every one that claims robot 2 as not its sender's (robot 2 refuses them
# as claiming its own id).
for counts, identity_kind in insider.items():
    assert r1[counts][identity_kind] > 0, ("robot 1 did not refuse the impersonation", counts, r1[counts])
for s in (plain, foreign):
    assert s["rules_by_origin"] == {} and s["members"] == [], ("an attacker read", s)
    assert s["estimates_received"] == 0 and s["states_received"] == 0, ("an attacker read", s)
    assert s["rules_published"] == 40, ("the attacker did not publish", s)
PY
[ "$failures" -eq 0 ] && echo "ok: no identity / another authority: read nothing of the swarm and delivered nothing; the insider's forgeries were all refused"

# --- 4. control: the same exchange in the clear ----------------------------------------
plain_net=(--domain 79 --partition "$partition" "${udp[@]}")
impersonator_rc=0
capture_start plain
start_robot p1 --robot 1 "${plain_net[@]}" --rules 20 --rule-period-ms 100 --wait-members 1 \
  --rule-prediction "$marker" --run-s 120 --print-rules
p1=$robot_pid
start_robot p2 --robot 2 "${plain_net[@]}" --rules 20 --rule-period-ms 100 --wait-members 1 \
  --rule-prediction "$marker" --run-s 120 --print-rules
p2=$robot_pid
wait_rules 60 p1 2 20 p2 1 20 || fail "plain robots did not exchange their rules"
# Without security nothing tells the impersonator's samples from robot 2's.
timeout 60 "$dds" rogue "${plain_net[@]}" --impersonate 2 --count 30 --rate 50 --flood 0 \
  --wait-readers 2 > "$tmp/plain_impersonator.out" 2> "$tmp/plain_impersonator.err" ||
  impersonator_rc=$?
sleep 1
stop "$p1" "$p2"
capture_stop
[ "$impersonator_rc" -eq 0 ] || fail "the plain impersonator exited $impersonator_rc"
/usr/bin/python3 - "$(summary_of p1)" << 'PY' || fail "without security the impersonation should have worked"
import json, sys
s = json.loads(sys.argv[1])
assert s["rules_by_origin"].get("2", 0) > 20, s["rules_by_origin"]
print("ok: control: without security robot 1 took %d rules 'from robot 2' (20 real ones)"
      % s["rules_by_origin"]["2"])
PY
check_capture plain no || fail "the capture of the unprotected exchange does not show its payload"
[ "$failures" -eq 0 ] && echo "ok: control: without security the same capture shows the payload and the type name"

finish_checks "all DDS Security checks passed"
