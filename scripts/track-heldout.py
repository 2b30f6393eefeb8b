#!/usr/bin/env python3
"""§4.1 The tracker on clips made apart from its tests: the built-in character waving twice (the
keys of assets/sample_keys.json played through and again, 33 frames; the robust mode was worked
on against this one) or, with CLIP=jacks, doing jumping jacks (kept out of all tuning). Each is
rendered by `skelanim animate` over BACKGROUND, tracked from squares (SIDE, 15 px) on the rig's
joints, and measured at every frame after the first against the skeleton's own pose there
(`animate --json`). Prints, per mode and radius, the mean and 95th-percentile error (target for
the robust mode: ≤ 3 px and ≤ 8 px) and each joint's mean and worst error. CHARACTER=robot puts
the clips on a second character drawn here instead of the sample.

Run: cargo build --release && python3 scripts/track-heldout.py
"""

import json
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.path.join(ROOT, "target", "release", "skelanim")
# The backdrop behind the character (RRGGBB); one near skin colour makes the hands hard.
BACKGROUND = os.environ.get("BACKGROUND", "f0e8d8")
# The side of the joint rectangles (the page's Joints from rig makes 21 on a 512 px picture).
SIDE = int(os.environ.get("SIDE", "15"))
# "wave" (the sample's keys, played twice), "jacks" (jumping jacks made here from the rig: arms
# swung overhead, legs apart, a 12 px hop, twice) or "kicks" (kicks to either side with punches,
# a lean and a step, 6 frames a key; made after the tracker's limb strips, measured once and then
# worked on), "squats" (made after the limb strips, measured once and then worked on), or "walk",
# "run" or "jump" (the built-in motions, captured from the project's own drawn figures, put on the
# sample: never tuned on).
CLIP = os.environ.get("CLIP", "wave")
# "sample" (the built-in character) or "robot" (a second character drawn here, with other colours
# and proportions and the sample's bones, made to measure the tracker on a figure it was never
# worked on; needs Pillow). The robot takes every clip but the wave, which is the sample's keys;
# the built-in motions are put onto its rig by each bone's turn and length ratio (§4.2).
CHARACTER = os.environ.get("CHARACTER", "sample")
# The tracker runs, as mode:radius pairs (RUNS=robust:24 for the default alone).
RUNS = [(m, int(r)) for m, r in (run.split(":") for run in os.environ.get(
    "RUNS", "robust:16,robust:24,robust:32,paper:16").split(","))]


def turned(joints, bones, pivot, child, degrees):
    """The joints with `child` and everything hanging from it turned about joint `pivot`."""
    out = [list(p) for p in joints]
    moving, k = [child], 0
    while k < len(moving):
        moving += [b for a, b in bones if a == moving[k]]
        k += 1
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    ox, oy = joints[pivot]
    for j in moving:
        dx, dy = out[j][0] - ox, out[j][1] - oy
        out[j] = [ox + c * dx - s * dy, oy + s * dx + c * dy]
    return out


def jacks(rig):
    """Rest, open, rest, open, rest at frames 0, 8, 16, 24, 32."""
    rest, bones = rig["joints"], rig["bones"]
    # Sample joints: 3/4/5 left shoulder, elbow, hand; 6/7/8 right; 9/10 left hip, knee; 12/13 right.
    open_ = turned(rest, bones, 3, 4, 80)
    open_ = turned(open_, bones, 4, 5, 25)
    open_ = turned(open_, bones, 6, 7, -80)
    open_ = turned(open_, bones, 7, 8, -25)
    open_ = turned(open_, bones, 9, 10, 18)
    open_ = turned(open_, bones, 12, 13, -18)
    open_ = [[x, y - 12] for x, y in open_]
    return [{"frame": 8 * k, "joints": open_ if k % 2 else rest} for k in range(5)]


