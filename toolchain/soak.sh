#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The soak (a benchmark, not a unit test): the whole firmware run on the live
# sim board for N frame sets under ASan + UBSan (build/host-asan), with a
# 5 s trigger outage, a 3 s camera unplug and a burst of 30 overrunning frame
# sets injected (tests/firmware/soak_bench.cpp says what is checked). One
# process, nice 19, output to a file.
#
#   toolchain/soak.sh [FRAMES] [bench options: --paced, --warmup N, --max-seconds S, --rig, --model]
#   (paced: at the rig's 30 Hz in real time, 100000 sets = 56 min)
#
# Exit 0 when every check passed and LeakSanitizer found no leak.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
frames=${1:-100000}
shift || true
out=${PIROUETTE_SOAK_OUT:-$root/build/soak}
mkdir -p "$out"
log=$out/soak-$frames.log
cmake --preset host-asan >/dev/null
nice cmake --build build/host-asan -j2 --target firmware_soak_bench >/dev/null
bin=$root/build/host-asan/tests/firmware/firmware_soak_bench
echo "soak: $frames frame sets, log $log"
set +e
ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	/usr/bin/time -v nice -n 19 "$bin" --frames "$frames" --out "$out" "$@" >"$log" 2>&1
rc=$?
set -e
grep -E "^soak:|^  \[|^frames|^synchronous|^trigger outages|^paced|^deadline|^sink|Maximum resident|Elapsed|User time|LeakSanitizer|ERROR: AddressSanitizer|runtime error" "$log" || true
echo "soak: exit $rc (log $log)"
exit $rc
