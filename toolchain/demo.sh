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
	# The simulated-rig demo: learn the jumping-jack model from the repo's CMU
	# clips of subject 13, render subject 14's jumping jacks (a clip and a
	# subject not used for training) on the 4-camera rig, track it through the
	# frame loop, and report fps and 3-D joint errors against the ground truth.
	local cfg=$out/jumping-jacks-13.yaml model=$out/jj-model/model.bin
	local rec=$out/rec-14_14 trk=$out/track-14_14
	local frames=${PIROUETTE_DEMO_FRAMES:-150}
	step "train: config/train/jumping-jacks.yaml without subject 14 (held out for testing)"
	# Same settings, clips of subject 13 only; paths stay relative to the repo.
	awk '/14_14_jj.amc/ {skip=2} skip > 0 {skip--; next} {print}' config/train/jumping-jacks.yaml >"$cfg"
	if [ -f "$model" ] && [ "$model" -nt "$cfg" ] && [ "${PIROUETTE_DEMO_RETRAIN:-0}" = 0 ]; then
		echo "reusing $model (PIROUETTE_DEMO_RETRAIN=1 to train again)"
	else
		"$pirouette" train "$cfg" --out "$out/jj-model"
	fi
	step "render: subject 14's jumping jacks (14_14), $frames frames, rig config/rigs/sim4.yaml"
	"$pirouette" sim render tests/data/learn/clips/14.asf tests/data/learn/clips/14_14_jj.amc \
		--rig config/rigs/sim4.yaml --out "$rec" --frames "$frames" --force
	step "track: pirouette track $rec --model $model --out $trk"
	"$pirouette" track "$rec" --model "$model" --out "$trk" --quiet --force
	step "firmware: the box's frame loop (sim board) on $rec -> candump log + OSC to 127.0.0.1:9000"
	(cd "$out" && "$pirouette" firmware --config "$root/config/firmware/sim.yaml" \
		--rig "$rec/rig.yaml" --recording "$rec" --model "$model")
	echo "CAN frames (candump format): $out/pirouette-poses.candump"
	step "results"
	cat "$trk/summary.json"
	echo
	echo "poses:    $trk/poses.csv (groundtruth.csv layout), $trk/poses.bvh"
	echo "errors:   $trk/errors.csv (per frame, mm), $trk/errors.png (over time)"
	echo "overlays: $trk/overlay/ (red: tracked, green: ground truth)"
}
# ---- to here -----------------------------------------------------------------

run_demo
step "demo finished (outputs, if any, in ${out#"$root"/})"