def kicks(rig):
    """Kicks to either side with punches and a lean, 6 frames a key: rest, right kick, rest, left
    kick, rest, right kick with the other arm, the figure stepping 8 px right each key."""
    rest, bones = rig["joints"], rig["bones"]

    def pose(side, lean, punch):
        # Sample joints: 1 neck, 2 pelvis; 3/4/5 left arm, 6/7/8 right; 9/10/11 left leg, 12/13/14
        # right.
        p = turned(rest, bones, 2, 1, lean)
        if side > 0:
            p = turned(p, bones, 12, 13, -60)
            p = turned(p, bones, 13, 14, 50)
        else:
            p = turned(p, bones, 9, 10, 60)
            p = turned(p, bones, 10, 11, -50)
        if punch > 0:
            p = turned(p, bones, 3, 4, 40)
            p = turned(p, bones, 4, 5, 70)
            p = turned(p, bones, 6, 7, -20)
        else:
            p = turned(p, bones, 6, 7, -40)
            p = turned(p, bones, 7, 8, -70)
            p = turned(p, bones, 3, 4, 20)
        return p

    poses = [rest, pose(1, -10, 1), rest, pose(-1, 10, -1), rest, pose(1, -10, -1)]
    return [{"frame": 6 * k, "joints": [[x + 8 * k, y] for x, y in p]}
            for k, p in enumerate(poses)]


def squats(rig):
    """Squats, 7 frames a key: rest, a squat with the arms raised forward, rest, a squat leaning
    to one side with the arms out, rest. Made after the tracker was last changed, to be measured
    once."""
    rest, bones = rig["joints"], rig["bones"]

    def squat(lean, arms):
        p = turned(rest, bones, 9, 10, 35)
        p = turned(p, bones, 10, 11, -55)
        p = turned(p, bones, 12, 13, -35)
        p = turned(p, bones, 13, 14, 55)
        p = turned(p, bones, 2, 1, lean)
        p = turned(p, bones, 3, 4, arms)
        p = turned(p, bones, 4, 5, 20)
        p = turned(p, bones, 6, 7, -arms)
        p = turned(p, bones, 7, 8, -20)
        # Everything but the feet drops 22 px with the bent knees. The bent legs still lift the
        # feet about 26 px off the ground: the clip was measured like this, so it stays so.
        return [[x, y + (22 if j not in (11, 14) else 0)] for j, (x, y) in enumerate(p)]

    poses = [rest, squat(0, 70), rest, squat(8, 100), rest]
    return [{"frame": 7 * k, "joints": p} for k, p in enumerate(poses)]


# The robot's joints, in the sample's order: head top, neck, pelvis, left shoulder, elbow, hand,
# right shoulder, elbow, hand, left hip, knee, foot, right hip, knee, foot.
ROBOT_JOINTS = [[256, 48], [256, 142], [256, 300], [204, 168], [176, 238], [156, 306],
                [308, 168], [336, 238], [356, 306], [234, 312], [228, 386], [224, 452],
                [278, 312], [284, 386], [288, 452]]


