#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Proves that failures fail: builds toolchain/canary (same helpers, Debug +
# ASan/UBSan) and asserts that ctest exits non-zero, that the failing-assertion,
# heap-use-after-free and signed-overflow canaries each fail for the expected
# reason, and that the control canary passes. Runs in well under a minute.
#   toolchain/check-failures-fail.sh [build-dir]     (default build/canary)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build/canary}
log=$build/ctest.log

cmake -S "$root/toolchain/canary" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug \
	-DPIROUETTE_SANITIZE=ON -DCMAKE_CXX_COMPILER_LAUNCHER="$root/toolchain/ccache.sh" >/dev/null
cmake --build "$build" -j2 >/dev/null

rc=0
ctest --test-dir "$build" --output-on-failure --timeout 60 -j2 >"$log" 2>&1 || rc=$?
failed=$(sed 's/^[0-9]*://' "$build/Testing/Temporary/LastTestsFailed.log" 2>/dev/null | sort | tr '\n' ' ' || true)

bad=0
expect() { # expect <what> <condition...>
	local what=$1; shift
	if "$@"; then echo "  ok: $what"; else echo "  FAILED: $what"; bad=1; fi
}
echo "check-failures-fail: canary results (ctest exit $rc; failed: ${failed:-none})"
expect "ctest exits non-zero when a test fails" test "$rc" -ne 0
expect "canary_control passes" grep -Eq "canary_control [.]+ +Passed" "$log"
for t in canary_assert canary_asan_use_after_free canary_ubsan_overflow; do
	expect "$t fails" bash -c "[[ ' $failed ' == *' $t '* ]]"
done
expect "failure reported as an assertion" grep -q "deliberate failure (toolchain/canary)" "$log"
expect "failure reported by ASan" grep -q "ERROR: AddressSanitizer: heap-use-after-free" "$log"
expect "failure reported by UBSan" grep -q "runtime error: signed integer overflow" "$log"
if [ "$bad" -ne 0 ]; then
	echo "check-failures-fail: the harness does NOT turn failures into a failing exit; see $log" >&2
	exit 1
fi
echo "check-failures-fail: ok (failures fail)"
