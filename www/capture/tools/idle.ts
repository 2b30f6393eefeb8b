// §4.1 Nothing under way: a press picks the gesture. On a tracked sequence it grabs the nearest
// tracked joint (a correction); while marking, it grabs a rectangle's corner (resize), Shift
// on a rectangle starts a bone, inside one moves it, and anywhere else draws a new one.
import { cornerAt, rectAt } from "../rects";
import { correctingJoint } from "./correcting-joint";
import { drawingRect } from "./drawing-rect";
import { joiningBone } from "./joining-bone";
import { movingRect } from "./moving-rect";
import { resizingRect } from "./resizing-rect";
import type { CaptureState } from "./state";

/** A tracked joint is grabbed within this many screen pixels; a corner handle within these. */
const JOINT_REACH_PX = 12;
const HANDLE_PX = 8;

export const idle: CaptureState = {
  down(p, ctx) {
    const doc = ctx.doc;
    const t = doc.track?.frames[doc.frame];
    if (t) {
      let best = -1;
      let bestD = JOINT_REACH_PX / ctx.scale();
      t.joints.forEach(([jx, jy], j) => {
        const d = Math.hypot(jx - p.x, jy - p.y);
        if (d <= bestD) [best, bestD] = [j, d];
      });
      return best < 0 ? null : correctingJoint(best);
    }
    if (doc.track) return null;
    const corner = cornerAt(doc.rects, p.x, p.y, HANDLE_PX / ctx.scale());
    const inside = rectAt(doc.rects, p.x, p.y);
    if (corner >= 0) {
      doc.selected = corner;
      return resizingRect(corner);
    }
    if (inside >= 0 && p.shift) return joiningBone(inside, p);
    if (inside >= 0) {
      doc.selected = inside;
      return movingRect(inside, p, doc);
    }
    // Rectangles are marked on the first frame.
    if (doc.frame !== 0) ctx.show(0);
    doc.selected = -1;
    return drawingRect(p);
  },
};