def robot(path, joints, bones):
    """A boxy robot over a transparent backdrop: grey head with a visor, orange body with a
    panel, teal arms with dark grey hands, purple legs with black boots, each limb drawn along
    its bone."""
    try:
        from PIL import Image, ImageDraw
    except ImportError:
        sys.exit("track-heldout: CHARACTER=robot draws with Pillow (pip install pillow)")
    img = Image.new("RGBA", (512, 512), (0, 0, 0, 0))
    d = ImageDraw.Draw(img)
    ink = (30, 30, 40, 255)

    def limb(a, b, width, colour):
        (x0, y0), (x1, y1) = joints[a], joints[b]
        d.line([(x0, y0), (x1, y1)], fill=ink, width=width + 6)
        for x, y in ((x0, y0), (x1, y1)):
            r = (width + 6) / 2
            d.ellipse([x - r, y - r, x + r, y + r], fill=ink)
        d.line([(x0, y0), (x1, y1)], fill=colour, width=width)
        for x, y in ((x0, y0), (x1, y1)):
            r = width / 2
            d.ellipse([x - r, y - r, x + r, y + r], fill=colour)

    for a, b in ((9, 10), (10, 11), (12, 13), (13, 14)):
        limb(a, b, 30, (120, 70, 160, 255))
    for x, y in (joints[11], joints[14]):
        d.rounded_rectangle([x - 26, y - 4, x + 22, y + 22], 8, fill=(20, 20, 20, 255))
    d.rounded_rectangle([198, 150, 314, 322], 14, fill=(230, 130, 40, 255), outline=ink, width=4)
    d.rectangle([224, 190, 288, 250], fill=(250, 200, 90, 255), outline=ink, width=3)
    for k, c in enumerate([(200, 40, 40, 255), (40, 160, 60, 255), (40, 90, 200, 255)]):
        d.ellipse([230 + 20 * k, 268, 244 + 20 * k, 282], fill=c, outline=ink)
    for a, b in ((3, 4), (4, 5), (6, 7), (7, 8)):
        limb(a, b, 24, (50, 170, 170, 255))
    for x, y in (joints[5], joints[8]):
        d.ellipse([x - 17, y - 17, x + 17, y + 17], fill=(90, 90, 100, 255), outline=ink, width=3)
    d.rectangle([244, 120, 268, 156], fill=(150, 150, 160, 255), outline=ink, width=3)
    d.rounded_rectangle([206, 40, 306, 128], 18, fill=(170, 175, 185, 255), outline=ink, width=4)
    d.rounded_rectangle([222, 66, 290, 92], 8, fill=(40, 200, 230, 255), outline=ink, width=3)
    img.save(path)


def onto(frames, source_rest, target_rest, bones):
    """Each frame of a motion put onto another rig of the same bones (§4.2, formulas 7–8): every
    bone turned from its rest angle as the source's is and scaled by its length ratio, the root
    (joint 1, the neck) moved as the source's, scaled by the two skeletons' sizes."""
    size = lambda js: sum(math.dist(js[a], js[b]) for a, b in bones)
    scale = size(target_rest) / size(source_rest)
    out = []
    for js in frames:
        t = [None] * len(js)
        t[1] = [target_rest[1][0] + (js[1][0] - source_rest[1][0]) * scale,
                target_rest[1][1] + (js[1][1] - source_rest[1][1]) * scale]
        pending = list(bones)
        while pending:
            for a, b in list(pending):
                if t[a] is None and t[b] is not None:
                    a, b = b, a
                if t[a] is None:
                    continue
                pending.remove([a, b] if [a, b] in pending else [b, a])
                turn = (math.atan2(js[b][1] - js[a][1], js[b][0] - js[a][0])
                        - math.atan2(source_rest[b][1] - source_rest[a][1],
                                     source_rest[b][0] - source_rest[a][0]))
                ratio = math.dist(js[a], js[b]) / math.dist(source_rest[a], source_rest[b])
                vx = target_rest[b][0] - target_rest[a][0]
                vy = target_rest[b][1] - target_rest[a][1]
                c, s = math.cos(turn), math.sin(turn)
                t[b] = [t[a][0] + ratio * (c * vx - s * vy), t[a][1] + ratio * (s * vx + c * vy)]
        out.append(t)
    return out


def run(*args):
    subprocess.run([CLI, *args], check=True, capture_output=True)


