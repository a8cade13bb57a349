#!/bin/bash
# SPDX-License-Identifier: Apache-2.0
# Bad input from outside, as a careless or hostile user gives it, against the
# `pirouette` CLI (issue: bad input and faults never lose data, crash or
# report a wrong result as a success): --out never destroys data; images that
# are FIFOs, claim a huge size, are grey or garbage; absurd rig values and
# timestamps; a ground-truth frame missing a joint; model verify/sign/slots
# misuse. Every refusal exits non-zero with one line naming file and field.
# usage: cli_robust_test.sh PIROUETTE SOURCE_DIR
set -u
P=$1
SRC=$2
. "$(dirname "$0")/cli_lib.sh"
cd "$T" || exit 1
TRACK=(--model m.bin --particles 30 --quiet)

"$P" sim render synthetic --rig "$SRC/config/rigs/sim4.yaml" --frames 6 --background-frames 22 \
	--out rec >/dev/null 2>"$T/err" || { cat "$T/err"; exit 1; }
"$P" model example m.bin >/dev/null || exit 1

# 1. --out: refused when it holds anything, never the input even with --force.
mkdir keep && echo precious >keep/data
expect_fail 2 "--out keep: exists and is not an empty directory; refusing to replace it (use --force)" \
	"$P" track rec "${TRACK[@]}" --out keep
check "refused --out left its contents" grep -q precious keep/data
echo precious >file.txt
expect_fail 2 "--out file.txt: exists and is not an empty directory" "$P" track rec "${TRACK[@]}" --out file.txt
check "refused --out file kept" grep -q precious file.txt
expect_fail 2 "refusing to replace it even with --force: it is or holds rec" "$P" track rec "${TRACK[@]}" --out rec --force
expect_fail 2 "refusing to replace it even with --force" "$P" track rec "${TRACK[@]}" --out . --force
expect_fail 2 "refusing to replace it even with --force" "$P" track rec "${TRACK[@]}" --out .. --force
expect_fail 2 "refusing to replace it even with --force" "$P" track rec "${TRACK[@]}" --out "$T" --force
expect_fail 2 "refusing to replace it even with --force: it is or holds m.bin" \
	"$P" track rec "${TRACK[@]}" --out m.bin --force
ln -s rec reclink
expect_fail 2 "refusing to replace it even with --force" "$P" track rec "${TRACK[@]}" --out reclink --force
expect_fail 2 "refusing to replace it even with --force" "$P" track2d rec --model m.bin --out rec --force --frames 2
check "recording intact after the refusals" test -s rec/frames.csv -a -s rec/cam0/000000.png
"$P" track rec "${TRACK[@]}" --out keep --force >/dev/null 2>"$T/err"
check "--force replaces an existing output" test $? -eq 0 -a -s keep/summary.json -a ! -e keep/data
check "no temp or moved-aside directory left" test -z "$(ls -d keep.tmp-* 2>/dev/null)"
mkdir empty
"$P" track rec "${TRACK[@]}" --out empty >/dev/null 2>"$T/err"
check "an empty directory is written without --force" test $? -eq 0 -a -s empty/poses.csv

# 8. summary.json: no bare nan; nothing tracked -> null with a reason.
check "summary.json: no nan/inf" bash -c "! grep -qiE 'nan|inf' keep/summary.json"
check "summary.json: untracked mean error is null with a note" \
	grep -q '"mean_error_mm":null,"median_error_mm":null,"error_note":"' keep/summary.json

