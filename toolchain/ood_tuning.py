#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Tunes the out-of-model flag (core::ModelFitMonitor) offline: replays the
# monitor on the per-frame "model fit frame" debug lines of `pirouette bench
# suite` runs made with PIROUETTE_LOG=tracker=debug, and prints, per setting,
# the share of in-model frames flagged (false alarms) and the recall,
# precision and frames to flag on labelled out-of-model runs, scored as the
# suite scores them (recall over labelled frames >= 15 frames into their run;
# a flag is right on a labelled frame or <= 15 frames after one).
#   usage: toolchain/ood_tuning.py IN_MODEL.log OOD.log:A-B[,C-D]:FRAMES [...]
#          [--window W] [--on X] [--off Y] [--lost L] [--grid] [--candidates]
# e.g. (docs/decisions.md "Out-of-model flag: lost frames count"):
#   PIROUETTE_LOG=tracker=debug pirouette bench suite config/train/jumping-jacks.yaml \
#     --out T --seeds 4 --seed-base 101 --rigs sim4,sim5 --no-budget 2> jj.log
#   PIROUETTE_LOG=tracker=debug pirouette bench suite config/train/jumping-jacks.yaml \
#     --out T --ood-only --ood-clip tests/data/ood/14.asf,tests/data/ood/14_14_twist.amc \
#     --ood-frames 47-313 --seeds 1 --seed-base 101 --rigs sim4,sim5 --no-budget 2> tw.log
#   toolchain/ood_tuning.py jj.log tw.log:47-313:314 --grid
import argparse, math, re

RUN = re.compile(r'^  (\S+) (sim\d+|\S+) seed (\d+) (\S+): ')
MF = re.compile(r'model fit frame (\d+): shape D (\S+) window mean ln D (\S+)(?: OUT OF MODEL)? \| q (\S+) '
                r'expl (\S+) shp (\S+) cost (\S+) cand (-?\d+) sup (\d+) minD (\S+) meanD (\S+) ess (\S+) '
                r'restarts (\d+) switches (\d+) var (\S+)')


def runs(path, bg):
    out, cur = [], {}
    for line in open(path, errors='ignore'):
        m = MF.search(line)
        if m:
            g = m.groups()
            cur[int(g[0]) - 1 - bg] = dict(D=float(g[1]), q=float(g[3]), minD=float(g[9]), var=float(g[14]))
        elif RUN.match(line):
            out.append(cur)
            cur = {}
    return out


def replay(frames, n, window, on, off, lost, warmup=8):
    """The monitor of model_fit_monitor.cpp, frame by frame; {motion frame: flag}."""
    if not frames:
        return {}
    skip, vals, flagged, out = warmup, [], False, {}
    for k in range(min(frames), (n - 1 if n else max(frames)) + 1):
        rec = frames.get(k)
        if skip > 0:
            skip -= rec is not None
            out[k] = flagged
            continue
        vals.append(math.log(max(rec['D'], 1e-6)) if rec is not None else lost)
        if len(vals) >= window:
            m = sum(vals[-window:]) / window
            flagged = m > on if not flagged else not m < off
        out[k] = flagged
    return out


def score(inruns, oodruns, window, on, off, lost):
    frames = sum(len(replay(r, None, window, on, off, lost)) for r in inruns)
    fa = sum(sum(replay(r, None, window, on, off, lost).values()) for r in inruns) / max(frames, 1)
    hit = total = flagged = right = 0
    delays = []
    for r, ranges, n in oodruns:
        o = replay(r, n, window, on, off, lost)
        lab = lambda k: any(a <= k <= b for a, b in ranges)
        for k in range(n):
            since = 0
            while lab(k) and since < 15 and lab(k - since - 1):
                since += 1
            if lab(k) and since >= 15:
                total += 1
                hit += o.get(k, False)
            if o.get(k, False):
                flagged += 1
                right += any(lab(k - d) for d in range(16))
        for a, b in ranges:
            delays.append(next((k - a for k in range(a, b + 1) if o.get(k)), None))
    return fa, hit / max(total, 1), (right / flagged if flagged else float('nan')), delays


