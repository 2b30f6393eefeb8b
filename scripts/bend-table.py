#!/usr/bin/env python3
"""Each limb of the automatic rig of every generated drawing bent 90° at its last joint, both
ways, as a drag of its end does (the end bone turns about the joint before it, keeping its
length): folded triangles after Stage 2 and the share of vertices in joint areas.

    cargo build --release && cargo run --release --example drawings && python3 scripts/bend-table.py [DIR]
"""
import json
import math
import pathlib
import subprocess
import sys
import tempfile

BIN = pathlib.Path("target/release/skelanim")
LIMBS = ["arm_left", "arm_right", "leg_left", "leg_right", "leg_front_left", "leg_front_right", "leg_back_left", "leg_back_right"]


def run(args):
    return subprocess.run([str(BIN), *args], capture_output=True, text=True)


def main():
    folder = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/drawings")
    pictures = sorted(p for p in folder.iterdir() if p.suffix in (".jpg", ".png") and "." not in p.stem)
    print("| picture | limbs bent | with no fold | most folds | joint-area share |")
    print("|---|---|---|---|---|")
    totals = [0, 0]
    with tempfile.TemporaryDirectory() as tmp:
        for pic in pictures:
            keys = pathlib.Path(tmp, "keys.json")
            r = run(["drawing", str(pic), "--motion", "walk", "--json", str(keys)])
            if r.returncode != 0:
                print(f"| {pic.stem} | refused: {r.stderr.strip()} | | | |")
                continue
            rig = json.loads(keys.with_name("keys.rig.json").read_text())
            joints, roles = rig["joints"], rig.get("roles", {})
            bent, clean, worst, shares = 0, 0, 0, []
            for role in LIMBS:
                chain = roles.get(role)
                if not chain or len(chain) < 3:
                    continue
                a, b = chain[-2], chain[-1]
                for sign in (1, -1):
                    pose = [list(p) for p in joints]
                    dx, dy = joints[b][0] - joints[a][0], joints[b][1] - joints[a][1]
                    c, s = math.cos(sign * math.pi / 2), math.sin(sign * math.pi / 2)
                    pose[b] = [joints[a][0] + c * dx - s * dy, joints[a][1] + s * dx + c * dy]
                    pj = pathlib.Path(tmp, "pose.json")
                    pj.write_text(json.dumps({"joints": pose}))
                    mesh = pathlib.Path(tmp, "mesh.json")
                    d = run(["deform", str(pic), "--rig", str(keys.with_name("keys.rig.json")), "--pose", str(pj), "--json", str(mesh)])
                    if d.returncode != 0:
                        continue
                    m = json.loads(mesh.read_text())
                    folds = m["stats"]["inverted_triangles"]
                    bent += 1
                    clean += folds == 0
                    worst = max(worst, folds)
                    shares.append(100 * m["stats"]["joint_vertices"] / len(m["vertices"]))
            totals[0] += bent
            totals[1] += clean
            share = f"{min(shares):.0f}–{max(shares):.0f}%" if shares else ""
            print(f"| {pic.stem} | {bent} | {clean} | {worst} | {share} |")
    print(f"\n{totals[1]} of {totals[0]} bends with no fold")


if __name__ == "__main__":
    main()
