# SPDX-License-Identifier: Apache-2.0
# Shared part of the Debian 12 multi-arch cross toolchain files (aarch64.cmake,
# armhf.cmake). The caller sets PIROUETTE_CROSS_TRIPLET (GNU triplet, also the
# multi-arch directory name), PIROUETTE_CROSS_PROCESSOR and PIROUETTE_CROSS_QEMU.
#
# Libraries come from Debian multi-arch -dev packages installed beside the
# amd64 ones (`apt install libfoo-dev:arm64`), so the "sysroot" is the real
# root `/` and CMAKE_LIBRARY_ARCHITECTURE selects /usr/lib/<triplet>.

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR ${PIROUETTE_CROSS_PROCESSOR})
set(CMAKE_LIBRARY_ARCHITECTURE ${PIROUETTE_CROSS_TRIPLET})

set(CMAKE_C_COMPILER ${PIROUETTE_CROSS_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${PIROUETTE_CROSS_TRIPLET}-g++)

# Search the multi-arch root for libraries, headers and CMake package configs,
# never host programs' directories for target artefacts. Because the root is
# `/`, what keeps x86_64 libraries out is CMAKE_LIBRARY_ARCHITECTURE (lib/<triplet>
# is searched, lib/x86_64-linux-gnu never is) plus the checks below.
set(CMAKE_FIND_ROOT_PATH /)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# pkg-config: only the target's .pc files plus the arch-independent ones
# (eigen3.pc lives in /usr/share/pkgconfig). PKG_CONFIG_LIBDIR replaces the
# default search path, so no x86_64 .pc file can be picked up.
set(ENV{PKG_CONFIG_LIBDIR}
  "/usr/lib/${PIROUETTE_CROSS_TRIPLET}/pkgconfig:/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
set(ENV{PKG_CONFIG_SYSROOT_DIR} "")
find_program(PKG_CONFIG_EXECUTABLE NAMES ${PIROUETTE_CROSS_TRIPLET}-pkg-config pkg-config)

# Run target binaries (ctest, gtest_discover_tests, try_run) under qemu-user.
# -L must be the multi-arch root `/`: libc6:<arch> installs the dynamic loader in
# /lib and libc in /lib/<triplet>. Pointing -L at /usr/<triplet> (the cross
# toolchain's own libc6-<arch>-cross, a different glibc build) mixes a loader
# from one glibc with libc from the other, and programs hang at start-up.
find_program(PIROUETTE_QEMU ${PIROUETTE_CROSS_QEMU})
if(PIROUETTE_QEMU)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${PIROUETTE_QEMU} -L /)
endif()

# The box runs only runtime components; host tools (mocap readers, training,
# renderer) need libraries Debian does not ship co-installable for the target.
set(PIROUETTE_HOST_TOOLS OFF CACHE BOOL "Build host-only tools (mocap readers, training, renderer)")

# No floating-point contraction (GCC's default for aarch64 is -ffp-contract=fast,
# which fuses a * b + c into one fmadd with a single rounding): the box then
# computes the same poses, bit for bit, as the x86-64 host (which has no FMA
# at the baseline ISA). firmware_replay_board_test checks it; the cost in
# instructions is in docs/firmware.md ("Cross builds").
set(CMAKE_C_FLAGS_INIT "-ffp-contract=off")
set(CMAKE_CXX_FLAGS_INIT "-ffp-contract=off")
