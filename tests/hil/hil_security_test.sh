#!/usr/bin/env bash
# swarm_sim hil --security (issue #10): the firmware processes and the
# plant's swarm monitor run with identities from make-swarm-security.sh; the
# robots share their rules (at least 95 % of the receptions, none rejected), the summary
# names the swarm's partition and says security is on, each robot's config
# and log show its identity; a folder without an identity for every robot,
# or whose governance covers another domain, is refused with exit 2.
#   hil_security_test.sh SWARM_SIM FIRMWARE_APP SCENARIOS_DIR MAKE_SWARM_SECURITY
set -u
sim=$1
firmware=$2
scenarios=$3
make_security=$4
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init
swarm="hilsec$$"
domain=71
"$make_security" init --out "$tmp/keys" --swarm "$swarm" --robots 3 --domain "$domain" > /dev/null ||
  fail "make-swarm-security.sh init failed"
hil_bus_prefix="hilsec$$" # hil NAME FLAGS...: cli_test_helpers.sh's run into $tmp/NAME

secure_run() { # secure_run NAME: the secure run into $tmp/NAME
  hil "$1" --robots 3 --episodes 6 --seed 4 --dds-domain "$domain" \
    --security "$tmp/keys" || fail "secure run $1 exited $?: $(tail -5 "$tmp/$1.stderr")"
}
# Every robot heard both others, or the robots (pairs) that did not, their
# failed handshakes (dds.peers_unauthorized) in brackets.
unheard() {
  /usr/bin/python3 - "$1" << 'PY'
import json, sys
robots = json.load(open(sys.argv[1]))["hil"]["robots"]
print(" ".join("%s(%s)" % (r["id"], r["loop"]["dds"].get("peers_unauthorized"))
               for r in robots if r["loop"]["dds"]["members"] != 2))
PY
}
run=a
secure_run a
missing=$(unheard "$tmp/a/summary.json")
if [ -n "$missing" ]; then
  # Fast DDS 2.9.1 now and then leaves a pair of secure participants
  # unauthenticated for good (README, "DDS Security": 2 in 84 runs before
  # session 18, 2 in about 90 in session 24): said, and run once more;
  # twice fails below.
  echo "note: robots $missing did not hear both others; the secure run once more"
  run=b
  secure_run b
fi
/usr/bin/python3 - "$tmp/$run/summary.json" "$swarm" << 'PY' || fail "secure run's summary"
import json, sys
hil = json.load(open(sys.argv[1]))["hil"]
assert hil["dds"]["security"] is True and hil["dds"]["partition"] == sys.argv[2], hil["dds"]
delivery = hil["rules_delivery"]
rejected = [robot["loop"]["dds"]["rules_rejected"] for robot in hil["robots"]]
# The identity binding never refuses a robot's own rules.
assert rejected == [0, 0, 0], ("rules rejected", rejected, delivery)
for robot in hil["robots"]:
    assert robot["loop"]["dds"]["members"] == 2, (robot["id"], robot["loop"]["dds"])
# Lock-step HIL delivers all the receptions with or without security,
# sanitizer builds included, since a robot takes in the swarm's rules at
# every decision period whatever it does (at its goal, in a safe stop),
# its DDS queue holds 1024 rules (256 before session 28), and the plant lets the
# last rules arrive before it stops the robots (README, "Rule sharing over
# DDS", sessions 24 and 28): at least 95 % here. The gaps inside each
# origin's sequence, rules DDS lost on the way, the rules each robot's full
# queue dropped and each robot's DDS counters (the queues' peaks among them)
# are named when it fails.
gaps = [robot["loop"]["dds"]["rules_lost_in_transit"] for robot in hil["robots"]]
drops = [robot["loop"]["dds"]["rules_dropped_incoming"] for robot in hil["robots"]]
peaks = [robot["loop"]["dds"]["rules_incoming_peak"] for robot in hil["robots"]]
# And what each robot's loop did meanwhile: safe stops, lock-step steps it
# missed, the plant's answer timeouts, the episodes it finished.
loops = [{"robot": r["id"], "safe_stop_steps": r["loop"]["safe_stop_steps"],
          "fault_entries": r["loop"]["fault_entries"], "sync_missed": r["loop"]["sync_missed"],
          "sync_timeouts": r["loop"]["sync_timeouts"], "response_timeouts": r["response_timeouts"],
          "decisions": r["loop"]["decisions"], "finished": r["loop"]["episodes_finished"],
          "over_bound": r["loop"]["rules_over_bound"], "dds": r["loop"]["dds"]}
         for r in hil["robots"]]
assert delivery["written"] > 0, delivery
assert delivery["received"] >= 0.95 * delivery["expected_receptions"], \
    (delivery, "gaps", gaps, "queue drops", drops, "loops", loops)
# The plant's monitor (its own identity) hears every robot's estimates and
# the rules the robots wrote (a robot whose sharing gate stayed shut writes
# none). The membership at the end is one liveliness sample (lease 2 s): a
# robot starved of CPU under a loaded CI machine can be missing from it for
# a moment, so it is only checked to name robots of the swarm.
heard = hil["swarm_heard"]
by_robot = {r["robot"]: r for r in heard["robots"]}
assert sorted(by_robot) == [1, 2, 3], heard
for robot, r in by_robot.items():
    assert r["estimates"] > 0, (robot, heard)
assert sum(r["rules"] for r in by_robot.values()) > 0, heard
assert heard["members_at_end"] and set(heard["members_at_end"]) <= {1, 2, 3}, heard
assert heard["rules_rejected"] == 0, heard
print("ok: secure HIL: %d rules written, %d of %d receptions, gaps %s, queue drops %s, "
      "queue peaks %s" % (delivery["written"], delivery["received"],
                          delivery["expected_receptions"], gaps, drops, peaks))
PY
grep -q "directory: \"$tmp/keys/robot-2\"" "$tmp/$run/hil/robot-2.yaml" ||
  fail "robot-2.yaml has no dds.security.directory: $(grep -A3 security "$tmp/$run/hil/robot-2.yaml")"
grep -q "security on (PKI-DH, Access-Permissions, AES-GCM-GMAC" "$tmp/$run/hil/robot-3.log" ||
  fail "robot 3's log does not say security is on: $(head -5 "$tmp/$run/hil/robot-3.log")"

expect_hil_refused "a robot without an identity" "robot-4: security.identity_ca: no such file" \
  --robots 4 --episodes 1 --dds-domain "$domain" --security "$tmp/keys"
expect_hil_refused "another domain" "covers DDS domain $domain, not --dds-domain 3" \
  --robots 3 --episodes 1 --dds-domain 3 --security "$tmp/keys"
expect_hil_refused "not a security folder" "has no swarm.conf" --robots 3 --episodes 1 --security "$tmp"

finish_checks "hil_security: all checks passed"
