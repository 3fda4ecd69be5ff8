#!/usr/bin/env bash
# Fails when a C++ source of the project is not clang-format clean.
#   scripts/check-format.sh          check (exit 1 and a diff summary)
#   scripts/check-format.sh --fix    rewrite the files in place
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(find core drivers transport sim firmware_app tests bench \
  -path tests/tools/fixtures -prune -o \( -name '*.hpp' -o -name '*.cpp' -o -name '*.h' \) -print | sort)
if [ "${1:-}" = --fix ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
if ! clang-format --dry-run --Werror "${files[@]}" 2>/tmp/swarm-format.$$; then
  grep -E '^[^ ].*: (error|warning)' /tmp/swarm-format.$$ | cut -d: -f1 | sort -u | sed 's/^/not formatted: /' >&2
  rm -f /tmp/swarm-format.$$
  echo "run scripts/check-format.sh --fix" >&2
  exit 1
fi
rm -f /tmp/swarm-format.$$
echo "clang-format: ${#files[@]} files clean"
