// §3.4 depth: parts that overlap after a pose are tinted red; clicking a part brings its region
// in front of the others.
import type { Tool } from "./tool";

export const depthTool: Tool = {
  id: "depth",
  label: "Depth",
  key: "d",
  mode: "pose",
  hint: (ctx) =>
    (ctx.store.state.summary?.overlaps ?? 0) > 0
      ? "Red parts overlap: click the part that should be in front."
      : "Click a part to bring it in front (overlapping parts show red after a pose).",
  down(p, ctx) {
    ctx.engine.bringToFront(p.image[0], p.image[1]);
    ctx.changed();
  },
  move() {},
  up() {},
  cancel() {},
};
