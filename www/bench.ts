// The wasm timing page: times the template build at 512² and 1024² and prints the medians.
import init, { time_model_build } from "../pkg/skelanim.js";

interface Timing {
  size: number;
  density: number;
  times_ms: number[];
  vertices: number;
  triangles: number;
}

function median(xs: number[]): number {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
}

async function run(): Promise<void> {
  await init();
  const out = document.getElementById("result");
  if (!out) return;
  const rows = [];
  for (const size of [512, 1024]) {
    time_model_build(size, 12, 2); // warm-up
    const t = time_model_build(size, 12, 15) as Timing;
    rows.push({
      size: t.size,
      density: t.density,
      vertices: t.vertices,
      triangles: t.triangles,
      median_ms: Number(median(t.times_ms).toFixed(2)),
      min_ms: Number(Math.min(...t.times_ms).toFixed(2)),
    });
  }
  out.textContent = JSON.stringify(rows, null, 2);
  document.body.dataset.done = "1";
}

run().catch((e) => {
  const out = document.getElementById("result");
  if (out) out.textContent = `failed: ${e instanceof Error ? e.message : String(e)}`;
  document.body.dataset.done = "1";
});
