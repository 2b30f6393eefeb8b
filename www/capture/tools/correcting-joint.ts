// §4.1, last paragraph: a tracked joint dragged to where it really is; on release that frame
// becomes the reference and tracking goes on from it.
import type { CaptureState } from "./state";

export function correctingJoint(j: number): CaptureState {
  return {
    move(p, ctx) {
      const { track, frame } = ctx.doc;
      if (!track?.frames[frame]) return;
      const joints = track.frames[frame].joints.map((q) => [...q] as [number, number]);
      joints[j] = [p.x, p.y];
      track.frames[frame] = { ...track.frames[frame], joints };
    },
    up(_p, ctx) {
      const { track, frame } = ctx.doc;
      if (track?.frames[frame]) ctx.retrack(frame, track.frames[frame].joints);
    },
  };
}
