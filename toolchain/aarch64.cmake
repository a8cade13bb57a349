# SPDX-License-Identifier: Apache-2.0
# Debian 12 cross build for 64-bit ARM boards (Raspberry Pi 4/5, Jetson, i.MX8).
#   apt: crossbuild-essential-arm64, qemu-user, lib*-dev:arm64 (toolchain/setup-deps.sh aarch64)
#   cmake --preset aarch64   (or -DCMAKE_TOOLCHAIN_FILE=toolchain/aarch64.cmake)
set(PIROUETTE_CROSS_TRIPLET aarch64-linux-gnu)
set(PIROUETTE_CROSS_PROCESSOR aarch64)
set(PIROUETTE_CROSS_QEMU qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/cross-debian.cmake)
