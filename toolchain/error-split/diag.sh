#!/bin/bash
# Run from the directory that holds the suite output jj/ (models/, rec/ of the tuning seeds).
# usage: diag.sh BIN OUTDIR SEEDS... [-- PARAMS]: tracks every tuning recording as the suite does
# (seed, forced loss at the segment's middle frame) and writes the per-frame split (split.py).
BIN=$1; OUT=$2; shift 2
SEEDS=(); while [ $# -gt 0 ] && [ "$1" != "--" ]; do SEEDS+=($1); shift; done; shift
mkdir -p $OUT
for s in "${SEEDS[@]}"; do for take in 13_29_jj 13_30_jj 14_14_jj; do for rig in sim4 sim5; do
  rec=jj/rec/$take-$rig-s$s
  n=$(grep -o 'frames [0-9]*' $rec/suite-stamp.txt | awk '{print $2}')
  loss=$((25 + n / 2))
  nice $BIN track $rec --model jj/models/without-$take/model.bin --out $OUT/t --force --overlay-every 0 --quiet --seed $s --force-loss $loss "$@" > $OUT/$take-$rig-s$s.txt 2>&1
  python3 "$(dirname "$0")"/split.py $OUT/t $rec > $OUT/$take-$rig-s$s.csv
done; done; done
