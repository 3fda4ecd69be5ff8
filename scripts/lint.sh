#!/usr/bin/env bash
# clang-tidy (.clang-tidy: bugprone-*, performance-*, modernize-*) on the
# project's own sources, its tests and its benchmarks, using a build tree's
# compile_commands.json.
#   scripts/lint.sh [BUILD_DIR]     default build/dev
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/dev}
if [ ! -f "$build/compile_commands.json" ]; then
  echo "lint.sh: $build/compile_commands.json not found; configure that build first" >&2
  exit 2
fi
mapfile -t sources < <(find core drivers transport sim firmware_app tests bench -name '*.cpp' | sort)
echo "clang-tidy: ${#sources[@]} files"
run-clang-tidy -quiet -p "$build" -j 2 "${sources[@]/#/$PWD/}" > /tmp/swarm-tidy.$$ 2>&1 || {
  grep -E 'warning:|error:' /tmp/swarm-tidy.$$ | sort -u | head -100 >&2
  rm -f /tmp/swarm-tidy.$$
  echo "lint.sh: clang-tidy found problems" >&2
  exit 1
}
rm -f /tmp/swarm-tidy.$$
echo "clang-tidy: clean"
