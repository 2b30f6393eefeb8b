#!/usr/bin/env python3
"""§4.1 The tracker on clips of figures drawn at random (`examples/clips.rs`): every clip of the
`tuning` set (seeds 1–120) and the `heldout` set (seeds 1001–1020, fixed before any tuning and
only to be measured) tracked from 15 px squares on the first frame's joints, in each mode, and
measured over frames 1–30 against the true joints. Prints, per clip and mode, the mean and
95th-percentile error (issue 29's target: ≤ 3 px and ≤ 8 px) and whether a left or right limb
end is swapped or merged at frame 30 (tracked nearer the other side's true place than its own),
then per set how many clips meet the target. Where OpenCV is installed (`pip install
opencv-contrib-python-headless`, with Pillow to read the GIFs), its CSRT and KCF trackers run
beside them on the same squares, one tracker a joint.

Run: cargo build --release && cargo run --release --example clips && python3 scripts/track-clips.py [DIR]
"""

import json
import math
import os
import pathlib
import subprocess
import sys
import tempfile

CLI = pathlib.Path(__file__).resolve().parent.parent / "target" / "release" / "skelanim"
try:
    import cv2
    import numpy
    from PIL import Image, ImageSequence
except ImportError:
    cv2 = None
MODES = os.environ.get("MODES", "robust,paper" + (",csrt,kcf" if cv2 else "")).split(",")
FRAMES = 30
# Near and far sides' elbows, hands, knees and ankles (examples/clips.rs numbers the joints).
PAIRS = [(4, 7), (5, 8), (10, 13), (11, 14)]


def errors(track, truth):
    out = []
    for f, t in zip(track["frames"][1 : FRAMES + 1], truth["frames"][1 : FRAMES + 1]):
        for a, b in zip(f["joints"], t["joints"]):
            out.append(math.dist(a, b))
    return out


def mixed(track, truth):
    """Limb ends at frame 30 nearer the other side's true place than their own."""
    f, t = track["frames"][FRAMES]["joints"], truth["frames"][FRAMES]["joints"]
    bad = 0
    for a, b in PAIRS:
        if math.dist(t[a], t[b]) < 12:
            continue
        for j, other in ((a, b), (b, a)):
            if math.dist(f[j], t[other]) < math.dist(f[j], t[j]):
                bad += 1
    return bad


def report(name, mode, track, truth, summary):
    e = sorted(errors(track, truth))
    mean, p95 = sum(e) / len(e), e[len(e) * 95 // 100]
    m = mixed(track, truth)
    print(f"| {name} | {mode} | {mean:.1f} | {p95:.1f} | {m} |")
    s = summary.setdefault((name.split("-")[0], mode), [0, 0, 0, 0, 0, 0])
    s[0] += 1
    s[1] += mean <= 3 and p95 <= 8
    s[2] += m == 0
    if "alike" in name:
        s[3] += 1
        s[4] += mean <= 3 and p95 <= 8
    s[5] += mean


def opencv(kind, gif, init):
    """Each joint followed by its own OpenCV tracker from its square on the first frame."""
    make = {"csrt": cv2.TrackerCSRT_create, "kcf": cv2.TrackerKCF_create}[kind]
    frames = [cv2.cvtColor(numpy.array(f.convert("RGB")), cv2.COLOR_RGB2BGR) for f in ImageSequence.Iterator(Image.open(gif))]
    trackers, joints = [], []
    for r in init["rects"]:
        t = make()
        t.init(frames[0], (int(r["x"] - r["w"] / 2), int(r["y"] - r["h"] / 2), int(r["w"]), int(r["h"])))
        trackers.append(t)
        joints.append([r["x"], r["y"]])
    out = [{"joints": [list(j) for j in joints]}]
    for f in frames[1:]:
        for k, t in enumerate(trackers):
            ok, (x, y, w, h) = t.update(f)
            if ok:
                joints[k] = [x + w / 2, y + h / 2]
        out.append({"joints": [list(j) for j in joints]})
    return {"frames": out}


def off_picture(folder, name):
    """Whether a first-frame joint's square reaches off the clip's picture (init.json is refused)."""
    init = json.loads((folder / f"{name}.init.json").read_text())
    with open(folder / f"{name}.gif", "rb") as f:
        head = f.read(10)
    w, h = int.from_bytes(head[6:8], "little"), int.from_bytes(head[8:10], "little")
    return any(r["x"] - r["w"] / 2 < 0 or r["y"] - r["h"] / 2 < 0 or r["x"] + r["w"] / 2 > w or r["y"] + r["h"] / 2 > h for r in init["rects"])


def main():
    folder = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/clips")
    clips = sorted(p.name[: -len(".gif")] for p in folder.glob("*.gif"))
    summary = {}
    print("| clip | mode | mean px | 95th px | mixed limb ends at frame 30 |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in clips:
            truth = json.loads((folder / f"{name}.truth.json").read_text())
            if off_picture(folder, name):
                # A joint starting off the picture cannot be marked; every mode refuses it.
                print(f"| {name} | all | skipped: a joint's square starts off the picture | | |")
                continue
            for mode in MODES:
                if mode in ("csrt", "kcf"):
                    init = json.loads((folder / f"{name}.init.json").read_text())
                    track = opencv(mode, folder / f"{name}.gif", init)
                    report(name, mode, track, truth, summary)
                    continue
                out = pathlib.Path(tmp, f"{name}-{mode}.json")
                # SET="pull=0.2 span=0.8" sweeps the figure mode's settings, ROBUST_SET the robust
                # mode's (the paper's mode has none).
                sweep = {"figure": "SET", "robust": "ROBUST_SET"}.get(mode)
                settings = [a for s in os.environ.get(sweep, "").split() for a in ("--set", s)] if sweep else []
                r = subprocess.run(
                    [str(CLI), "track", str(folder / f"{name}.gif"), "--init", str(folder / f"{name}.init.json"), "--mode", mode, "--json", str(out)] + settings,
                    capture_output=True,
                    text=True,
                )
                if r.returncode != 0:
                    print(f"| {name} | {mode} | failed: {r.stderr.strip().splitlines()[-1]} | | |")
                    continue
                report(name, mode, json.loads(out.read_text()), truth, summary)
    print()
    print("| set | mode | clips | within 3 / 8 px | no mixed limb at frame 30 | alike clips within 3 / 8 px | mean of means px |")
    print("|---|---|---|---|---|---|---|")
    for (set_, mode), s in sorted(summary.items()):
        print(f"| {set_} | {mode} | {s[0]} | {s[1]} | {s[2]} | {s[4]} of {s[3]} | {s[5] / s[0]:.1f} |")


if __name__ == "__main__":
    main()
