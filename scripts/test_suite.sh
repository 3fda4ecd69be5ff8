#!/usr/bin/env bash
# The whole test suite on this machine: installs what is missing, builds the
# `dev` preset (Debug, -Werror, AddressSanitizer + UBSan) and runs every test
# inside a private network namespace. Exit code: non-zero when anything fails.
#   scripts/test_suite.sh           everything
#   scripts/test_suite.sh --fast    without the tests labelled slow or multiprocess
set -euo pipefail
cd "$(dirname "$0")/.."
preset=dev
case "${1:-}" in
  "") ;;
  --fast) preset=dev-fast ;;
  *) echo "test_suite.sh: unknown option '$1' (use --fast or nothing)" >&2; exit 2 ;;
esac
bash scripts/setup-debian.sh --host
cmake --preset dev
cmake --build --preset dev
scripts/in-private-netns.sh ctest --preset "$preset"
