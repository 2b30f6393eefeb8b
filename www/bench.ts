// The wasm timing page: times the template build at 512² and 1024², and the two deformation
// stages on the rigged sample and on a slender limb at several mesh sizes, and the joint tracker
// (10 joints, 15×15 templates, r = 16) in both modes, and prints the medians.
import { timing } from "./engine";

interface ModelTiming {
  size: number;
  density: number;
  times_ms: number[];
  vertices: number;
  triangles: number;
}

interface DeformTiming {
  vertices: number;
  joint_vertices: number;
  unknowns: number;
  iterations: number;
  precompute_ms: number;
  stage1_ms: number[];
  stage2_ms: number[];
  warm_ms: number[];
}

function median(xs: number[]): number {
  const s = [...xs].sort((a, b) => a - b);
  return Number(s[Math.floor(s.length / 2)].toFixed(3));
}

async function run(): Promise<void> {
  const { time_bvh, time_deform, time_model_build, time_track } = await timing();
  const out = document.getElementById("result");
  if (!out) return;
  const model = [];
  for (const size of [512, 1024]) {
    time_model_build(size, 12, 2); // warm-up
    const t = time_model_build(size, 12, 15) as ModelTiming;
    model.push({ size: t.size, density: t.density, vertices: t.vertices, triangles: t.triangles, median_ms: median(t.times_ms), min_ms: Math.min(...t.times_ms) });
  }
  const deform = [];
  // The sample at about the paper's flower, ~1k, ~5k and ~20k vertices; then the slender limb
  // at ~1k, ~5k and ~20k.
  const cases: [number, number, boolean][] = [
    [256, 12, false],
    [512, 11, false],
    [512, 4.6, false],
    [1024, 4.6, false],
    [1000, 8, true],
    [1000, 3.4, true],
    [2000, 3.4, true],
  ];
  for (const [size, density, slender] of cases) {
    const t = time_deform(size, density, 7, slender) as DeformTiming;
    deform.push({
      shape: slender ? "slender" : "sample",
      vertices: t.vertices,
      joint_vertices: t.joint_vertices,
      unknowns: t.unknowns,
      unknown_share: Number((t.unknowns / t.vertices).toFixed(3)),
      iterations: t.iterations,
      precompute_ms: Number(t.precompute_ms.toFixed(2)),
      stage1_median_ms: median(t.stage1_ms),
      stage2_median_ms: median(t.stage2_ms),
      warm_median_ms: median(t.warm_ms),
    });
  }
  const track = [];
  // "figure-frames": the figure mode without its whole-clip pass, beside it in the same run.
  for (const mode of ["paper", "robust", "figure", "figure-frames"]) {
    time_track(10, mode, 1); // warm-up
    const t = time_track(30, mode, 5) as { frames: number; joints: number; times_ms: number[] };
    const ms = median(t.times_ms);
    track.push({ mode, joints: t.joints, frames: t.frames, median_ms: ms, frames_per_second: Number(((t.frames - 1) / (ms / 1000)).toFixed(0)) });
  }
  // A 10,000-frame take (the CMU library's long ones): parsed, then posed and seen flat, then
  // 30 s of it put on the sample's timeline at 24 fps (issue 32's 200 ms and 1 s).
  time_bvh(200, 1); // warm-up
  const b = time_bvh(10_000, 5) as { frames: number; joints: number; bytes: number; keys: number; parse_ms: number[]; project_ms: number[]; apply_ms: number[] };
  const bvh = {
    frames: b.frames,
    joints: b.joints,
    bytes: b.bytes,
    parse_ms: median(b.parse_ms),
    project_ms: median(b.project_ms),
    parse_and_project_ms: median(b.parse_ms.map((p, i) => p + b.project_ms[i])),
    apply_30s_ms: median(b.apply_ms),
    keys: b.keys,
  };
  out.textContent = JSON.stringify({ model, deform, track, bvh }, null, 2);
  document.body.dataset.done = "1";
}

run().catch((e) => {
  const out = document.getElementById("result");
  if (out) out.textContent = `failed: ${e instanceof Error ? e.message : String(e)}`;
  document.body.dataset.done = "1";
});
