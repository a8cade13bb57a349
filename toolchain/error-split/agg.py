#!/usr/bin/env python3
"""Aggregates split.py CSVs: per class (early / steady / reversed) the frame share
and the mean of each column; the root part = total - aligned."""
import sys, glob, collections
rows = collections.defaultdict(list)
for f in sys.argv[1:]:
    for line in open(f):
        p = line.strip().split(',')
        if len(p) < 8: continue
        rows[p[1]].append([float(v) for v in p[2:]])
        rows['all'].append([float(v) for v in p[2:]])
tot = len(rows['all'])
print('class     frames share  err  aligned  root-part  pelvis  |dh|   dh   yaw  tilt   sum-err-share')
S = sum(r[0] for r in rows['all'])
for c in ['early', 'steady', 'reversed', 'all']:
    r = rows[c]
    if not r: continue
    n = len(r); m = [sum(x[i] for x in r) / n for i in range(6)]
    adh = sum(abs(x[3]) for x in r) / n
    print(f'{c:9s} {n:6d} {n/tot:5.2f} {m[0]:6.1f} {m[1]:6.1f} {m[0]-m[1]:8.1f} {m[2]:7.1f} {adh:6.1f} {m[3]:6.1f} {m[4]:5.1f} {m[5]:5.1f}   {sum(x[0] for x in r)/S:5.2f}')
