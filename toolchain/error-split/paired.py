#!/usr/bin/env python3
"""Paired comparison of two suite runs.csv: per-run mean error change, over runs
that neither reversed > 15 frames; plus means, medians, per take, reversed runs."""
import csv, sys, statistics as st
def load(p):
    return {(r['take'], r['rig'], r['seed']): r for r in csv.DictReader(open(p))}
a, b = load(sys.argv[1]), load(sys.argv[2])
keys = sorted(set(a) & set(b))
def m(d, k): return float(d[k]['mean_error_mm'])
def rev(d, k): return int(d[k]['longest_reversed_run']) > 15
ok = [k for k in keys if not rev(a, k) and not rev(b, k)]
diff = [m(b, k) - m(a, k) for k in ok]
print(f'runs {len(keys)}; mean {st.mean(m(a,k) for k in keys):.1f} -> {st.mean(m(b,k) for k in keys):.1f}; '
      f'median {st.median(m(a,k) for k in keys):.1f} -> {st.median(m(b,k) for k in keys):.1f}')
print(f'paired over {len(ok)} unreversed runs: {st.mean(diff):+.1f} +- {st.stdev(diff)/len(diff)**0.5:.1f} mm, '
      f'{sum(d < 0 for d in diff)} of {len(diff)} lower')
print('reversed > 15:', sum(rev(a, k) for k in keys), '->', sum(rev(b, k) for k in keys),
      [k for k in keys if rev(a, k)], [k for k in keys if rev(b, k)])
o150 = lambda d: st.mean(float(d[k]['share_over_150mm']) for k in keys) * 100
print(f'> 150 mm {o150(a):.1f}% -> {o150(b):.1f}%')
for t in sorted({k[0] for k in keys}):
    for rig in ('sim4', 'sim5'):
        ks = [k for k in keys if k[0] == t and k[1] == rig]
        if ks:
            print(f'  {t} {rig}: {st.mean(m(a,k) for k in ks):.1f} -> {st.mean(m(b,k) for k in ks):.1f}')