def main():
    if not os.path.exists(CLI):
        sys.exit(f"track-heldout: build the CLI first (cargo build --release): {CLI} is missing")
    work = tempfile.mkdtemp(prefix="track-heldout-")
    path = lambda name: os.path.join(work, name)
    rig_path = os.path.join(ROOT, "assets", "sample_rig.json")
    keys_path = os.path.join(ROOT, "assets", "sample_keys.json")
    run("sample", path("sample.png"))
    with open(rig_path) as f:
        rig = json.load(f)
    sample_rest = rig["joints"]
    if CHARACTER == "robot":
        if CLIP == "wave":
            sys.exit("track-heldout: the wave is the sample's own keys; pick another CLIP for the robot")
        rig = {"joints": ROBOT_JOINTS, "bones": rig["bones"]}
        rig_path = path("robot_rig.json")
        with open(rig_path, "w") as f:
            json.dump(rig, f)
        robot(path("sample.png"), rig["joints"], rig["bones"])
    if CLIP == "jacks":
        twice = jacks(rig)
    elif CLIP == "kicks":
        twice = kicks(rig)
    elif CLIP == "squats":
        twice = squats(rig)
    elif CLIP in ("walk", "run", "jump"):
        # A built-in motion (captured from the project's own drawn figures, never from the
        # sample) put on the sample frame by frame, after its rest pose.
        with open(os.path.join(ROOT, "assets", "motions", CLIP + ".json")) as f:
            motion = json.load(f)["frames"]
        # Played at half speed (a key every other frame, in-betweens between), out of rest over
        # 6 frames: at full speed the run's feet move up to 85 px a frame.
        moved = [m["joints"] for m in motion]
        if CHARACTER == "robot":
            moved = onto(moved, sample_rest, rig["joints"], rig["bones"])
        twice = [{"frame": 0, "joints": rig["joints"]}] + [
            {"frame": 6 + 2 * k, "joints": js} for k, js in enumerate(moved)]
    else:
        with open(keys_path) as f:
            wave = json.load(f)["keys"]
        # The wave, then the wave again from its last key.
        span = wave[-1]["frame"]
        twice = wave + [dict(k, frame=k["frame"] + span) for k in wave[1:]]
    with open(path("keys.json"), "w") as f:
        json.dump({"keys": twice}, f)
    run("animate", path("sample.png"), "--rig", rig_path, "--keys", path("keys.json"),
        "--background", BACKGROUND, "--gif", path("wave.gif"), "--json", path("truth.json"))
    with open(path("truth.json")) as f:
        truth = json.load(f)["keys"]
    with open(path("init.json"), "w") as f:
        json.dump({"rects": [{"x": x, "y": y, "w": SIDE, "h": SIDE} for x, y in rig["joints"]],
                   "bones": rig["bones"]}, f)
    for mode, radius in RUNS:
        out = path(f"track-{mode}-{radius}.json")
        run("track", path("wave.gif"), "--init", path("init.json"), "--mode", mode,
            "--radius", str(radius), "--json", out)
        with open(out) as f:
            frames = json.load(f)["frames"]
        # A joint outside the picture (the jump's hands above it) cannot be seen: left out.
        inside = lambda p: 0 <= p[0] < 512 and 0 <= p[1] < 512
        per_joint = [[math.dist(a, b) if inside(b) else 0.0
                      for a, b in zip(frames[k]["joints"], truth[k]["joints"])]
                     for k in range(1, min(len(frames), len(truth)))]
        errors = sorted(math.dist(a, b) for k in range(1, min(len(frames), len(truth)))
                        for a, b in zip(frames[k]["joints"], truth[k]["joints"]) if inside(b))
        print(f"{mode} r={radius}: mean {sum(errors) / len(errors):.2f} px, "
              f"p95 {errors[int(len(errors) * 0.95)]:.2f} px, worst {errors[-1]:.1f} px "
              f"over {len(per_joint)} frames")
        print("  joint mean: " + " ".join(
            f"{sum(r[j] for r in per_joint) / len(per_joint):.0f}" for j in range(len(rig["joints"]))))
        print("  joint worst: " + " ".join(
            f"{max(r[j] for r in per_joint):.0f}" for j in range(len(rig["joints"]))))


if __name__ == "__main__":
    main()
