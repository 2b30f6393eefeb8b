// Rigging: click to place a joint (it snaps to a suggested joint — the red and blue dots of the
// curve skeleton — or a mesh vertex), drag a joint to move it, Alt-click or Delete to remove it.
import { distance, type Pointer, type Tool, type ToolContext } from "./tool";

let grabbed = -1;
let start: [number, number] = [0, 0];
let moved = false;

export const jointTool: Tool = {
  id: "joint",
  label: "Joint",
  key: "j",
  mode: "rig",
  hint: (ctx) =>
    (ctx.store.state.summary?.joints ?? 0) === 0
      ? "Click on the red and blue dots (the suggested joints) to place joints, or press Auto rig."
      : "Click to add a joint, drag one to move it, Alt-click or Delete removes it. Then join them with Bone (B).",
  down(p: Pointer, ctx: ToolContext) {
    const r = ctx.pickRadius();
    const j = ctx.engine.jointAt(p.image[0], p.image[1], r);
    if (j >= 0 && p.alt) {
      ctx.engine.deleteJoint(j);
      ctx.changed();
      return;
    }
    if (j >= 0) {
      grabbed = j;
      start = p.image;
      moved = false;
      ctx.engine.select(j);
      ctx.redraw();
      return;
    }
    const added = ctx.engine.addJoint(p.image[0], p.image[1], r);
    ctx.engine.select(added);
    ctx.changed();
  },
  move(p, ctx) {
    if (grabbed < 0) return;
    if (!moved && distance(p.image, start) < ctx.pickRadius() * 0.2) return;
    moved = true;
    ctx.engine.dragRestJoint(grabbed, p.image[0], p.image[1], ctx.pickRadius());
    ctx.redraw();
  },
  up(_p, ctx) {
    if (grabbed >= 0 && moved) {
      ctx.engine.commitRigDrag();
      ctx.changed();
    }
    grabbed = -1;
  },
  cancel(ctx) {
    grabbed = -1;
    ctx.engine.cancelGesture();
    ctx.redraw();
  },
};
