#!/usr/bin/env python3
"""Per-frame split of a tracked run's error: root (rigid) vs pose (after a
per-frame rigid Procrustes alignment of the 15 tracked joints onto the truth),
pelvis height, yaw and tilt of the alignment; frames grouped as reversed
(heading error > 90 deg), early (first 10 tracked frames after an acquisition)
and steady. usage: split.py TRACKDIR REC"""
import csv, math, sys

def load(path):
    d = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            d.setdefault(int(r['frame']), []).append((r['joint'], float(r['x']), float(r['y']), float(r['z'])))
    return d

def horn(P, Q):
    # rotation R (3x3) minimising sum |R(p - pc) - (q - qc)|^2, Horn's quaternion method
    n = len(P)
    pc = [sum(p[i] for p in P) / n for i in range(3)]
    qc = [sum(q[i] for q in Q) / n for i in range(3)]
    S = [[0.0] * 3 for _ in range(3)]
    for p, q in zip(P, Q):
        a = [p[i] - pc[i] for i in range(3)]; b = [q[i] - qc[i] for i in range(3)]
        for i in range(3):
            for j in range(3):
                S[i][j] += a[i] * b[j]
    (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = S
    N = [[xx + yy + zz, yz - zy, zx - xz, xy - yx],
         [yz - zy, xx - yy - zz, xy + yx, zx + xz],
         [zx - xz, xy + yx, -xx + yy - zz, yz + zy],
         [xy - yx, zx + xz, yz + zy, -xx - yy + zz]]
    shift = sum(abs(N[i][j]) for i in range(4) for j in range(4))
    for i in range(4):
        N[i][i] += shift
    v = [1.0, 0.0, 0.0, 0.0]
    for _ in range(200):
        w = [sum(N[i][j] * v[j] for j in range(4)) for i in range(4)]
        s = math.sqrt(sum(x * x for x in w)); v = [x / s for x in w]
    w, x, y, z = v
    R = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return R, pc, qc, (w, x, y, z)

def main(tdir, rec):
    tr = load(tdir + '/poses.csv'); gt = load(rec + '/groundtruth.csv')
    err = {}
    with open(tdir + '/errors.csv') as f:
        for r in csv.DictReader(f):
            err[int(r['frame'])] = r
    out = []
    since = 0; prev_tracked = False
    for fr in sorted(err):
        r = err[fr]
        tracked = r['tracked'] == '1'
        since = since + 1 if (tracked and prev_tracked) else (1 if tracked else 0)
        prev_tracked = tracked
        if not tracked or fr not in tr or fr not in gt:
            continue
        P = [t[1:] for t in tr[fr]]; Q = [g[1:] for g in gt[fr]]
        e = sum(math.dist(p, q) for p, q in zip(P, Q)) / len(P)
        R, pc, qc, quat = horn(P, Q)
        ea = 0.0
        for p, q in zip(P, Q):
            a = [p[i] - pc[i] for i in range(3)]
            ra = [sum(R[i][j] * a[j] for j in range(3)) + qc[i] for i in range(3)]
            ea += math.dist(ra, q)
        ea /= len(P)
        # yaw of the alignment about Y, then the tilt left after removing it
        w, x, y, z = quat
        yaw = 2 * math.atan2(y, w)
        cy, sy = math.cos(-yaw / 2), math.sin(-yaw / 2)
        # q_tilt = q_yaw^-1 * q
        tw = cy * w - sy * y; tx = cy * x - sy * z; tz = cy * z + sy * x
        tilt = 2 * math.degrees(math.acos(min(1.0, abs(tw))))
        pel = math.dist(P[0], Q[0]); dh = P[0][1] - Q[0][1]
        cls = 'reversed' if float(r['heading_error_deg']) > 90 else ('early' if since <= 10 else 'steady')
        out.append((fr, cls, e, ea, pel, dh, abs(math.degrees(yaw)), tilt))
    return out

if __name__ == '__main__':
    for fr, cls, e, ea, pel, dh, yaw, tilt in main(sys.argv[1], sys.argv[2]):
        print(f'{fr},{cls},{e:.1f},{ea:.1f},{pel:.1f},{dh:.1f},{yaw:.1f},{tilt:.1f}')
