#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Recreates the CMU excerpts in this folder from the shared data set
# (../shared/data/mocap/cmu, see README.md). Keeps line endings as they are.
#   usage: tests/data/mocap/make_excerpts.sh /work/shared/data/mocap/cmu
set -eu
SRC=${1:?usage: make_excerpts.sh CMU_DIR}
DST=$(dirname "$0")

# AMC: header (3 lines) + the first N frames. Frame records start with a line
# holding only the frame number.
amc() { # file frames
	awk -v n="$2" '{ l=$0; sub(/\r$/, "", l) } l ~ /^[0-9]+$/ { if (l + 0 > n) exit } { print }' "$SRC/amc/$1.amc" > "$DST/$1_$2.amc"
}
# BVH: hierarchy + the first N motion lines, with Frames: set to N.
bvh() { # path frames out
	awk -v n="$2" '
		/^Frames:/ { cr = ($0 ~ /\r$/) ? "\r" : ""; print "Frames: " n cr; next }
		m { if (k++ < n) print; next }
		/^Frame Time:/ { m = 1 }
		{ print }' "$SRC/$1" > "$DST/$3"
}

for s in 05 16 131; do cp "$SRC/asf/$s.asf" "$DST/$s.asf"; done
amc 05_02 200
amc 16_15 120
amc 131_04 60
bvh bvh/05_02.bvh 201 05_02_201.bvh
bvh bvh/01_01.bvh 30 01_01_30.bvh
bvh bvh-other/imusim/16_15.bvh 120 16_15_mb_120.bvh
bvh bvh-other/bvh11/131_01.bvh 60 131_01_max_60.bvh
