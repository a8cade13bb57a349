#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# `pirouette sim render --start/--start-frame/--offset-mm/--yaw-deg` and the
# accuracy suite `pirouette bench suite` from the command line, tiny: the
# small training config tests/firmware/data/suite_tiny.yaml, one held-out
# take, one seed, six frames, sim4. Checks the outputs' shape, that a rerun
# reuses the cached model and recording, and the refused inputs. The suite's
# numbers themselves are in docs/results.md.
# usage: cli_suite_test.sh PIROUETTE SOURCE_DIR
set -u
P=$1
SRC=$2
. "$(dirname "$0")/cli_lib.sh"
RIG="$SRC/config/rigs/sim4.yaml"
CLIPS="$SRC/tests/data/learn/clips"

# --start-frame: the segment's ground truth is the whole take's, shifted.
"$P" sim render synthetic --rig "$RIG" --frames 15 --background-frames 2 --out "$T/full" >/dev/null 2>&1
"$P" sim render synthetic --rig "$RIG" --frames 5 --start-frame 10 --background-frames 2 --out "$T/seg" >/dev/null 2>&1
check "segment rendered" test -s "$T/seg/groundtruth.csv"
# full frame f (2 + 10 + k) == segment frame 2 + k, every joint and coordinate.
awk -F, 'FNR == 1 { next } NR == FNR { if ($1 >= 12) full[($1 - 10) "," $2] = $3 "," $4 "," $5; next }
	{ n++; if (full[$1 "," $2] != $3 "," $4 "," $5) bad++ } END { exit !(n == 75 && bad == 0) }' \
	"$T/full/groundtruth.csv" "$T/seg/groundtruth.csv"
check "--start-frame 10: the segment's 5 x 15 joints are the take's frames 10..14" test $? -eq 0
"$P" sim render synthetic --rig "$RIG" --frames 5 --start 0.3333 --background-frames 2 --out "$T/seg2" >/dev/null 2>&1
check "--start 0.3333 s at 30 Hz = --start-frame 10" cmp -s "$T/seg/groundtruth.csv" "$T/seg2/groundtruth.csv"

# Placement: the segment's mean pelvis at the offset.
"$P" sim render "$CLIPS/13.asf" "$CLIPS/13_30_jj.amc" --rig "$RIG" --frames 8 --start-frame 20 \
	--background-frames 1 --offset-mm 300,-200 --yaw-deg 90 --out "$T/placed" >"$T/out" 2>&1
check "placed render exits 0" test $? -eq 0
check "placed render says where" grep -q "placed at x 300 mm, z -200 mm, heading +90.0 deg" "$T/out"
awk -F, '$2 == "pelvis" { x += $3; z += $5; n++ } END { exit !(n == 8 && (x / n - 300)^2 < 4 && (z / n + 200)^2 < 4) }' \
	"$T/placed/groundtruth.csv"
check "mean pelvis XZ = (300, -200) within 2 mm" test $? -eq 0
expect_fail 2 "--start and --start-frame: give one of them" \
	"$P" sim render synthetic --rig "$RIG" --out "$T/x" --start 1 --start-frame 3
expect_fail 1 "placement needs a mocap clip" "$P" sim render synthetic --rig "$RIG" --out "$T/x" --place-seed 3
expect_fail 1 "is past the clip's last frame" \
	"$P" sim render "$CLIPS/13.asf" "$CLIPS/13_30_jj.amc" --rig "$RIG" --out "$T/x" --start-frame 100000

# The suite, tiny. 
S=(bench suite "$SRC/tests/firmware/data/suite_tiny.yaml" --out "$T/suite" --seeds 1 --rigs "$RIG"
	--takes 13_30_jj --segment-frames 6 --trackers ours,apf,latent-apf --particles 100)
"$P" "${S[@]}" >"$T/out" 2>"$T/err"
check "suite exits 0" test $? -eq 0
for f in suite.md suite.json runs.csv models/without-13_30_jj/model.bin; do
	check "suite wrote $f" test -s "$T/suite/$f"
