#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# `pirouette track` / `pirouette track2d` / `pirouette bench` from the command
# line, on a 20-frame recording of the synthetic walker and the untrained
# example model (the accuracy of trained models is measured by `pirouette
# bench`, docs/results.md): the output files and their shape, the
# ground-truth root of track2d, checked options, bad keypoint files, and that
# a failed run leaves no output directory behind.
# usage: cli_track_test.sh PIROUETTE SOURCE_DIR
set -u
P=$1
SRC=$2
. "$(dirname "$0")/cli_lib.sh"

"$P" sim render synthetic --rig "$SRC/config/rigs/sim4.yaml" --frames 20 --background-frames 25 \
	--out "$T/rec" >/dev/null 2>"$T/err" || { cat "$T/err"; exit 1; }
"$P" model example "$T/m.bin" >/dev/null || exit 1

# track: every output, one errors.csv row per ground-truth frame.
"$P" track "$T/rec" --model "$T/m.bin" --out "$T/tr" --particles 100 --overlay-every 5 --quiet >/dev/null 2>"$T/err"
check "track exits 0" test $? -eq 0
for f in poses.csv errors.csv summary.json errors.png; do check "track wrote $f" test -s "$T/tr/$f"; done
check "errors.csv: header + 20 frames" test "$(lines "$T/tr/errors.csv")" -eq 21
check "summary: 20 ground-truth frames" grep -q '"gt_frames":20' "$T/tr/summary.json"
check "summary: 100 particles" grep -q '"particles":100' "$T/tr/summary.json"
check "no temporary directory left" test -z "$(ls -d "$T"/tr.tmp-* 2>/dev/null)"

# track2d with the ground-truth root: 15 joints per frame, pelvis = ground truth.
"$P" track2d "$T/rec" --model "$T/m.bin" --out "$T/t2" --gt-root --joints head,l_wrist,r_wrist,l_ankle,r_ankle \
	--particles 100 >/dev/null 2>"$T/err"
check "track2d exits 0" test $? -eq 0
for f in poses.csv errors.csv summary.json errors.png poses.bvh; do check "track2d wrote $f" test -s "$T/t2/$f"; done
check "track2d poses.csv: header + 20 x 15 rows" test "$(lines "$T/t2/poses.csv")" -eq 301
check "track2d summary: gt_root" grep -q '"gt_root":true' "$T/t2/summary.json"
awk -F, 'FNR == 1 { next } $2 == "pelvis" { k = $1; if (NR == FNR) g[k] = $3 "," $4 "," $5; else p[k] = $3 "," $4 "," $5 }
	END { n = 0; bad = 0; for (k in p) { n++; split(g[k], a, ","); split(p[k], b, ",");
		for (i = 1; i <= 3; i++) if ((a[i] - b[i])^2 > 0.01) bad++ }
	exit !(n == 20 && bad == 0) }' "$T/rec/groundtruth.csv" "$T/t2/poses.csv"
check "track2d --gt-root: pelvis equals the ground truth on all 20 frames" test $? -eq 0

# Keypoints from a file: a good one runs, a bad line is named.
awk -F, 'NR > 1 { print $1 "," $2 ",160,120" }' "$T/rec/groundtruth.csv" >"$T/kp.csv"
"$P" track2d "$T/rec" --model "$T/m.bin" --out "$T/t3" --keypoints "$T/kp.csv" --frames 5 >/dev/null 2>"$T/err"
check "track2d --keypoints exits 0" test $? -eq 0
check "track2d --frames 5: header + 5 frames" test "$(lines "$T/t3/errors.csv")" -eq 6
printf 'frame,joint,u,v\n25,pelvis,10,20\n26,elbow,1,2\n' >"$T/bad.csv"
expect_fail 1 "bad.csv:3: expected a frame number, one of the 15 joint names" \
	"$P" track2d "$T/rec" --model "$T/m.bin" --out "$T/t4" --keypoints "$T/bad.csv"
check "failed track2d leaves no output" test ! -e "$T/t4"

# Checked options and missing inputs.
expect_fail 2 "--particles: expected an integer in [1, 1048576], got '5OO'" "$P" track "$T/rec" --model "$T/m.bin" --out "$T/t5" --particles 5OO
expect_fail 2 "--tracker: expected ours, fomm, pose-vlmm, apf or latent-apf, got 'best'" \
	"$P" track "$T/rec" --model "$T/m.bin" --out "$T/t5" --tracker best
expect_fail 2 "--param lambda: expected name=value" "$P" track2d "$T/rec" --model "$T/m.bin" --out "$T/t5" --param lambda
expect_fail 2 "--camera 7: the recording's rig has cameras 0..3" \
	"$P" track2d "$T/rec" --model "$T/m.bin" --out "$T/t5" --camera 7
expect_fail 2 "--joints: 'nose' is not one of the 15 joint names" \
	"$P" track2d "$T/rec" --model "$T/m.bin" --out "$T/t5" --joints head,nose
expect_fail 2 "unknown option --fast" "$P" track "$T/rec" --model "$T/m.bin" --out "$T/t5" --fast
expect_fail 2 "RECORDING, --model and --out are required" "$P" track "$T/rec" --out "$T/t5"
expect_fail 1 "$T/nothing" "$P" track "$T/nothing" --model "$T/m.bin" --out "$T/t5"
expect_fail 1 "$T/rec/frames.csv" "$P" track "$T/rec" --model "$T/rec/frames.csv" --out "$T/t5"
expect_fail 2 "--runs: expected an integer in [1, 100000], got 'two'" "$P" bench accuracy "$T/rec" --model "$T/m.bin" --runs two
check "no output from refused runs" test ! -e "$T/t5"

finish
