#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Recreates the excerpts of this folder from the shared CMU data set (see
# README.md): the AMC header (3 lines) + a range of source frames renumbered
# from 1. Keeps the CRLF line endings.
#   usage: tests/data/ood/make_excerpt.sh /work/shared/data/mocap/cmu
set -eu
SRC=${1:?usage: make_excerpt.sh CMU_DIR}
DST=$(dirname "$0")
excerpt() { # source.amc first last out.amc
	awk -v a="$2" -v b="$3" '
		{ l = $0; sub(/\r$/, "", l) }
		l ~ /^[0-9]+$/ { f = l + 0; keep = (f >= a && f <= b)
			if (keep) { cr = ($0 ~ /\r$/) ? "\r" : ""; print (f - a + 1) cr; next } }
		NR <= 3 || keep { print }' "$1" >"$4"
}
excerpt "$SRC/amc/13_29.amc" 401 1140 "$DST/13_29_twist.amc"
excerpt "$SRC/amc/14_14.amc" 3401 4653 "$DST/14_14_twist.amc"
cp "$SRC/asf/13.asf" "$DST/13.asf"
cp "$SRC/asf/14.asf" "$DST/14.asf"
