#!/usr/bin/env python3
"""§3.3.3 against a whole-mesh ARAP: our Stage 2 (`skelanim deform`) beside libigl's
as-rigid-as-possible solver (`pip install libigl`) on the same slender arm bent 90° at the elbow,
the same mesh, the same Stage 1 start, in one run.

ARAP gets the whole mesh with the bones pinned: every vertex within PIN px of a bone's axis and
more than a joint's reach from the elbow is held where Stage 1 (the bone's rigid motion) puts it,
10 iterations from Stage 1, as in libigl's tutorial set-up. Ours solves only its joint areas to
convergence. Times are medians of RUNS, precompute apart from the per-pose solve; folds are
triangles turned over against the rest mesh; area is the change of the enclosed area.

Run: cargo build --release && python3 scripts/arap-compare.py
"""

import json
import os
import statistics
import struct
import subprocess
import sys
import tempfile
import time
import zlib

import numpy as np

try:
    import igl
except ImportError:
    sys.exit("arap-compare: libigl is missing (pip install libigl)")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.path.join(ROOT, "target", "release", "skelanim")
RUNS = 7
PIN = 4.0
RADIUS = 22.0
SHOULDER, ELBOW, WRIST = (60.0, 60.0), (390.0, 60.0), (720.0, 60.0)
WIDTH, HEIGHT = 780, 480
# Mesh densities (px between samples) giving about 0.4k, 1.5k, 3.2k and 5.6k vertices.
DENSITIES = [13.0, 5.8, 4.0, 3.0]


def write_png(path, width, height, rgb_of):
    """An 8-bit RGB PNG, row by row (filter 0)."""
    rows = b"".join(b"\0" + bytes(c for x in range(width) for c in rgb_of(x, y)) for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(rows, 6)))
        f.write(chunk(b"IEND", b""))


def segment_distance(p, a, b):
    p, a, b = np.asarray(p), np.asarray(a), np.asarray(b)
    t = np.clip(((p - a) @ (b - a)) / ((b - a) @ (b - a)), 0.0, 1.0)
    return np.linalg.norm(p - (a + np.outer(t, b - a)), axis=1)


def doubled_areas(v, f):
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])


def deform(work, density, stage1_only):
    out = os.path.join(work, "out.json")
    args = [CLI, "deform", os.path.join(work, "arm.png"), "--rig", os.path.join(work, "rig.json"),
            "--pose", os.path.join(work, "pose.json"), "--density", str(density), "--json", out]
    if stage1_only:
        args.append("--stage1-only")
    subprocess.run(args, check=True, capture_output=True)
    with open(out) as f:
        return json.load(f)


def main():
    if not os.path.exists(CLI):
        sys.exit(f"arap-compare: build the CLI first (cargo build --release): {CLI} is missing")
    work = tempfile.mkdtemp(prefix="arap-compare-")

    def inside(x, y):
        p = np.array([[x + 0.5, y + 0.5]])
        return segment_distance(p, SHOULDER, WRIST)[0] < RADIUS

    write_png(os.path.join(work, "arm.png"), WIDTH, HEIGHT,
              lambda x, y: (200, 60, 60) if abs(y + 0.5 - 60) < RADIUS + 1 and inside(x, y) else (255, 255, 255))
    bent_wrist = (ELBOW[0], ELBOW[1] + (WRIST[0] - ELBOW[0]))
    with open(os.path.join(work, "rig.json"), "w") as f:
        json.dump({"joints": [SHOULDER, ELBOW, WRIST], "bones": [[0, 1], [1, 2]]}, f)
    with open(os.path.join(work, "pose.json"), "w") as f:
        json.dump({"joints": [SHOULDER, ELBOW, bent_wrist]}, f)

    print("| vertices | ours: precompute | ours: Stage 2 | folds | area | ARAP: precompute | ARAP: 10 iterations | folds | area | ratio |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for density in DENSITIES:
        s1 = deform(work, density, True)
        rest = np.array(s1["rest_vertices"], dtype=np.float64)
        stage1 = np.array(s1["vertices"], dtype=np.float64)
        tris = np.array(s1["triangles"], dtype=np.int64)
        rest_sign = np.sign(doubled_areas(rest, tris))
        rest_area = abs(doubled_areas(rest, tris).sum()) / 2

        ours = [deform(work, density, False) for _ in range(RUNS)]
        ours_pre = statistics.median(o["stats"]["precompute_ms"] for o in ours)
        ours_ms = statistics.median(o["stats"]["stage2_ms"] for o in ours)
        ours_pos = np.array(ours[0]["vertices"], dtype=np.float64)
        ours_folds = int((doubled_areas(ours_pos, tris) * rest_sign <= 0).sum())
        ours_area = abs(doubled_areas(ours_pos, tris).sum()) / 2 / rest_area - 1

        # Bones pinned: near each bone's axis, away from the elbow, where Stage 1 is rigid.
        near = np.minimum(segment_distance(rest, SHOULDER, ELBOW), segment_distance(rest, ELBOW, WRIST))
        from_elbow = np.linalg.norm(rest - np.array(ELBOW), axis=1)
        pins = np.nonzero((near < PIN) & (from_elbow > 1.5 * RADIUS))[0].astype(np.int32)
        bc = stage1[pins]
        pre, solve = [], []
        for _ in range(RUNS):
            data = igl.ARAPData()
            data.max_iter = 10
            t = time.perf_counter()
            igl.arap_precomputation(rest, tris, 2, pins, data)
            pre.append((time.perf_counter() - t) * 1e3)
            t = time.perf_counter()
            arap = igl.arap_solve(bc, data, stage1.copy())
            solve.append((time.perf_counter() - t) * 1e3)
        arap_folds = int((doubled_areas(arap, tris) * rest_sign <= 0).sum())
        arap_area = abs(doubled_areas(arap, tris).sum()) / 2 / rest_area - 1
        arap_ms = statistics.median(solve)
        print(f"| {len(rest)} | {ours_pre:.1f} ms | {ours_ms:.2f} ms | {ours_folds} | {100 * ours_area:+.1f}% "
              f"| {statistics.median(pre):.1f} ms | {arap_ms:.2f} ms | {arap_folds} | {100 * arap_area:+.1f}% "
              f"| {arap_ms / ours_ms:.1f}× |")


if __name__ == "__main__":
    main()
