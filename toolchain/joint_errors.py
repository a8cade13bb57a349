#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Per-joint 3-D error of `pirouette track` outputs against a recording's truth.

  toolchain/joint_errors.py RECORDING TRACK_DIR [TRACK_DIR ...]

Reads RECORDING/groundtruth.csv and each TRACK_DIR/poses.csv (frame, joint,
x, y, z in mm) and prints one markdown row per joint: the mean error over the
frames both contain (all runs pooled), and the per-run means' spread. Frames the
tracker did not publish (no row in poses.csv) are left out, as errors.csv does.
"""
import csv
import math
import sys


def load(path):
    rows = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows[(int(r["frame"]), r["joint"])] = (float(r["x"]), float(r["y"]), float(r["z"]))
    return rows


def main():
    if len(sys.argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    truth = load(sys.argv[1] + "/groundtruth.csv")
    joints = []
    for (_, j) in truth:
        if j not in joints:
            joints.append(j)
    per_run = []
    for d in sys.argv[2:]:
        poses = load(d + "/poses.csv")
        errs = {j: [] for j in joints}
        for key, p in poses.items():
            t = truth.get(key)
            if t is None or any(math.isnan(v) for v in p):
                continue
            errs[key[1]].append(math.dist(p, t))
        per_run.append(errs)
    print("| joint | mean mm | min run | max run |")
    print("|---|---:|---:|---:|")
    allmeans = []
    for j in joints:
        pooled = [e for run in per_run for e in run[j]]
        if not pooled:
            continue
        runs = [sum(r[j]) / len(r[j]) for r in per_run if r[j]]
        m = sum(pooled) / len(pooled)
        allmeans.append(m)
        print(f"| {j} | {m:.1f} | {min(runs):.1f} | {max(runs):.1f} |")
    if allmeans:
        print(f"| **mean of joints** | {sum(allmeans) / len(allmeans):.1f} | | |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