done
check "runs.csv: header + 3 runs" test "$(lines "$T/suite/runs.csv")" -eq 4
summary=$(awk '/^### Summary/{p=1; next} /^### /{p=0} p' "$T/suite/suite.md")
check "suite.md: a summary row per tracker" test "$(grep -cE '^\| sim4 \| (ours|apf|latent-apf) \| 1 \|' <<<"$summary")" -eq 3
check "suite.md: per-take rows" test "$(grep -c '^| 13_30_jj | sim4 |' "$T/suite/suite.md")" -eq 3
check "suite.json: every run, with the floors" test "$(grep -o '"model_floor_mm":[0-9]' "$T/suite/suite.json" | wc -l)" -eq 3
check "suite trained the model" grep -q "trained" "$T/err"
"$P" "${S[@]}" >"$T/out2" 2>"$T/err"
check "rerun exits 0" test $? -eq 0
check "rerun reuses the model" grep -q "cached" "$T/err"
check "rerun renders nothing" test "$(grep -c rendered "$T/err")" -eq 0
check "rerun, same tables (seeded)" cmp -s <(grep '^| 13_30' "$T/out") <(grep '^| 13_30' "$T/out2")
"$P" "${S[@]}" --param refine_particles=0 --param blob_weight_exponent=0.5 >"$T/out3" 2>"$T/err"
check "--param run exits 0" test $? -eq 0
check "--param in the settings line" grep -q "refine_particles = 0, blob_weight_exponent = 0.5" "$T/suite/suite.md"
check "--param in suite.json" grep -q '"params":{"refine_particles":0.000,"blob_weight_exponent":0.500}' \
	"$T/suite/suite.json"
check "--param changes the track" bash -c "! cmp -s <(grep '^| 13_30_jj | sim4 | ours' '$T/out') <(grep '^| 13_30_jj | sim4 | ours' '$T/out3')"

# The model floor taken apart on the suite's recording and model.
REC="$T/suite/rec/13_30_jj-sim4-s1"
"$P" bench floor "$REC" --model "$T/suite/models/without-13_30_jj/model.bin" >"$T/floor" 2>"$T/err"
check "bench floor exits 0" test $? -eq 0
row() { grep -F "| $1 | $2 |" "$T/floor" | awk -F'|' '{ gsub(/ /, "", $4); print $4 }'; }
check "bench floor: 8 rows" test "$(grep -c '^| \(latent\|true\)' "$T/floor")" -eq 8
check "bench floor: true angles on the rendered body reproduce the truth (< 0.5 mm)" \
	awk -v v="$(row true 'rendered subject')" 'BEGIN { exit !(v != "" && v < 0.5) }'
check "bench floor: the root-free floor is at most the true-root one" \
	awk -v f="$(row 'latent, nearest in joints, root free' 'tracker (model floor)')" \
	-v r="$(row 'latent, nearest in joints' tracker)" 'BEGIN { exit !(f != "" && r != "" && f <= r + 0.05) }'
floor=$(row 'latent, nearest in joints, root free' 'tracker (model floor)')
json=$(grep -o '"model_floor_mm":[0-9.]*' "$T/suite/suite.json" | head -1 | cut -d: -f2)
check "suite.json's model floor ($json) is bench floor's root-free row ($floor)" \
	awk -v a="$json" -v b="$floor" 'BEGIN { d = a - b; exit !(a != "" && b != "" && d < 0.06 && d > -0.06) }'

expect_fail 1 "--takes: 'nope' is not a take of" "$P" bench suite "$SRC/tests/firmware/data/suite_tiny.yaml" \
	--out "$T/s2" --takes nope
expect_fail 2 "--ood-clip and --ood-frames go together" "$P" bench suite "$SRC/tests/firmware/data/suite_tiny.yaml" \
	--out "$T/s2" --ood-clip a.asf,b.amc
expect_fail 2 "--trackers: expected ours, fomm, pose-vlmm, apf or latent-apf, got 'best'" \
	"$P" bench suite "$SRC/tests/firmware/data/suite_tiny.yaml" --out "$T/s2" --trackers best
expect_fail 2 "--param nope=1: expected name=value" \
	"$P" bench suite "$SRC/tests/firmware/data/suite_tiny.yaml" --out "$T/s2" --param nope=1
expect_fail 2 "CONFIG and --out are required" "$P" bench suite "$SRC/tests/firmware/data/suite_tiny.yaml"

finish
