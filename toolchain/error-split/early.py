#!/usr/bin/env python3
"""Acquisition windows of the front/back check from `PIROUETTE_LOG=tracker=debug
pirouette track` logs (diaglog.sh), labelled by the heading error of their first
checked frame (errors.csv: > 90 deg reversed), and what an early turn from K checks
on at mean gain > M would have done. usage: early.py DIR..."""
import csv, glob, re, sys
wins = []
for d in sys.argv[1:]:
    for txt in sorted(t for t in glob.glob(d + "/*.txt") if __import__("os").path.exists(t[:-4] + ".errors.csv")):
        name = txt[len(d) + 1:-4]
        he = {int(r['frame']): float(r['heading_error_deg']) for r in csv.DictReader(open(txt[:-4] + '.errors.csv'))}
        cur = None
        for line in open(txt):
            m = re.search(r'heading check frame (\d+) \((\w+)\): gain ([-+\d.]+) log ratio ([-+\d.]+)', line)
            if m:
                f, ph, g, r = int(m[1]), m[2], float(m[3]), float(m[4])
                if ph != 'acquisition':
                    cur = None; continue
                if cur is None:
                    cur = {'run': name, 'frame': f, 'rev': he.get(f, 0) > 90, 'g': [], 'r': []}
                    wins.append(cur)
                cur['g'].append(g); cur['r'].append(r)
            elif 'turning' in line or 'search:' in line:
                cur = None
print(len(wins), 'acquisition windows,', sum(w['rev'] for w in wins), 'reversed')
for w in wins:
    if w['rev']:
        print('  reversed', w['run'], 'frame', w['frame'], 'gains', ' '.join(f'{g:+.3f}' for g in w['g']))
def sim(K, M, W=12):
    bad = saved = 0
    for w in wins:
        for i in range(K - 1, min(W - 1, len(w['g']))):
            n = i + 1
            if sum(w['g'][:n]) / n > M and sum(w['r'][:n]) / n < 0.3:
                if w['rev']: saved += W - n
                else: bad += 1
                break
    return bad, saved
print('K  M      right-turned  reversed-frames-saved')
for K in (2, 3, 4, 5, 6, 8):
    for M in (0.01, 0.015, 0.02, 0.03, 0.04, 0.05):
        b, s = sim(K, M)
        print(f'{K}  {M:.3f}  {b:3d}  {s:3d}')
# the right windows' largest running mean gain at each count (the margin a rule must clear)
for K in (2, 3, 4, 5, 6, 8):
    mx = max((sum(w['g'][:n]) / n for w in wins if not w['rev'] for n in range(K, min(12, len(w['g']) + 1))), default=float('nan'))
    print(f'right windows: max running mean gain from {K} checks on: {mx:+.4f}')
