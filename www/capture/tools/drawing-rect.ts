// §4.1 Drawing a joint's rectangle: dragged from corner to corner, or a click for a square of
// a fixed size on screen.
import type { CapturePointer, CaptureState } from "./state";

/** The side of the square a click (without a drag) makes, in screen pixels. */
const CLICK_RECT = 15;

export function drawingRect(start: CapturePointer): CaptureState {
  const d = { kind: "draw" as const, x0: start.x, y0: start.y, x1: start.x, y1: start.y };
  return {
    move(p) {
      [d.x1, d.y1] = [p.x, p.y];
    },
    up(_p, ctx) {
      const scale = ctx.scale();
      const doc = ctx.doc;
      if (Math.hypot(d.x1 - d.x0, d.y1 - d.y0) * scale < 4) {
        const side = Math.max(5, Math.round(CLICK_RECT / Math.max(scale, 1e-3)));
        doc.rects.push({ x: Math.round(d.x0), y: Math.round(d.y0), w: side, h: side });
      } else {
        doc.rects.push({
          x: Math.round((d.x0 + d.x1) / 2),
          y: Math.round((d.y0 + d.y1) / 2),
          w: Math.max(5, Math.round(Math.abs(d.x1 - d.x0))),
          h: Math.max(5, Math.round(Math.abs(d.y1 - d.y0))),
        });
      }
      doc.selected = doc.rects.length - 1;
      ctx.say(`Joint ${doc.rects.length} marked. Shift-drag between rectangles to join them with bones; Delete removes the selected one.`);
    },
    preview: () => d,
  };
}
