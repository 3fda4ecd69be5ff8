#!/usr/bin/env bash
# Installs every Debian 12 package this project needs: host tool chain and
# libraries, and the arm64/armhf multiarch packages plus qemu-user for the
# robots' cross builds. Idempotent: when everything is present it only checks
# and returns (a second or so). Run as root (or with sudo available).
#
#   scripts/setup-debian.sh            host and cross packages (default)
#   scripts/setup-debian.sh --host     host packages only
#   scripts/setup-debian.sh --check    report what is missing, install nothing
set -euo pipefail

mode=all
case "${1:-}" in
  "") ;;
  --host) mode=host ;;
  --check) mode=check ;;
  -h | --help) sed -n '2,9p' "$0"; exit 0 ;;
  *) echo "setup-debian.sh: unknown option '$1' (use --host, --check or nothing)" >&2; exit 2 ;;
esac

host_packages=(
  # build tools
  build-essential cmake ninja-build pkg-config git ca-certificates
  clang clang-format clang-tidy libclang-rt-14-dev lld
  # libraries (ENGINEERING.md, "Dependencies")
  libeigen3-dev libgtest-dev libgmock-dev googletest libbenchmark-dev
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools libssl-dev
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libreaderwriterqueue-dev libosrf-testing-tools-cpp-dev
  # tools used by tests, CI and the experiment scripts
  python3 python3-matplotlib can-utils iproute2 util-linux procps
  rt-tests tshark openssl
)

# Cross builds: compilers, emulator, and the target-architecture -dev packages
# (Debian multiarch). Eigen, CLI11, nlohmann-json and readerwriterqueue are
# architecture-independent headers and come with the host list above.
cross_tools=(g++-aarch64-linux-gnu g++-arm-linux-gnueabihf qemu-user binfmt-support)
cross_libs_common=(libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp0.7 libfmt-dev libspdlog-dev)
cross_libs_arm64=(libfastrtps-dev libfastcdr-dev libssl-dev libtinyxml2-dev libfoonathan-memory-dev)
cross_libs_armhf=(libfastrtps-dev libfastcdr-dev libssl-dev libtinyxml2-dev libfoonathan-memory-dev)

wanted=("${host_packages[@]}")
if [ "$mode" != host ]; then
  wanted+=("${cross_tools[@]}")
  for p in "${cross_libs_common[@]}" "${cross_libs_arm64[@]}"; do wanted+=("$p:arm64"); done
  for p in "${cross_libs_common[@]}" "${cross_libs_armhf[@]}"; do wanted+=("$p:armhf"); done
fi

native_arch=$(dpkg --print-architecture)

# A bare name means the native architecture (or an Architecture: all package).
is_installed() {
  local name=$1 status
  if [[ "$name" != *:* ]]; then
    status=$(dpkg-query -W -f='${db:Status-Status}' "$name:$native_arch" 2>/dev/null || true)
    [ "$status" = installed ] && return 0
  fi
  status=$(dpkg-query -W -f='${db:Status-Status}' "$name" 2>/dev/null || true)
  [ "$status" = installed ]
}

missing_packages() {
  local p
  for p in "${wanted[@]}"; do
    is_installed "$p" || printf '%s\n' "$p"
  done
}

mapfile -t missing < <(missing_packages)
if [ "$mode" = check ]; then
  if [ "${#missing[@]}" -eq 0 ]; then echo "setup-debian.sh: everything is installed"; exit 0; fi
  printf 'setup-debian.sh: missing: %s\n' "${missing[*]}"; exit 1
fi
if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup-debian.sh: all ${#wanted[@]} packages present"
  exit 0
fi

as_root=()
[ "$(id -u)" -eq 0 ] || as_root=(sudo)
export DEBIAN_FRONTEND=noninteractive

if [ "$mode" = all ]; then
  for arch in arm64 armhf; do
    if ! dpkg --print-foreign-architectures | grep -qx "$arch"; then
      "${as_root[@]}" dpkg --add-architecture "$arch"
    fi
  done
fi

echo "setup-debian.sh: installing ${#missing[@]} packages: ${missing[*]}"
"${as_root[@]}" apt-get update -q
"${as_root[@]}" apt-get install -y -q --no-remove "${missing[@]}"

mapfile -t still_missing < <(missing_packages)
if [ "${#still_missing[@]}" -ne 0 ]; then
  echo "setup-debian.sh: could not install: ${still_missing[*]}" >&2
  exit 1
fi
echo "setup-debian.sh: done"
