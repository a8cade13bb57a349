#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# Writes the seed corpora of fuzz_osc_encoder and fuzz_can_encoder in the
# byte layout of tests/fuzz/fuzz_pose_input.h (little-endian, field by field).
# Run from tests/fuzz/corpus: python3 make_pose_seeds.py
import math
import os
import struct

NAN, INF = float("nan"), float("inf")


def pose(seq=1, t=(1_000_000_000, 1_016_000_000, 1_030_000_000), status=1, conf=0.9,
         root=(10.0, 950.0, -20.0), quat=(1.0, 0.0, 0.0, 0.0), angles=None, joints=None,
         used=4, total=4, bone_quat=None, bone_off=None, bones=1):
    angles = angles if angles is not None else [0.1 * ((i % 5) - 2) for i in range(19)]
    joints = joints if joints is not None else [[100.0 * j, 900.0 + 10 * j, -5.0 * j] for j in range(15)]
    bone_quat = bone_quat if bone_quat is not None else [[1.0, 0.0, 0.0, 0.0]] * 17
    bone_off = bone_off if bone_off is not None else [[0.0, 100.0, 0.0]] * 17
    b = struct.pack("<Qqqq", seq, *t)
    b += struct.pack("<If", status, conf)
    b += struct.pack("<3f", *root) + struct.pack("<4f", *quat)
    b += struct.pack("<19f", *angles)
    b += b"".join(struct.pack("<3f", *j) for j in joints)
    b += struct.pack("<BB", used, total)
    b += b"".join(struct.pack("<4f", *q) for q in bone_quat)
    b += b"".join(struct.pack("<3f", *o) for o in bone_off)
    b += struct.pack("<B", bones)
    return b


seeds = {
    "tracking": pose(),
    "lost_no_bones": pose(status=2, conf=0.0, bones=0),
    "nan": pose(root=(NAN, NAN, NAN), quat=(NAN, 0, 0, 0), angles=[NAN] * 19,
                joints=[[NAN] * 3] * 15, bone_quat=[[NAN] * 4] * 17, conf=NAN),
    "inf": pose(root=(INF, -INF, INF), angles=[INF, -INF] * 9 + [INF], joints=[[-INF, INF, 0.0]] * 15,
                bone_off=[[INF, -INF, 0.0]] * 17, conf=INF),
    "huge": pose(root=(3e38, -3e38, 1e30), angles=[1e20] * 19, joints=[[-1e38, 1e38, 5e5]] * 15,
                 bone_quat=[[3e38, -3e38, 1e-45, 0.0]] * 17, used=255, total=255, status=0xffffffff),
    "time_extremes": pose(seq=2**64 - 1, t=(-(2**63), 2**63 - 1, -(2**63))),
}
here = os.path.dirname(os.path.abspath(__file__))
for target, tail in (("fuzz_osc_encoder", {"": b"\x00", "_vmc": b"\x01", "_root": b"\x00/stage/left"}),
                     ("fuzz_can_encoder", {"": struct.pack("<Q", 7)})):
    os.makedirs(os.path.join(here, target), exist_ok=True)
    for name, body in seeds.items():
        for suffix, t in tail.items():
            with open(os.path.join(here, target, name + suffix), "wb") as f:
                f.write(body + t)
