# Shared part of the Debian multiarch toolchain files. Expects
# SWARM_TARGET_TRIPLET (for example aarch64-linux-gnu).
set(CMAKE_C_COMPILER ${SWARM_TARGET_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${SWARM_TARGET_TRIPLET}-g++)
set(CMAKE_LIBRARY_ARCHITECTURE ${SWARM_TARGET_TRIPLET})

# Libraries and package configs only from the target's multiarch folders;
# headers from /usr/include are shared by all architectures (Multi-Arch: same).
set(CMAKE_FIND_ROOT_PATH /usr/${SWARM_TARGET_TRIPLET})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
set(CMAKE_PREFIX_PATH /usr/lib/${SWARM_TARGET_TRIPLET}/cmake)

# pkg-config must look at the target's .pc files, or Fast DDS's OpenSSL
# dependency resolves to the host's (ENGINEERING.md, "Dependencies").
set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${SWARM_TARGET_TRIPLET}/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")

# Tests run through qemu-user (from scripts/setup-debian.sh). `-L /` makes
# the target's loader and libc the multiarch ones (libc6:arm64 / libc6:armhf,
# the same Debian release as every other target library the tests link).
# The cross toolchain's own copy under /usr/${SWARM_TARGET_TRIPLET} is an
# older build: with it, every std::thread and every fork() child crashes
# under qemu-user 7.2 (a ten-line program shows it).
if(CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L /)
else()
  set(CMAKE_CROSSCOMPILING_EMULATOR qemu-arm -L /)
endif()
