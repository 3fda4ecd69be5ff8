#!/usr/bin/env bash
# swarm_can end to end on a simulated bus of its own (its files in this
# test's temporary folder): dump prints what send writes, in candump -L
# format; record, then replay --fast onto another dump, reproduces the same
# frames in order (and replay with the log's timing too); bad frames, bad
# URIs and malformed or missing logs exit 2 and name the problem; dump
# --count with nothing on the bus exits 1 when the timeout ends; a dump in
# another network namespace is on the same bus.
#   swarm_can_cli_test.sh SWARM_CAN
set -euo pipefail
can=$1
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init
export SWARM_CAN_SIM_DIR="$tmp/bus"
bus="swarm_can_cli_$$"

# start_receiver NAME ARGS...: runs `swarm_can ARGS` in the background with
# stdout in $tmp/NAME.out and stderr in $tmp/NAME.err, and waits until it has
# joined the bus (it says so on stderr), so that nothing sent later is missed.
start_receiver() {
  local name=$1
  shift
  "$can" "$@" > "$tmp/$name.out" 2> "$tmp/$name.err" &
  receiver_pid=$!
  pids+=("$receiver_pid")
  for _ in $(seq 100); do
    grep -q '^swarm_can: \(dumping\|recording\)' "$tmp/$name.err" && return 0
    kill -0 "$receiver_pid" 2> /dev/null || break
    sleep 0.05
  done
  fail "$name did not start: $(cat "$tmp/$name.err")"
  return 1
}

# finish NAME PID: waits for the receiver, sets rc to its exit code.
finish() {
  rc=0
  wait "$2" || rc=$?
}

# frames FILE: the frame field (ID#DATA) of each candump line.
frames() { awk '{print $3}' "$1"; }

# --- send, dump ---------------------------------------------------------------
start_receiver dump1 dump --port "sim:${bus}_a" --count 2 --timeout 5
dump1=$receiver_pid
"$can" send --port "sim:${bus}_a" 123#DEADBEEF || fail "send 123#DEADBEEF exited $?"
"$can" send --port "sim:${bus}_a" 1F334455#11.22.33 || fail "send 1F334455#11.22.33 exited $?"
finish dump1 "$dump1"
[ "$rc" -eq 0 ] || fail "dump --count 2 exited $rc: $(cat "$tmp/dump1.err")"
[ "$(wc -l < "$tmp/dump1.out")" -eq 2 ] || fail "dump printed $(wc -l < "$tmp/dump1.out") lines, want 2"
line_pattern="^\([0-9]{10}\.[0-9]{6}\) ${bus}_a "
grep -Eq "${line_pattern}123#DEADBEEF\$" <(sed -n 1p "$tmp/dump1.out") ||
  fail "first dump line: $(sed -n 1p "$tmp/dump1.out")"
grep -Eq "${line_pattern}1F334455#112233\$" <(sed -n 2p "$tmp/dump1.out") ||
  fail "second dump line: $(sed -n 2p "$tmp/dump1.out")"
[ "$failures" -eq 0 ] && echo "ok: dump prints the frames send writes, as candump -L lines"

