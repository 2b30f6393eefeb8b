#!/usr/bin/env python3
"""§4.1 The figure tracker's speed, side by side: each NAME=BINARY[:SET,SET...] given tracks the
same clips (the tuning clips `tuning-1-*` to `tuning-8-*` of DIR, made by `cargo run --release
--example clips -- DIR`) in turns, two rounds, GIF decoding included, and prints frames a second
for each. Run in one go, so that a loaded machine slows every one alike.

Run: python3 scripts/track-speed.py DIR now=target/release/skelanim one=target/release/skelanim:starts=1
"""

import json
import pathlib
import subprocess
import sys
import time


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    folder = pathlib.Path(sys.argv[1])
    runs = {}
    for arg in sys.argv[2:]:
        name, _, rest = arg.partition("=")
        binary, _, sets = rest.partition(":")
        runs[name] = (binary, [x for s in sets.split(",") if s for x in ("--set", s)])
    clips = sorted(p.with_suffix("") for p in folder.glob("tuning-[1-8]-*.gif"))
    if not clips:
        sys.exit(f"track-speed: no tuning-1 to tuning-8 clips in {folder}")
    spent = {name: 0.0 for name in runs}
    for _ in range(2):
        for name, (binary, sets) in runs.items():
            for c in clips:
                t = time.perf_counter()
                subprocess.run([binary, "track", f"{c}.gif", "--init", f"{c}.init.json", "--mode", "figure",
                                "--json", "/dev/null", *sets], check=True, capture_output=True)
                spent[name] += time.perf_counter() - t
    frames = 2 * sum(len(json.loads(pathlib.Path(f"{c}.truth.json").read_text())["frames"]) - 1 for c in clips)
    for name, s in spent.items():
        print(f"{name}: {frames / s:.1f} frames a second ({s:.1f} s for {frames} frames)")


if __name__ == "__main__":
    main()
