# SPDX-License-Identifier: Apache-2.0
# Shared by the CLI test scripts (sourced after P and SRC are set): a
# temporary directory $T removed on exit, and the checks.
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
check() { # check WHAT COND...
	local what=$1
	shift
	if "$@"; then echo "ok: $what"; else echo "FAIL: $what"; fails=$((fails + 1)); fi
}
lines() { wc -l <"$1" | tr -d ' '; }
# expect_fail RC TEXT CMD...: exits with RC (within 120 s) and prints TEXT on stderr.
expect_fail() {
	local rc=$1 text=$2
	shift 2
	timeout 120 "$@" >"$T/out" 2>"$T/err"
	local got=$?
	if [ "$got" -eq "$rc" ] && grep -qF -- "$text" "$T/err"; then
		echo "ok: refused ($rc): $text"
	else
		echo "FAIL: expected exit $rc and '$text' from: $*"
		echo "  got exit $got, stderr:"
		grep -v "info:" "$T/err" | sed 's/^/    /' | head -5
		fails=$((fails + 1))
	fi
}
# The last line of every script: the count, and the exit status.
finish() {
	echo "$fails failure(s)"
	exit $((fails > 0))
}