CANDIDATES = {  # per-frame value of a tracked frame; None: lost frames are skipped
    'ln D (shape KL of the estimate)': (lambda f: math.log(max(f['D'], 1e-6)), None),
    'ln D, lost frames = --lost': (lambda f: math.log(max(f['D'], 1e-6)), 'lost'),
    'share of lost frames': (lambda f: 0.0, 1.0),
    'ln GP variance at the latent estimate': (lambda f: math.log(max(f['var'], 1e-6)), None),
    '1 - blob fit quality': (lambda f: 1 - f['q'], None),
    'ln min particle divergence': (lambda f: math.log(max(f['minD'], 1e-6)), None),
}


def candidate_series(frames, n, value, lostv, window, warmup=8):
    if not frames:
        return {}
    skip, vals, out = warmup, [], {}
    for k in range(min(frames), (n - 1 if n else max(frames)) + 1):
        rec = frames.get(k)
        if skip > 0:
            skip -= rec is not None
            continue
        if rec is not None:
            vals.append(value(rec))
        elif lostv is not None:
            vals.append(lostv)
        if len(vals) >= window:
            out[k] = sum(vals[-window:]) / window
    return out


def candidates(inr, ood, window, lost):
    """Each statistic's window mean, thresholded at 1 % false alarms on the in-model frames."""
    for name, (value, lv) in CANDIDATES.items():
        lv = lost if lv == 'lost' else lv
        vals = []
        for r in inr:
            s = candidate_series(r, None, value, lv, window)
            vals += [s.get(k, -1e9) for k in range(min(r), max(r) + 1)] if r else []
        vals.sort()
        thr = vals[int(0.99 * len(vals))]
        hit = total = 0
        for r, ranges, n in ood:
            s = candidate_series(r, n, value, lv, window)
            lab = lambda k: any(a <= k <= b for a, b in ranges)
            for k in range(n):
                if lab(k) and all(lab(k - d) for d in range(1, 16)):
                    total += 1
                    hit += s.get(k, -1e9) > thr
        print('  %-40s threshold %8.3f  recall %.2f' % (name, thr, hit / max(total, 1)))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('inmodel')
    ap.add_argument('ood', nargs='*', help='LOG:A-B[,C-D]:FRAMES')
    ap.add_argument('--background', type=int, default=25)
    ap.add_argument('--window', type=int, default=15)
    ap.add_argument('--on', type=float, default=0.65)
    ap.add_argument('--off', type=float, default=0.45)
    ap.add_argument('--lost', type=float, default=2.5)
    ap.add_argument('--candidates', action='store_true', help='other statistics at 1 %% false alarms')
    ap.add_argument('--grid', action='store_true', help='lowest on (0.05 steps) with <= 1 %% false alarms, per window')
    a = ap.parse_args()
    inr = runs(a.inmodel, a.background)
    ood = []
    for spec in a.ood:
        path, rng, n = spec.split(':')
        ranges = [tuple(int(x) for x in p.split('-')) for p in rng.split(',')]
        ood += [(r, ranges, int(n)) for r in runs(path, a.background)]
    d = sorted(math.log(max(f['D'], 1e-6)) for r in inr for f in r.values())
    print('%d in-model runs, %d out-of-model runs; in-model ln D per tracked frame: p50 %.2f p99 %.2f p99.9 %.2f'
          % (len(inr), len(ood), d[len(d) // 2], d[int(0.99 * len(d))], d[int(0.999 * len(d))]))
    if a.candidates:
        print('window means over %d frames, at 1 %% false alarms:' % a.window)
        candidates(inr, ood, a.window, a.lost)
    settings = [(a.window, a.on, a.off)]
    if a.grid:
        settings = []
        for w in (8, 12, 15):
            on = next(o / 100 for o in range(30, 300, 5) if score(inr, [], w, o / 100, o / 100 - 0.2, a.lost)[0] <= 0.01)
            settings.append((w, on, on - 0.2))
    for w, on, off in settings:
        fa, rec, prec, delays = score(inr, ood, w, on, off, a.lost)
        print('window %d on %.2f off %.2f lost %.1f: false alarms %.2f %%, recall %.2f, precision %.2f, '
              'frames to flag %s' % (w, on, off, a.lost, 100 * fa, rec, prec, delays))


if __name__ == '__main__':
    main()