# --- record, replay -------------------------------------------------------------
sent=(100#01 7FF#0102030405060708 1ABCDEF0# 0A1#R 12345678#R4 321#CAFE)
start_receiver record record --port "sim:${bus}_b" --out "$tmp/recorded.log" --count ${#sent[@]} \
  --timeout 10
recorder=$receiver_pid
for frame in "${sent[@]}"; do
  "$can" send --port "sim:${bus}_b" "$frame" || fail "send $frame exited $?"
done
finish record "$recorder"
[ "$rc" -eq 0 ] || fail "record exited $rc: $(cat "$tmp/record.err")"
printf '%s\n' "${sent[@]}" > "$tmp/sent.frames"
frames "$tmp/recorded.log" > "$tmp/recorded.frames"
cmp -s "$tmp/sent.frames" "$tmp/recorded.frames" ||
  fail "recorded frames differ from the sent ones: $(tr '\n' ' ' < "$tmp/recorded.frames")"

for mode in --fast timed; do
  start_receiver "replayed$mode" dump --port "sim:${bus}_c" --count ${#sent[@]} --timeout 10
  dumper=$receiver_pid
  if [ "$mode" = --fast ]; then
    "$can" replay --port "sim:${bus}_c" "$tmp/recorded.log" --fast || fail "replay --fast exited $?"
  else
    "$can" replay --port "sim:${bus}_c" "$tmp/recorded.log" || fail "replay exited $?"
  fi
  finish "replayed$mode" "$dumper"
  [ "$rc" -eq 0 ] || fail "dump of replay ($mode) exited $rc: $(cat "$tmp/replayed$mode.err")"
  frames "$tmp/replayed$mode.out" > "$tmp/replayed$mode.frames"
  cmp -s "$tmp/sent.frames" "$tmp/replayed$mode.frames" ||
    fail "replay ($mode) gave other frames: $(tr '\n' ' ' < "$tmp/replayed$mode.frames")"
done
[ "$failures" -eq 0 ] && echo "ok: record, then replay (--fast and timed) reproduce the frames in order"

# --- bad input: exit 2 and a message naming the problem ---------------------------
expect_exit() {  # expect_exit CODE "FRAGMENT" ARGS...
  local want=$1 fragment=$2
  shift 2
  local got=0
  "$can" "$@" > "$tmp/out" 2> "$tmp/err" || got=$?
  if [ "$got" -ne "$want" ] || ! grep -qF -- "$fragment" "$tmp/err"; then
    fail "swarm_can $* -> exit $got, stderr: $(head -c 300 "$tmp/err") (wanted exit $want and '$fragment')"
  else
    echo "ok: exit $want: $(grep -F -m 1 -- "$fragment" "$tmp/err")"
  fi
}
expect_exit 2 "bad frame '12G#00': id is not hex" send --port "sim:${bus}_d" 12G#00
expect_exit 2 "odd number of hex digits" send --port "sim:${bus}_d" 123#ABC
expect_exit 2 "more than 8 data bytes" send --port "sim:${bus}_d" 123#112233445566778899
expect_exit 2 "standard id above 7FF" send --port "sim:${bus}_d" 800#00
expect_exit 2 "error frames cannot be sent" send --port "sim:${bus}_d" 20000040#0000000000000000
expect_exit 2 "cannot open port 'bogus:x'" send --port bogus:x 123#00
expect_exit 2 "cannot open port 'sim:bad/name'" dump --port sim:bad/name --count 1 --timeout 0.1
printf '(1436509052.249713) vcan0 123#00\n(1436509052.249714) vcan0 123#0\n' > "$tmp/malformed.log"
expect_exit 2 "malformed.log:2: odd number of hex digits" replay --port "sim:${bus}_d" "$tmp/malformed.log"
printf '(1436509052.249713) vcan0 123#00\n1436509052.249714 vcan0 124#00\n' > "$tmp/no_paren.log"
expect_exit 2 "no_paren.log:2: a line starts with '('" replay --port "sim:${bus}_d" "$tmp/no_paren.log" --fast
expect_exit 2 "missing.log:0: cannot open" replay --port "sim:${bus}_d" "$tmp/missing.log"
expect_exit 2 "--count" dump --port "sim:${bus}_d" --count 0
expect_exit 2 "cannot open for writing" record --port "sim:${bus}_d" --out "$tmp/no/such/dir.log" --timeout 0
# A malformed log sends nothing: the whole log is checked first.
start_receiver quiet dump --port "sim:${bus}_e" --count 1 --timeout 2
quiet=$receiver_pid
"$can" replay --port "sim:${bus}_e" "$tmp/malformed.log" --fast 2> /dev/null && fail "malformed log replayed"
finish quiet "$quiet"
[ "$rc" -eq 1 ] || fail "a malformed log reached the bus: $(cat "$tmp/quiet.out")"
# ... unless asked to skip bad lines.
start_receiver skipping dump --port "sim:${bus}_e" --count 1 --timeout 5
skipping=$receiver_pid
"$can" replay --port "sim:${bus}_e" "$tmp/malformed.log" --fast --skip-bad-lines 2> "$tmp/skip.err" ||
  fail "replay --skip-bad-lines exited $?"
finish skipping "$skipping"
[ "$rc" -eq 0 ] || fail "replay --skip-bad-lines sent nothing"
grep -qF "skipped $tmp/malformed.log:2:" "$tmp/skip.err" || fail "skipped line not reported: $(cat "$tmp/skip.err")"

# --- timeout ------------------------------------------------------------------------
expect_exit 1 "timeout: received 0 of 1 frames" dump --port "sim:${bus}_f" --count 1 --timeout 0.5
expect_exit 0 "" dump --port "sim:${bus}_f" --timeout 0.2  # no --count: the timeout just ends it
[ -s "$tmp/out" ] && fail "dump with nothing on the bus printed: $(cat "$tmp/out")"

# --- across network namespaces ------------------------------------------------------
# HIL runs each robot in its own network namespace; the bus is a file, so a
# dump in a fresh namespace (unshare -n: needs root) hears a send outside it.
if unshare -n true 2> /dev/null; then
  unshare -n "$can" dump --port "sim:${bus}_g" --count 1 --timeout 5 > "$tmp/netns.out" 2> "$tmp/netns.err" &
  netns_dump=$!
  pids+=("$netns_dump")
  for _ in $(seq 100); do
    grep -q '^swarm_can: dumping' "$tmp/netns.err" && break
    sleep 0.05
  done
  "$can" send --port "sim:${bus}_g" 42A#0102 || fail "send to the namespaced dump exited $?"
  finish netns "$netns_dump"
  [ "$rc" -eq 0 ] || fail "dump in its own network namespace exited $rc: $(cat "$tmp/netns.err")"
  grep -q ' 42A#0102$' "$tmp/netns.out" || fail "namespaced dump printed: $(cat "$tmp/netns.out")"
  [ "$failures" -eq 0 ] && echo "ok: a node in another network namespace is on the same bus"
else
  echo "skip: unshare -n not permitted here (needs root); the cross-namespace check did not run"
fi

finish_checks "all swarm_can checks passed"
