#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs, with apt, exactly what each build preset needs. Idempotent: a
# second run installs nothing and takes seconds.
#   toolchain/setup-deps.sh host      host build, tests, tools, benchmarks
#   toolchain/setup-deps.sh aarch64   + aarch64 cross compiler, arm64 -dev libs, qemu
#   toolchain/setup-deps.sh armhf     + armhf cross compiler, armhf -dev libs, qemu
#   toolchain/setup-deps.sh package   + what toolchain/package.sh --check needs (mmdebstrap, systemd-analyze)
set -euo pipefail

host_pkgs=(build-essential cmake ninja-build ccache pkg-config git
  libeigen3-dev libopencv-dev libsodium-dev libgpiod-dev gpiod libcamera-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev liblo-dev liblo-tools
  clang-14 libclang-rt-14-dev clang-format-14 valgrind can-utils
  libopenblas-serial-dev libmosquitto-dev mosquitto mosquitto-clients libspng-dev)
# libopenblas-serial-dev: host-only (tracker/learn's GPLVM products, runtime
# AVX2/AVX-512 dispatch, docs/learning.md); serial so it never starts threads.
# Libraries the box itself links (multi-arch -dev packages that co-install).
# Eigen is header-only and Architecture: all, so the host entry covers every
# target (asking for libeigen3-dev:arm64 never reads as installed).
# libspng-dev: the replay board's PNG decoder on targets without OpenCV imgcodecs.
target_libs=(libopencv-core-dev libopencv-imgproc-dev libsodium-dev
  libgpiod-dev libcamera-dev libmosquitto-dev libspng-dev libgtest-dev libgmock-dev libbenchmark-dev)

want=("${host_pkgs[@]}")
archs=()
for preset in "${@:-host}"; do
  case "$preset" in
    host) ;;
    aarch64) archs+=(arm64); want+=(crossbuild-essential-arm64 qemu-user) ;;
    armhf) archs+=(armhf); want+=(crossbuild-essential-armhf qemu-user) ;;
    package) want+=(mmdebstrap systemd dpkg-dev) ;;
    *) echo "setup-deps: unknown preset '$preset' (expected host, aarch64, armhf or package)" >&2; exit 2 ;;
  esac
done
for a in "${archs[@]}"; do
  for p in "${target_libs[@]}"; do want+=("$p:$a"); done
done

missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO=sudo
for a in "${archs[@]}"; do
  dpkg --print-foreign-architectures | grep -qx "$a" || $SUDO dpkg --add-architecture "$a"
done
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
