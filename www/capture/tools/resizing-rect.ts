// §4.1 Resizing a joint's rectangle by its corner, about its centre (the joint stays put).
import type { CaptureState } from "./state";

export function resizingRect(k: number): CaptureState {
  return {
    move(p, ctx) {
      const r = ctx.doc.rects[k];
      r.w = Math.max(5, Math.round(2 * Math.abs(p.x - r.x)));
      r.h = Math.max(5, Math.round(2 * Math.abs(p.y - r.y)));
    },
  };
}
