#!/usr/bin/env bash
# xcs_bench's bad-input paths: each must exit with code 2 and name what is
# wrong (the flag, or the file and line). Also one good run whose last line
# is the JSON summary with the documented fields.
#   xcs_bench_cli_test.sh XCS_BENCH MAZES_DIR
set -u
bench=$1
mazes=$2
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init

expect_usage_error() {  # expect_usage_error "FRAGMENT" ARGS...
  local fragment=$1
  shift
  "$bench" "$@" > "$tmp/out" 2> "$tmp/err"
  local rc=$?
  if [ "$rc" -ne 2 ] || ! grep -qF -- "$fragment" "$tmp/err"; then
    fail "xcs_bench $* -> exit $rc, stderr: $(head -c 300 "$tmp/err") (wanted exit 2 and '$fragment')"
  else
    echo "ok: xcs_bench $* -> exit 2: $(head -n 1 "$tmp/err")"
  fi
}

expect_usage_error "--bits" mux --bits 7
expect_usage_error "--pop" mux --pop 0
expect_usage_error "--pop" mux --pop many
expect_usage_error "--p-hash" mux --p-hash 1.5
expect_usage_error "--gradient" mux --gradient maybe
expect_usage_error "--selection" mux --selection best
expect_usage_error "--frobnicate" mux --frobnicate 3
expect_usage_error "--problems" mux --problems -5
expect_usage_error "--trials" maze "$mazes/maze4.txt" --trials 0
expect_usage_error "--bits" maze "$mazes/maze4.txt" --bits 4
expect_usage_error "$tmp/missing.txt: cannot open file" maze "$tmp/missing.txt"
printf '' > "$tmp/empty.txt"
expect_usage_error "$tmp/empty.txt:1: empty grid" maze "$tmp/empty.txt"
printf '**F\n*\n' > "$tmp/ragged.txt"
expect_usage_error "$tmp/ragged.txt:2: row has 1 cells" maze "$tmp/ragged.txt"
printf '**F\n*Z*\n' > "$tmp/char.txt"
expect_usage_error "$tmp/char.txt:2: unknown character 'Z'" maze "$tmp/char.txt"
printf '***\n***\n' > "$tmp/nofood.txt"
expect_usage_error "$tmp/nofood.txt:1: grid has no food" maze "$tmp/nofood.txt"
printf 'OOF\nOOG\n' > "$tmp/nofree.txt"
expect_usage_error "$tmp/nofree.txt:1: grid has no free cell" maze "$tmp/nofree.txt"
expect_usage_error "" nothing

# A good run: the last stdout line is one JSON object with the fields users read.
"$bench" maze "$mazes/woods1.txt" --trials 50 --pop 200 --seed 3 > "$tmp/out" 2> "$tmp/err"
rc=$?
if [ "$rc" -ne 0 ] || ! tail -n 1 "$tmp/out" | python3 -c '
import json, sys
r = json.loads(sys.stdin.read())
for key in ("env", "seed", "N", "trials", "gradient", "final_steps", "optimal_steps",
            "macro_classifiers", "env_steps_per_s", "wall_s", "peak_rss_kb"):
    assert key in r, key
assert r["env"] == "woods1" and r["seed"] == 3 and r["N"] == 200 and r["trials"] == 50
assert abs(r["optimal_steps"] - 1.6875) < 1e-9
'; then
  fail "good maze run (exit $rc): $(tail -n 1 "$tmp/out")"
fi
"$bench" mux --bits 6 --problems 200 --seed 4 > "$tmp/out" 2> "$tmp/err"
rc=$?
if [ "$rc" -ne 0 ] || ! tail -n 1 "$tmp/out" | python3 -c '
import json, sys
r = json.loads(sys.stdin.read())
for key in ("env", "seed", "N", "problems", "gradient", "final_accuracy", "macro_classifiers",
            "explore_problems_per_s", "wall_s", "peak_rss_kb"):
    assert key in r, key
assert r["env"] == "mux6" and r["problems"] == 200 and 0.0 <= r["final_accuracy"] <= 1.0
'; then
  fail "good mux run (exit $rc): $(tail -n 1 "$tmp/out")"
fi

echo "$((19 - failures)) passed, $failures failed"
[ "$failures" -eq 0 ]
