#!/usr/bin/env python3
"""Every built-in motion on the automatic rig of every generated drawing, as a new user would run
it (`skelanim drawing`): refusals, the most folded triangles in any frame, how far the bones turn
from the motion's own increments (the CLI's check of formula 7 per chain), the time, and the
share of the mesh's vertices in joint areas (Stage 2's unknowns, at the first key).

    cargo build --release && cargo run --release --example drawings && python3 scripts/drawings-table.py [DIR]

FOLLOW=directions runs the motions following the source's directions instead of its turns.
DIR defaults to target/drawings (the pictures `examples/drawings.rs` writes: a tuned set and a
held-out set drawn apart, humanoids and animals).
"""
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile

MOTIONS = ["walk", "run", "jump", "wave", "dance", "jacks", "zombie", "hop", "animal_walk"]
BIN = pathlib.Path("target/release/skelanim")


def run(args):
    return subprocess.run([str(BIN), *args], capture_output=True, text=True)


def main():
    folder = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "target/drawings")
    pictures = sorted(p for p in folder.iterdir() if p.suffix in (".jpg", ".png") and ".mask" not in p.name and ".found" not in p.name)
    print("| picture | motion | result | most folded triangles | turn error ° | ms | joint-area vertices |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for pic in pictures:
            for motion in MOTIONS:
                keys = pathlib.Path(tmp, f"{pic.stem}-{motion}.json")
                r = run(["drawing", str(pic), "--motion", motion, "--follow", os.environ.get("FOLLOW", "turns"), "--json", str(keys)])
                if r.returncode != 0:
                    line = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
                    print(f"| {pic.stem} | {motion} | refused: {line} | | | | |")
                    continue
                out = r.stdout.strip().splitlines()[-1]
                folds = re.search(r"at most (\d+) folded", out)
                ms = re.search(r"(\d+) ms", out)
                turn = re.search(r"within ([\d.]+)°", out)
                share = ""
                rig = keys.with_name(keys.stem + ".rig.json")
                first = json.loads(keys.read_text())["keys"][0]
                pose = pathlib.Path(tmp, "pose.json")
                pose.write_text(json.dumps({"joints": first["joints"]}))
                mesh = pathlib.Path(tmp, "mesh.json")
                d = run(["deform", str(pic), "--rig", str(rig), "--pose", str(pose), "--json", str(mesh)])
                if d.returncode == 0:
                    m = json.loads(mesh.read_text())
                    joint, total = m["stats"]["joint_vertices"], len(m["vertices"])
                    share = f"{joint} of {total} ({100 * joint / total:.0f}%)"
                print(f"| {pic.stem} | {motion} | ok | {folds.group(1) if folds else '?'} | {turn.group(1) if turn else '?'} | {ms.group(1) if ms else '?'} | {share} |")


if __name__ == "__main__":
    main()
