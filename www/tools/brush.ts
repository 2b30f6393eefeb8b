// Fixing the mask by hand (§3.1): the brush adds to the character and the eraser takes from it,
// as wide as the Brush size slider says on screen. Each stroke is one undo step; the mesh is
// rebuilt off the page's thread, and the stroke stays drawn until its mesh is in.
import type { Pointer, Tool, ToolContext } from "./tool";

interface Stroke {
  add: boolean;
  /** In image pixels. */
  radius: number;
  points: [number, number][];
}

/** The stroke being drawn, and those drawn but not yet meshed. */
let current: Stroke | null = null;
const waiting: Stroke[] = [];

function show(ctx: ToolContext): void {
  const all = current ? [...waiting, current] : waiting;
  if (all.length === 0) ctx.layer.clear();
  else ctx.layer.brush(all);
}

function maskBrush(add: boolean): Tool {
  return {
    id: add ? "brush" : "eraser",
    label: add ? "Add to mask" : "Erase mask",
    key: add ? "m" : "e",
    mode: "rig",
    hint: () =>
      add
        ? "Paint over what belongs to the character (a detached arm, a gap in the outline); the mesh follows. Eraser: E."
        : "Paint over what is not the character (a piece of table, a shadow); the mesh follows. Brush: M.",
    down(p: Pointer, ctx: ToolContext) {
      const radius = Math.max(0.5, ctx.store.state.brushRadius * ctx.imagePxPerCssPx());
      current = { add, radius, points: [p.image] };
      show(ctx);
    },
    move(p, ctx) {
      if (!current) return;
      const last = current.points[current.points.length - 1];
      // Points closer than a fifth of the radius add nothing to the painted shape.
      if (Math.hypot(p.image[0] - last[0], p.image[1] - last[1]) < current.radius / 5) return;
      current.points.push(p.image);
      show(ctx);
    },
    up(p, ctx) {
      const done = current;
      current = null;
      if (!done) return;
      done.points.push(p.image);
      waiting.push(done);
      show(ctx);
      ctx.paintMask(done.add, done.radius, done.points, () => {
        waiting.splice(waiting.indexOf(done), 1);
        show(ctx);
      });
    },
    cancel(ctx) {
      current = null;
      show(ctx);
    },
  };
}

export const brushTool = maskBrush(true);
export const eraserTool = maskBrush(false);
