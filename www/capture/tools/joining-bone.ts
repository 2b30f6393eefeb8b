// §4.1 Joining two joints with a bone: Shift-dragged from one rectangle and let go on another;
// a bone that is there already, or from a rectangle to itself, is not added.
import { rectAt } from "../rects";
import type { CapturePointer, CaptureState } from "./state";

export function joiningBone(from: number, start: CapturePointer): CaptureState {
  const d = { kind: "bone" as const, from, x: start.x, y: start.y };
  return {
    move(p) {
      [d.x, d.y] = [p.x, p.y];
    },
    up(p, ctx) {
      const bones = ctx.doc.bones;
      const to = rectAt(ctx.doc.rects, p.x, p.y);
      const exists = bones.some(([a, b]) => (a === from && b === to) || (a === to && b === from));
      if (to >= 0 && to !== from && !exists) bones.push([from, to]);
    },
    preview: () => d,
  };
}
