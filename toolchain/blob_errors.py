#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Where the arm error is: `pirouette track --blob-errors` over a suite's recordings.

  toolchain/blob_errors.py PIROUETTE SUITE_DIR OUT [--seeds 102,103,104,105] [TRACK_ARGS ...]

For every recording SUITE_DIR/rec/<take>-<rig>-s<seed> of the given seeds
(a `pirouette bench suite` cache, e.g. one run with --seed-base 101 --seeds 4)
runs `pirouette track` as the suite does (model without the take, 500
particles, tracker seed = seed, forced loss at the segment's middle frame)
with --blob-errors and any further TRACK_ARGS (e.g. --oracle-evidence) into
OUT/<recording>, then prints the mean over runs of the run means, the
median run, per take and rig, the elbow and wrist rows, and per blob the
fit - true, estimate - true and estimate - fit distances (mm).
"""
import csv
import glob
import math
import os
import re
import statistics as st
import subprocess
import sys


def joints_of(path):
    rows = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows[(int(r["frame"]), r["joint"])] = (float(r["x"]), float(r["y"]), float(r["z"]))
    return rows


def main():
    args = sys.argv[1:]
    if len(args) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    binary, suite, out = args[:3]
    rest = args[3:]
    seeds = ["102", "103", "104", "105"]
    if rest[:1] == ["--seeds"]:
        seeds = rest[1].split(",")
        rest = rest[2:]
    os.makedirs(out, exist_ok=True)
    runs = []
    for rec in sorted(glob.glob(os.path.join(suite, "rec", "*"))):
        name = os.path.basename(rec)
        m = re.match(r"(.+)-(sim\d)-s(\d+)$", name)
        if not m or m.group(3) not in seeds:
            continue
        take, rig, seed = m.groups()
        with open(os.path.join(rec, "frames.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
        background = sum(1 for r in rows if r["background"] == "1")
        segment = len(rows) - background
        cmd = [binary, "track", rec, "--model", os.path.join(suite, "models", "without-" + take, "model.bin"),
               "--out", os.path.join(out, name), "--force", "--particles", "500", "--seed", seed,
               "--overlay-every", "0", "--blob-errors"]
        if segment >= 4:
            cmd += ["--force-loss", str(background + segment // 2)]
        text = subprocess.run(cmd + rest, capture_output=True, text=True, check=True).stdout
        with open(os.path.join(out, name + ".txt"), "w") as f:
            f.write(text)
        mean = float(re.search(r"mean ([\d.]+) mm, median", text).group(1))
        blobs = {}
        for line in text.splitlines():
            p = [x.strip() for x in line.split("|")]
            if len(p) == 6 and re.match(r"^[\d.]+$", p[2]):
                blobs[p[1]] = [float(x) for x in p[2:5]]
        truth = joints_of(os.path.join(rec, "groundtruth.csv"))
        poses = joints_of(os.path.join(out, name, "poses.csv"))
        joint = {}
        for j in ("l_elbow", "r_elbow", "l_wrist", "r_wrist"):
            e = [math.dist(poses[k], truth[k]) for k in poses if k[1] == j and k in truth]
            joint[j] = st.mean(e) if e else float("nan")
        runs.append((take, rig, seed, mean, blobs, joint))
        print(f"{name}: mean {mean:.1f} mm", file=sys.stderr)
    if not runs:
        print("no recordings of those seeds in " + suite, file=sys.stderr)
        return 1
    means = [r[3] for r in runs]
    print(f"{len(runs)} runs: mean {st.mean(means):.1f} mm, median run {st.median(means):.1f} mm")
    for take in sorted({r[0] for r in runs}):
        for rig in sorted({r[1] for r in runs}):
            v = [r[3] for r in runs if r[0] == take and r[1] == rig]
            if v:
                print(f"  {take} {rig}: {st.mean(v):.1f} ({' '.join(f'{x:.1f}' for x in v)})")
    print("  " + ", ".join(f"{j} {st.mean(r[5][j] for r in runs):.0f}" for j in runs[0][5]))
    print("| blob | fit - true mm | estimate - true mm | estimate - fit mm |\n|---|---:|---:|---:|")
    for b in runs[0][4]:
        v = [r[4][b] for r in runs if b in r[4]]
        print(f"| {b} | " + " | ".join(f"{st.mean(x[i] for x in v):.1f}" for i in range(3)) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
