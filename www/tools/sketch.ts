// Posing by sketching (the paper's way): a stroke that starts on a joint re-poses the chain from
// there to the next branch point or end, its joints spaced along the stroke by their rest lengths,
// so a longer stroke stretches the limb and a shorter one squashes it.
import type { Pointer, Tool, ToolContext } from "./tool";

let stroke: [number, number][] | null = null;
let fits = false;

export const sketchTool: Tool = {
  id: "sketch",
  label: "Sketch",
  key: "s",
  mode: "pose",
  hint: () => "Start a stroke on a joint and draw the limb where you want it; draw limb after limb for the whole figure.",
  down(p: Pointer, ctx: ToolContext) {
    stroke = [p.image];
    fits = false;
    ctx.engine.beginPose();
  },
  move(p, ctx) {
    if (!stroke) return;
    stroke.push(p.image);
    ctx.layer.stroke(stroke);
    try {
      ctx.engine.sketchPreview(stroke.flat(), ctx.pickRadius() * 1.5);
      fits = true;
    } catch (e) {
      fits = false;
      if (stroke.length > 3) ctx.store.set({ hint: e instanceof Error ? e.message : String(e) });
    }
    ctx.redraw();
  },
  up(_p, ctx) {
    const done = stroke;
    stroke = null;
    ctx.layer.clear();
    if (!done) return;
    if (fits) {
      ctx.engine.commitPose("sketch");
    } else {
      ctx.engine.cancelGesture();
      ctx.store.set({ message: "That stroke did not start on a joint or was too short: start on a white joint dot and draw along the limb." });
    }
    ctx.changed();
  },
  cancel(ctx) {
    stroke = null;
    ctx.layer.clear();
    ctx.engine.cancelGesture();
    ctx.redraw();
  },
};
