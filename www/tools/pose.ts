// Posing: drag any joint. What hangs from it comes along, so its bone turns and stretches (squash
// and stretch); Shift keeps the bone's length. Stage 1 follows the pointer every frame; Stage 2
// refines on release (and live while dragging when it is fast enough for the mesh).
import type { Pointer, Tool, ToolContext } from "./tool";

let grabbed = -1;

export const poseTool: Tool = {
  id: "pose",
  label: "Pose",
  key: "p",
  mode: "pose",
  hint: () => "Drag a joint to pose: its bone turns and stretches, Shift keeps the length. Or sketch a limb with Sketch (S).",
  down(p: Pointer, ctx: ToolContext) {
    const j = ctx.engine.jointAt(p.image[0], p.image[1], ctx.pickRadius());
    if (j < 0) {
      ctx.store.set({ hint: "Grab a joint: the white dots on the yellow bones." });
      return;
    }
    grabbed = j;
    ctx.engine.beginPose();
    ctx.engine.select(j);
  },
  move(p, ctx) {
    if (grabbed < 0) return;
    ctx.engine.dragJoint(grabbed, p.image[0], p.image[1], p.shift);
    ctx.redraw();
  },
  up(_p, ctx) {
    if (grabbed < 0) return;
    grabbed = -1;
    ctx.engine.select(-1);
    ctx.engine.commitPose("drag");
    ctx.changed();
  },
  cancel(ctx) {
    grabbed = -1;
    ctx.engine.cancelGesture();
    ctx.redraw();
  },
};
