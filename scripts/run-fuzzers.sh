#!/usr/bin/env bash
# Builds the libFuzzer targets (preset `fuzz`) and runs each for a bounded
# time from its seed corpus in tests/fuzz/corpus/. Fails on any crash, hang
# or sanitizer report.
#   scripts/run-fuzzers.sh [SECONDS_EACH]     default 30
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
cmake --preset fuzz > /dev/null
mapfile -t targets < <(sed -n 's/^swarm_add_fuzzer(\([a-z_0-9]*\) .*/\1/p' tests/fuzz/CMakeLists.txt)
cmake --build --preset fuzz --target "${targets[@]}"
for target in "${targets[@]}"; do
  corpus_name=${target#fuzz_}
  work=build/fuzz/corpus/$corpus_name
  mkdir -p "$work" build/fuzz/artifacts
  echo "fuzz: $target for ${seconds}s"
  build/fuzz/tests/fuzz/$target -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 \
    -print_final_stats=1 \
    -artifact_prefix=build/fuzz/artifacts/ "$work" "tests/fuzz/corpus/$corpus_name" 2>&1 | tail -n 12
  [ "${PIPESTATUS[0]}" -eq 0 ] || { echo "fuzz: $target FAILED" >&2; exit 1; }
done
echo "fuzz: ${#targets[@]} targets ran ${seconds}s each without a failure"
