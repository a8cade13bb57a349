#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# The CLI convention (firmware/cli/command.h) on every command and
# subcommand the dispatcher knows (`pirouette help --commands`, the
# dispatcher's own tables, so a new command is walked without editing this
# file): `--help` prints a usage on stdout with exit 0 and nothing on stderr;
# an unknown option exits 2 with exactly one line on stderr and nothing on
# stdout. Then runtime failures: exit 1, one line, no OpenCV log line, a
# relative path names the directory it was resolved against.
# usage: cli_convention_test.sh PIROUETTE SOURCE_DIR
set -u
P=$1
SRC=$2
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
cd "$T" || exit 1
fails=0
ok() { echo "ok: $*"; }
bad() {
	echo "FAIL: $*"
	fails=$((fails + 1))
}
lines() { grep -c '' "$1"; }

mapfile -t CMDS < <("$P" help --commands)
[ "${#CMDS[@]}" -ge 10 ] && ok "help --commands lists ${#CMDS[@]} commands/subcommands" ||
	bad "help --commands lists only ${#CMDS[@]}: ${CMDS[*]}"
subs=0
for c in "${CMDS[@]}"; do
	# shellcheck disable=SC2086 # "sim render" is two words
	set -- $c
	[ $# -eq 2 ] && subs=$((subs + 1))
	timeout 30 "$P" "$@" --help >out 2>err
	rc=$?
	if [ $rc -eq 0 ] && [ -s out ] && [ ! -s err ] && grep -qi usage out; then
		ok "'$c --help': usage on stdout, exit 0"
	else
		bad "'$c --help': exit $rc, stdout $(lines out) lines, stderr $(lines err) lines: $(head -c 200 err)"
	fi
	timeout 30 "$P" "$@" --no-such-option >out 2>err
	rc=$?
	if [ $rc -eq 2 ] && [ "$(lines err)" -eq 1 ] && [ ! -s out ]; then
		ok "'$c --no-such-option': exit 2, one line: $(cat err)"
	else
		bad "'$c --no-such-option': exit $rc, stdout $(lines out) lines, stderr $(lines err) lines: $(head -c 300 err)"
	fi
done
[ "$subs" -ge 8 ] && ok "$subs subcommands walked" || bad "only $subs subcommands in help --commands"

# Usage errors without an option: one line, exit 2.
usage_case() { # usage_case CMD...
	timeout 30 "$P" "$@" >out 2>err
	rc=$?
	if [ $rc -eq 2 ] && [ "$(lines err)" -eq 1 ]; then ok "usage error '$*': exit 2, one line"; else
		bad "usage error '$*': exit $rc, $(lines err) lines: $(head -c 300 err)"
	fi
}
usage_case
usage_case sim
usage_case sim frobnicate
usage_case sim render synthetic
usage_case sim play
usage_case track rec
usage_case train
usage_case firmware
usage_case model inspect
usage_case mocap info
usage_case bench accuracy

# Runtime failures: exit 1, one line in the program's words, no OpenCV log
# line, relative paths with their directory.
runtime_case() { # runtime_case TEXT CMD...
	local text=$1
	shift
	timeout 60 "$P" "$@" >out 2>err
	rc=$?
	if [ $rc -eq 1 ] && [ "$(lines err)" -eq 1 ] && grep -qF -- "$text" err && ! grep -q 'OpenCV([0-9]\|^\[ *ERROR\|^\[ *WARN' err; then
		ok "runtime error '$*': exit 1, one line: $(cat err)"
	else
		bad "runtime error '$*': exit $rc, $(lines err) lines (want 1 with '$text'): $(head -c 400 err)"
	fi
}
runtime_case "no-such.yaml (relative to $T)" firmware --config no-such.yaml
runtime_case "no-such.yaml (relative to $T)" train no-such.yaml --out o
runtime_case "no-rig.yaml (relative to $T)" sim render synthetic --rig no-rig.yaml --out r1 --frames 2
printf 'frame_rate: [\n' >broken.yaml
runtime_case "broken.yaml" sim render synthetic --rig broken.yaml --out r2 --frames 2
runtime_case "no-such-recording" sim play no-such-recording
# A rig in metres: refused with the camera and the cause, once.
sed -e 's/7.2820590491867824e+02/7.2820590491867824e-01/g; s/3.5404401082410041e+03/3.5404401082410041e+00/g' \
	"$SRC/config/rigs/sim4.yaml" >metres.yaml
runtime_case "T looks like metres" sim render synthetic --rig metres.yaml --out r3 --frames 2

# A recording whose frames.csv is refused (the reader used to log the line
# and hand it back, so it was printed twice).
if "$P" sim render synthetic --rig "$SRC/config/rigs/sim4.yaml" --frames 2 --background-frames 2 --out rec \
	>/dev/null 2>&1; then
	runtime_case "no-model.bin (relative to $T)" track rec --model no-model.bin --out t1 --quiet
	awk -F, 'NR == 3 { $3 = "-5" } { print }' OFS=, rec/frames.csv >f && mv f rec/frames.csv
	runtime_case "frames.csv:3: trigger_ns" sim play rec
else
	bad "sim render of a 4-frame recording failed"
fi

[ $fails -eq 0 ] && echo "all ok" || echo "$fails failed"
exit $((fails > 0))
