#!/usr/bin/env bash
# swarm_pop end to end on a population that swarm_sim run --save-populations
# wrote: dump prints one JSON line per macro-classifier and a summary that
# counts them; check passes it. A classifier with a hostile rule's marker
# (prediction 6.66e66, checksum redone) fails check with exit 1 and its
# index, and so does one the codec refuses (NaN); a truncated copy, a copy
# with a flipped byte and a missing file exit 2 naming the file and the
# problem; bad usage exits 2.
#   swarm_pop_cli_test.sh SWARM_POP SWARM_SIM SCENARIOS_DIR
set -u
pop=$1
sim=$2
scenarios=$3
# shellcheck source=SCRIPTDIR/../support/cli_test_helpers.sh
source "$(dirname "${BASH_SOURCE[0]}")/../support/cli_test_helpers.sh"
cli_test_init

# run NAME ARGS...: swarm_pop ARGS, stdout in $tmp/NAME.out, stderr in
# $tmp/NAME.err, its exit code in rc.
run() { run_captured "$1" "$pop" "${@:2}"; }

# expect NAME CODE FRAGMENT ARGS...: swarm_pop ARGS exits CODE with FRAGMENT on stderr.
expect() { expect_exit_saying "$1" "$2" "$3" "$pop" "${@:4}"; }

"$sim" run --scenario "$scenarios/static.yaml" --controller xcsgd --episodes 3 --save-populations \
  --out "$tmp/run" --no-progress > "$tmp/sim.out" 2> "$tmp/sim.err" ||
  fail "swarm_sim run exited $?: $(tail -n 3 "$tmp/sim.err")"
population="$tmp/run/populations/seed1_robot0.swxcs"
[ -s "$population" ] || { fail "swarm_sim wrote no $population"; exit 1; }

run dump dump "$population"
[ "$rc" -eq 0 ] || fail "dump exited $rc: $(cat "$tmp/dump.err")"
/usr/bin/python3 - "$tmp/dump.out" "$population" << 'PY' || fail "dump output: $(head -c 600 "$tmp/dump.out")"
import json, math, re, sys
lines = [json.loads(text) for text in open(sys.argv[1]).read().splitlines()]
*classifiers, summary = lines
assert summary["file"] == sys.argv[2], summary
assert summary["condition_length"] == 22 and summary["actions"] == 7, summary
assert summary["macro_classifiers"] == len(classifiers) > 0, (summary, len(classifiers))
assert summary["micro_classifiers"] == sum(c["numerosity"] for c in classifiers), summary
assert [c["classifier"] for c in classifiers] == list(range(len(classifiers)))
for c in classifiers:
    assert re.fullmatch("[01#]{22}", c["condition"]), c
    assert 0 <= c["action"] < 7 and c["numerosity"] >= 1 and c["experience"] >= 0, c
    assert all(math.isfinite(c[k]) for k in ("prediction", "error", "fitness")), c
    assert 0 <= c["fitness"] <= 1 and c["error"] >= 0, c
    assert c["time_stamp"] <= summary["learner_time"], c
PY
[ "$failures" -eq 0 ] && echo "ok: dump: $(($(wc -l < "$tmp/dump.out") - 1)) classifier lines and the summary agree"

run check check "$population"
[ "$rc" -eq 0 ] || fail "check exited $rc: $(cat "$tmp/check.err")"
/usr/bin/python3 -c '
import json, sys
line = json.loads(open(sys.argv[1]).read())
assert line["ok"] is True and line["macro_classifiers"] > 0 and line["max_prediction"] == 1e6, line
' "$tmp/check.out" || fail "check output: $(cat "$tmp/check.out")"
[ "$failures" -eq 0 ] && echo "ok: check passes the saved population"

