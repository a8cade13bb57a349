#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The README's main command: installs what the host build needs, builds the
# host-release preset and runs the most complete end-to-end thing Pirouette can
# do today. The steps live in run_demo() below; replace its body as the
# project grows (the simulated-rig demo: render -> track -> pose sinks).
#   toolchain/demo.sh [--no-deps] [--no-build]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

deps=1
build=1
for arg in "$@"; do
	case "$arg" in
	--no-deps) deps=0 ;;
	--no-build) build=0 ;;
	-h | --help) sed -n '3,8p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
	*) echo "demo.sh: unknown option '$arg'" >&2; exit 2 ;;
	esac
done

bin=$root/build/host-release
pirouette=$bin/firmware/pirouette
out=$root/build/demo # everything the demo writes goes here
step() { printf '\n== %s\n' "$*"; }

if [ "$deps" = 1 ]; then
	step "dependencies (toolchain/setup-deps.sh host)"
	"$root/toolchain/setup-deps.sh" host
fi
if [ "$build" = 1 ]; then
	step "build (cmake --preset host-release && cmake --build --preset host-release)"
	cmake --preset host-release >/dev/null
	cmake --build --preset host-release
fi
mkdir -p "$out"

# ---- the demo itself: edit from here -----------------------------------------
run_demo() {
	step "pirouette version"
	"$pirouette" version
	step "pirouette help"
	"$pirouette" help
	# Every registered subcommand describes itself (`pirouette <cmd> --help`).
	local cmd
	for cmd in $("$pirouette" help | awk '/^commands:/{on=1; next} on && NF==0 {exit} on {print $1}'); do
		case "$cmd" in version | help) continue ;; esac
		step "pirouette $cmd --help"
		"$pirouette" "$cmd" --help || echo "(pirouette $cmd --help exited $?)"
	done
}
# ---- to here -----------------------------------------------------------------

run_demo
step "demo finished (outputs, if any, in ${out#"$root"/})"
