// §3.4 fine tuning with a sketch curve: draw the outline you want along the silhouette; the
// stretch of outline between the curve's ends moves onto it along its needles.
import type { Pointer, Tool, ToolContext } from "./tool";

let curve: [number, number][] | null = null;

export const curveTool: Tool = {
  id: "curve",
  label: "Curve",
  key: "c",
  mode: "pose",
  hint: () => "Draw along the outline where it should be: that stretch of the silhouette moves onto your curve.",
  down(p: Pointer) {
    curve = [p.image];
  },
  move(p, ctx: ToolContext) {
    if (!curve) return;
    curve.push(p.image);
    ctx.layer.stroke(curve);
  },
  up(_p, ctx) {
    const done = curve;
    curve = null;
    ctx.layer.clear();
    if (!done || done.length < 2) {
      ctx.store.set({ hint: "Draw a curve along the outline, not a click." });
      return;
    }
    ctx.engine.tuneCurve(done.flat(), true);
    ctx.changed();
  },
  cancel(ctx) {
    curve = null;
    ctx.layer.clear();
  },
};
