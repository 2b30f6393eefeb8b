// §4.1 Moving a joint's rectangle: it keeps the offset from the pointer it was grabbed at.
import type { CaptureDoc, CapturePointer, CaptureState } from "./state";

export function movingRect(k: number, start: CapturePointer, doc: CaptureDoc): CaptureState {
  const dx = doc.rects[k].x - start.x;
  const dy = doc.rects[k].y - start.y;
  return {
    move(p, ctx) {
      const r = ctx.doc.rects[k];
      [r.x, r.y] = [Math.round(p.x + dx), Math.round(p.y + dy)];
    },
  };
}
