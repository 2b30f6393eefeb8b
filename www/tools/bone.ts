// Rigging: drag from one joint to another to join them with a bone. Either end may be empty
// canvas: a joint is placed there (snapped like the Joint tool). Alt-click a bone to remove it.
import { distance, type Pointer, type Tool, type ToolContext } from "./tool";

let from: [number, number] | null = null;

export const boneTool: Tool = {
  id: "bone",
  label: "Bone",
  key: "b",
  mode: "rig",
  hint: () => "Drag from joint to joint to make a bone (an empty end gets a new joint). Alt-click a bone removes it.",
  down(p: Pointer, ctx: ToolContext) {
    if (p.alt) {
      const b = ctx.engine.boneAt(p.image[0], p.image[1], ctx.pickRadius());
      if (b >= 0) {
        ctx.engine.deleteBone(b);
        ctx.changed();
      }
      return;
    }
    from = p.image;
  },
  move(p, ctx) {
    if (!from) return;
    ctx.layer.line(from, p.image);
  },
  up(p, ctx) {
    const a = from;
    from = null;
    ctx.layer.clear();
    if (!a) return;
    if (distance(a, p.image) < ctx.pickRadius() * 0.5) {
      ctx.store.set({ hint: "Drag from one joint to another: a bone needs two ends." });
      return;
    }
    ctx.engine.connect(a, p.image, ctx.pickRadius());
    ctx.changed();
  },
  cancel(ctx) {
    from = null;
    ctx.layer.clear();
  },
};