# 3./5. Images: a FIFO, a header claiming 100000 x 100000, garbage -> counted, no hang, no abort.
cp -r rec bad
rm bad/cam0/000023.png && mkfifo bad/cam0/000023.png
cp "$SRC/tests/data/replay/huge_header.png" bad/cam1/000024.png
echo junk >bad/cam2/000025.png
timeout 120 "$P" track bad "${TRACK[@]}" --out o_bad >/dev/null 2>"$T/err"
check "track with a FIFO, a huge PNG header and garbage: finishes, exit 0" test $? -eq 0
check "the FIFO is named" grep -q "cam0/000023.png: not a regular file" "$T/err"
check "the huge header is refused before decoding" grep -q "PNG header says 100000x100000" "$T/err"
check "summary counts the 3 refused images" grep -q '"images_refused":3' o_bad/summary.json
check "stderr says images were refused" grep -q "3 images missing or unreadable" "$T/err"
timeout 60 "$P" sim play bad --timing fast >/dev/null 2>"$T/err"
check "sim play does not hang on the FIFO" test $? -ne 124
cp -r rec junk
for f in junk/cam*/*.png; do echo x >"$f"; done
expect_fail 1 "junk: no image could be read (" "$P" track junk "${TRACK[@]}" --out o_junk
check "no output for an unreadable recording" test ! -e o_junk
cp -r rec grey
cp "$SRC/tests/data/replay/grey_320x240.png" grey/cam0/000000.png
expect_fail 1 "grey/cam0/000000.png: grey (1-channel) image: the silhouette evidence needs colour" \
	"$P" track grey "${TRACK[@]}" --out o_grey

# 4. Rig values: physical, float-safe ranges, named by field.
rig_case() { # rig_case SED-EXPR FIELD
	rm -rf r && cp -r rec r && sed -i "$1" r/rig.yaml
	expect_fail 1 "$2" "$P" track r "${TRACK[@]}" --out o_r
}
rig_case '0,/image_width: 320/s//image_width: 1e30/' "cameras[0].image_width/image_height: expected integers"
rig_case '0,/image_width: 320/s//image_width: 16384/;0,/image_height: 240/s//image_height: 16384/' \
	"cameras[0].image_width/image_height"
# The first camera's T: its data line starts after "T: !!opencv-matrix".
awk '/^      T: !!opencv-matrix/ { t = 1 } t && /data: \[/ { sub(/data: \[ [^,]*,/, "data: [ 1e300,"); t = 0 } { print }' \
	rec/rig.yaml >rig_t.yaml
rm -rf r && cp -r rec r && cp rig_t.yaml r/rig.yaml
expect_fail 1 "cameras[0].T: expected finite numbers within" "$P" track r "${TRACK[@]}" --out o_t
check "no output after a refused rig" test ! -e o_t -a ! -e o_r

# 6. Timestamps: overflow, negative, backwards -> file and line.
ts_case() { # ts_case AWK-PROGRAM TEXT
	rm -rf r && cp -r rec r && awk -F, -v OFS=, "$1" rec/frames.csv >r/frames.csv
	expect_fail 1 "$2" "$P" track r "${TRACK[@]}" --out o_ts
}
ts_case 'NR == 4 { $3 = "99999999999999999999" } { print }' "frames.csv:4: trigger_ns: expected an integer in [0, 2^62)"
ts_case 'NR == 2 { $3 = "-5" } { print }' "frames.csv:2: trigger_ns: expected an integer in [0, 2^62)"
ts_case 'NR == 5 { $3 = 1 } { print }' "frames.csv:5: trigger_ns: 1 is not after the previous row's"
timeout 60 "$P" sim play r --timing recorded >/dev/null 2>"$T/err"
check "sim play --timing recorded refuses backwards time with the line" grep -q "frames.csv:5: trigger_ns" "$T/err"

# 8. Ground truth missing one joint: reported, not silently dropped.
rm -rf g && cp -r rec g && awk -F, '!($1 == 24 && $2 == "head")' rec/groundtruth.csv >g/groundtruth.csv
"$P" track g "${TRACK[@]}" --out o_g >/dev/null 2>"$T/err"
check "track with an incomplete ground-truth frame exits 0" test $? -eq 0
check "the incomplete frame is reported" grep -q "1 frames miss joints (first: frame 24)" "$T/err"
check "summary: gt_frames_incomplete 1, gt_frames 5 of 6" grep -q '"gt_frames":5,.*"gt_frames_incomplete":1' o_g/summary.json
awk -F, -v OFS=, 'NR == 3 { $3 = "nan" } { print }' rec/groundtruth.csv >g/groundtruth.csv
expect_fail 1 "groundtruth.csv:3: x/y/z: expected finite numbers" "$P" track g "${TRACK[@]}" --out o_g2 --init-from-groundtruth

# Keypoint files (track2d --keypoints): bad frame numbers, absurd pixels, a FIFO.
printf 'frame,joint,u,v\n-1,pelvis,1,2\n' >kp_neg.csv
expect_fail 1 "kp_neg.csv:2: expected a frame number" "$P" track2d rec --model m.bin --out o_kp --keypoints kp_neg.csv
printf 'frame,joint,u,v\n23,pelvis,1e30,2\n' >kp_big.csv
expect_fail 1 "kp_big.csv:2: expected a frame number" "$P" track2d rec --model m.bin --out o_kp --keypoints kp_big.csv
mkfifo kp_fifo
expect_fail 1 "kp_fifo: not a regular file" "$P" track2d rec --model m.bin --out o_kp --keypoints kp_fifo

# 2. Tracker parameters share the image's ranges; verify cannot raise limits.
expect_fail 2 "--param lambda=5000: expected a number in [0, 1000]" "$P" track rec "${TRACK[@]}" --out o_p --param lambda=5000
expect_fail 2 "--param weight_power=-1: expected a number in [0, 100]" "$P" track rec "${TRACK[@]}" --out o_p --param weight_power=-1
expect_fail 2 "--max-particles: expected a count in [1, 4096] (the compiled maximum), got '100000'" \
	"$P" model verify m.bin --max-particles 100000
expect_fail 1 "particles = 200 exceeds the capacity 100" "$P" model verify m.bin --max-particles 100

# 7. Slots: the same file twice is refused.
expect_fail 2 "name the same file" "$P" model install m.bin --slot-a sa --slot-b sa
ln -s sa salink && touch sa
expect_fail 2 "name the same file" "$P" model slots --slot-a sa --slot-b salink
check "nothing installed into the doubled slot" test ! -s sa

# 8. model sign with a key pair that does not match.
"$P" model keygen k1 >/dev/null && "$P" model keygen k2 >/dev/null || exit 1
printf '%s%s\n' "$(head -c 64 k1.key)" "$(cat k2.pub)" >mixed.key
cp m.bin s.bin
expect_fail 1 "its public half does not match its seed" "$P" model sign s.bin --key mixed.key
check "a refused sign leaves the image as it was" cmp -s m.bin s.bin
expect_fail 1 "are not one key pair" "$P" model sign s.bin --key k1.key --pubkey k2.pub
"$P" model sign s.bin --key k1.key --pubkey k1.pub >/dev/null 2>"$T/err"
check "sign with a matching pair" test $? -eq 0
"$P" model verify s.bin --pubkey k1.pub >/dev/null 2>"$T/err"
check "the signed image verifies" test $? -eq 0

echo "$fails failures"
[ "$fails" -eq 0 ]
