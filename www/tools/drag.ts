// §3.4 fine tuning by point dragging, beyond the paper with a smooth falloff: the points within
// the radius follow the grabbed one, so a long drag bends the outline instead of making a spike.
import { distance, type Pointer, type Tool, type ToolContext } from "./tool";

let from: [number, number] | null = null;
let to: [number, number] = [0, 0];

export const dragTool: Tool = {
  id: "drag",
  label: "Drag",
  key: "g",
  mode: "pose",
  hint: (ctx) => `Drag any point of the character to reshape it; points within ${ctx.store.state.dragRadius} px follow smoothly (set the radius beside the tool).`,
  down(p: Pointer) {
    from = p.image;
    to = p.image;
  },
  move(p, ctx: ToolContext) {
    if (!from) return;
    to = p.image;
    ctx.engine.tuneDrag(from, to, ctx.store.state.dragRadius, false);
    ctx.redraw();
  },
  up(_p, ctx) {
    const start = from;
    from = null;
    if (!start) return;
    if (distance(start, to) < 0.5) {
      ctx.engine.cancelGesture();
      ctx.redraw();
      return;
    }
    ctx.engine.tuneDrag(start, to, ctx.store.state.dragRadius, true);
    ctx.changed();
  },
  cancel(ctx) {
    from = null;
    ctx.engine.cancelGesture();
    ctx.redraw();
  },
};
