# shellcheck shell=bash
# shellcheck disable=SC2154 # robot, sim, firmware, scenarios and hil_bus_prefix: set by the sourcing script
# Helpers the command-line tools' shell tests share (bash; sourced, not run).
# A test script sources it by a path relative to itself, so that ctest can
# run the script from the source tree whatever the working folder:
#   source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
#   cli_test_init
# and ends with `finish_checks "all TOOL checks passed"`.

# cli_test_init: a fresh temporary folder in tmp, removed on exit together
# with the background processes listed in pids (add them with pids+=("$!"));
# failures counts the failed checks.
cli_test_init() {
  tmp=$(mktemp -d)
  pids=()
  failures=0
  trap cli_test_cleanup EXIT
}

cli_test_cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2> /dev/null || true; done
  rm -rf "$tmp"
}

# fail MESSAGE...: reports a failed check and counts it; the script goes on.
fail() {
  echo "FAIL: $*"
  failures=$((failures + 1))
}

# finish_checks MESSAGE: exits 1 with the number of failures if a check
# failed, else prints MESSAGE.
finish_checks() {
  if [ "$failures" -ne 0 ]; then
    echo "$failures failure(s)"
    exit 1
  fi
  echo "$1"
}

# json FILE EXPRESSION: prints the Python EXPRESSION evaluated with d, the
# JSON value in FILE.
json() {
  python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"
}

# run_captured NAME COMMAND [ARGS...]: runs COMMAND with stdout in
# $tmp/NAME.out and stderr in $tmp/NAME.err; its exit code in rc.
run_captured() {
  local name=$1
  shift
  rc=0
  "$@" > "$tmp/$name.out" 2> "$tmp/$name.err" || rc=$?
}

# expect_exit_saying NAME CODE FRAGMENT COMMAND [ARGS...]: COMMAND (run as
# run_captured NAME) must exit with CODE and say FRAGMENT on stderr; prints
# "ok: exit CODE: " and the first stderr line, or fails naming the program
# (COMMAND's file name) and ARGS.
expect_exit_saying() {
  local name=$1 code=$2 fragment=$3
  shift 3
  local program
  program=$(basename "$1")
  run_captured "$name" "$@"
  shift
  if [ "$rc" -ne "$code" ] || ! grep -qF -- "$fragment" "$tmp/$name.err"; then
    fail "$program $* -> exit $rc, stderr: $(head -c 300 "$tmp/$name.err") (wanted exit $code and '$fragment')"
  else
    echo "ok: exit $code: $(head -n 1 "$tmp/$name.err")"
  fi
}

# start_robot NAME ARGS...: the stand-in robot "$robot" (swarm_test_robot)
# with ARGS in the background, stdout in $tmp/NAME.out and stderr in
# $tmp/NAME.err, its pid in robot_pid (and pids); waits up to 15 s for its
# "ready" line, and fails if it exits or never gets there.
start_robot() {
  local name=$1
  shift
  "$robot" "$@" > "$tmp/$name.out" 2> "$tmp/$name.err" &
  robot_pid=$!
  pids+=("$robot_pid")
  for _ in $(seq 300); do
    grep -q '"event":"ready"' "$tmp/$name.out" && return 0
    kill -0 "$robot_pid" 2> /dev/null || break
    sleep 0.05
  done
  fail "robot $name did not start: $(cat "$tmp/$name.err")"
  return 1
}

# hil NAME FLAGS...: swarm_sim hil ("$sim", with "$firmware" and the
# scenario "$scenarios/u_trap.yaml") into $tmp/NAME, buses named
# $hil_bus_prefix-NAME, stdout and stderr in $tmp/NAME.stdout and .stderr.
hil() {
  local name=$1
  shift
  "$sim" hil --scenario "$scenarios/u_trap.yaml" --firmware "$firmware" --out "$tmp/$name" \
    --no-progress --bus-prefix "$hil_bus_prefix-$name" "$@" > "$tmp/$name.stdout" 2> "$tmp/$name.stderr"
}

# expect_hil_refused WHAT PATTERN FLAGS...: `hil bad FLAGS...` exits 2 and
# its stderr has PATTERN.
expect_hil_refused() {
  local what=$1 pattern=$2
  shift 2
  hil bad "$@"
  local code=$?
  [ "$code" -eq 2 ] || fail "$what: exit $code, want 2"
  grep -q -- "$pattern" "$tmp/bad.stderr" || fail "$what: stderr does not say '$pattern': $(cat "$tmp/bad.stderr")"
}