# A copy whose classifier 3 has FIELD = VALUE, with the checksum redone
# (the file stays intact): patch FIELD VALUE OUT.
patch() {
  /usr/bin/python3 - "$population" "$1" "$2" "$3" << 'PY'
import struct, sys, zlib
data = bytearray(open(sys.argv[1], "rb").read())
words, = struct.unpack_from("<H", data, 10)
policy, = struct.unpack_from("<H", data, 16)
record = 16 * words + 52 + 8 * policy
offset = {"prediction": 16 * words + 4, "error": 16 * words + 12}[sys.argv[2]]
struct.pack_into("<d", data, 32 + 3 * record + offset, float(sys.argv[3]))
struct.pack_into("<I", data, len(data) - 4, zlib.crc32(bytes(data[:-4])))
open(sys.argv[4], "wb").write(data)
PY
}
patch prediction 6.66e66 "$tmp/hostile.swxcs"
expect hostile 1 "hostile.swxcs: classifier 3: prediction 6.66e+66 beyond" check "$tmp/hostile.swxcs"
grep -q '"ok":false,"classifier":3' "$tmp/hostile.out" || fail "check output: $(cat "$tmp/hostile.out")"
run hostile_dump dump "$tmp/hostile.swxcs"
if [ "$rc" -ne 0 ] || ! grep -q '"classifier":3,.*"prediction":6.66e+66' "$tmp/hostile_dump.out"; then
  fail "dump of the hostile copy -> exit $rc: $(sed -n 4p "$tmp/hostile_dump.out")"
fi
run accepted check "$tmp/hostile.swxcs" --max-prediction 1e67
[ "$rc" -eq 0 ] || fail "check --max-prediction 1e67 of the hostile copy exited $rc"
patch error 2e6 "$tmp/error.swxcs"
expect error 1 "classifier 3: prediction error 2000000.0 outside [0, 1000000.0]" check "$tmp/error.swxcs"
patch prediction nan "$tmp/nan.swxcs"
expect nan 1 "nan.swxcs: classifier 3: NaN or infinite number" check "$tmp/nan.swxcs"
expect nan_dump 2 "nan.swxcs: classifier 3: NaN or infinite number" dump "$tmp/nan.swxcs"

# Corrupt and unreadable files.
head -c 1000 "$population" > "$tmp/truncated.swxcs"
expect truncated 2 "truncated.swxcs: truncated: 1000 bytes" check "$tmp/truncated.swxcs"
expect truncated_dump 2 "truncated.swxcs: truncated: 1000 bytes" dump "$tmp/truncated.swxcs"
head -c 20 "$population" > "$tmp/stub.swxcs"
expect stub 2 "stub.swxcs: truncated: 20 bytes" check "$tmp/stub.swxcs"
cp "$population" "$tmp/flipped.swxcs"
printf '\x5a' | dd of="$tmp/flipped.swxcs" bs=1 seek=100 conv=notrunc status=none
expect flipped 2 "flipped.swxcs: checksum mismatch (corrupt file)" check "$tmp/flipped.swxcs"
expect flipped_dump 2 "flipped.swxcs: checksum mismatch (corrupt file)" dump "$tmp/flipped.swxcs"
printf 'NOTAPOPULATION-at-all-but-long-enough-to-have-a-header' > "$tmp/text.swxcs"
expect text 2 "text.swxcs: not a population file (bad magic)" check "$tmp/text.swxcs"
expect missing 2 "missing.swxcs: cannot read the file: No such file or directory" \
  check "$tmp/missing.swxcs"
expect folder 2 "cannot read the file: Is a directory" dump "$tmp"
for name in hostile nan truncated flipped text; do  # one line of message, no crash
  if [ "$(wc -l < "$tmp/$name.err")" -ne 1 ] || grep -q "terminate\|Aborted" "$tmp/$name.err"; then
    fail "$name: $(cat "$tmp/$name.err")"
  fi
done

# Bad usage.
expect usage_none 2 "A subcommand is required"
expect usage_file 2 "FILE is required" dump
expect usage_flag 2 "--bogus" check "$population" --bogus
expect usage_bound 2 "--max-prediction" check "$population" --max-prediction 0
expect usage_dump_bound 2 "--max-prediction" dump "$population" --max-prediction 5

finish_checks "all swarm_pop checks passed"
