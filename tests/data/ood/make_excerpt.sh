#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Recreates 13_29_twist.amc from the shared CMU data set (see README.md):
# the AMC header (3 lines) + source frames 401..1140 renumbered from 1.
# Keeps the CRLF line endings.
#   usage: tests/data/ood/make_excerpt.sh /work/shared/data/mocap/cmu
set -eu
SRC=${1:?usage: make_excerpt.sh CMU_DIR}
DST=$(dirname "$0")
awk -v a=401 -v b=1140 '
	{ l = $0; sub(/\r$/, "", l) }
	l ~ /^[0-9]+$/ { f = l + 0; keep = (f >= a && f <= b)
		if (keep) { cr = ($0 ~ /\r$/) ? "\r" : ""; print (f - a + 1) cr; next } }
	NR <= 3 || keep { print }' "$SRC/amc/13_29.amc" >"$DST/13_29_twist.amc"
cp "$SRC/asf/13.asf" "$DST/13.asf"
