# Cross build for 64-bit ARM robots (Debian multiarch: the :arm64 -dev
# packages from scripts/setup-debian.sh live in /usr/lib/aarch64-linux-gnu).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(SWARM_TARGET_TRIPLET aarch64-linux-gnu)
include(${CMAKE_CURRENT_LIST_DIR}/debian-multiarch.cmake)
