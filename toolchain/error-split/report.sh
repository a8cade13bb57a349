#!/bin/bash
# usage: report.sh BIN OUT TAKE: tracks TAKE's suite recordings of seeds 1-10 (both rigs) of
# /work/runs/jj-merged as the suite does (its seed, forced loss at the middle frame); one summary line each.
BIN=$1; OUT=$2; take=$3; REC=/work/runs/jj-merged/rec; MOD=/work/runs/jj-merged/models
mkdir -p $OUT
for s in 1 2 3 4 5 6 7 8 9 10; do for rig in sim4 sim5; do
  rec=$REC/$take-$rig-s$s
  n=$(grep -o 'frames [0-9]*' $rec/suite-stamp.txt | awk '{print $2}')
  nice $BIN track $rec --model $MOD/without-$take/model.bin --out $OUT/t-$take --force --overlay-every 0 --quiet --seed $s --force-loss $((25 + n / 2)) > $OUT/$take-$rig-s$s.txt 2>&1
done; done
