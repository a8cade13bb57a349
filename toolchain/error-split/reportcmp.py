#!/usr/bin/env python3
"""Compares report.sh summaries (DIR/TAKE-RIG-sS.txt) with a suite runs.csv."""
import csv, glob, re, sys, statistics as st
base = {(r['take'], r['rig'], r['seed']): r for r in csv.DictReader(open(sys.argv[2]))}
rows = []
for f in sorted(glob.glob(sys.argv[1] + '/*.txt')):
    m = re.match(r'.*/(\w+_jj)-(sim\d)-s(\d+)\.txt', f)
    t = open(f).read()
    e = re.search(r'mean ([\d.]+) mm, median [\d.]+ mm, ([\d.]+)% of frames > 150 mm.*longest run (\d+)', t)
    if not e: continue
    k = (m[1], m[2], m[3]); b = base[k]
    rows.append((k, float(e[1]), float(e[2]) / 100, int(e[3]), float(b['mean_error_mm']), float(b['share_over_150mm']), int(b['longest_reversed_run'])))
print(len(rows), 'runs')
for k, m, o, lr, bm, bo, blr in rows:
    if abs(m - bm) > 0.05: print('  changed', k, f'{bm:.1f} -> {m:.1f} mm, longest reversed {blr} -> {lr}')
for name, sel in (('all', lambda k: True), ('sim4', lambda k: k[1] == 'sim4'), ('sim5', lambda k: k[1] == 'sim5')):
    r = [x for x in rows if sel(x[0])]
    if r: print(f'{name}: mean {st.mean(x[4] for x in r):.1f} -> {st.mean(x[1] for x in r):.1f}, median {st.median(x[4] for x in r):.1f} -> {st.median(x[1] for x in r):.1f}, > 150 mm {100*st.mean(x[5] for x in r):.1f}% -> {100*st.mean(x[2] for x in r):.1f}% (run-mean of shares), reversed > 15: {sum(x[6] > 15 for x in r)} -> {sum(x[3] > 15 for x in r)}, longest {max(x[6] for x in r)} -> {max(x[3] for x in r)}')
for t in ('13_29_jj', '13_30_jj', '14_14_jj'):
    for rig in ('sim4', 'sim5'):
        r = [x for x in rows if x[0][0] == t and x[0][1] == rig]
        if r: print(f'  {t} {rig} ({len(r)}): {st.mean(x[4] for x in r):.1f} -> {st.mean(x[1] for x in r):.1f}')
