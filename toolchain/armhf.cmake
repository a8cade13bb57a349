# SPDX-License-Identifier: Apache-2.0
# Debian 12 cross build for 32-bit ARM hard-float boards (ARMv7 + VFPv3-D16,
# Debian's armhf baseline: Raspberry Pi 2/3 on a 32-bit OS, BeagleBone, i.MX6).
#   apt: crossbuild-essential-armhf, qemu-user, lib*-dev:armhf (toolchain/setup-deps.sh armhf)
#   cmake --preset armhf   (or -DCMAKE_TOOLCHAIN_FILE=toolchain/armhf.cmake)
set(PIROUETTE_CROSS_TRIPLET arm-linux-gnueabihf)
set(PIROUETTE_CROSS_PROCESSOR armv7l)
set(PIROUETTE_CROSS_QEMU qemu-arm)
include(${CMAKE_CURRENT_LIST_DIR}/cross-debian.cmake)
