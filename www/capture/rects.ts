// §4.1 The joint rectangles marked on a captured sequence's first frame: finding the one under the
// pointer or its resize corner, removing one with its bones, and placing one per joint of a rig
// fitted onto the figure.

export interface Rect {
  x: number;
  y: number;
  w: number;
  h: number;
}
export type Bone = [number, number];

/** The topmost rectangle containing (x, y), or −1. */
export function rectAt(rects: Rect[], x: number, y: number): number {
  for (let k = rects.length - 1; k >= 0; k--) {
    const r = rects[k];
    if (Math.abs(x - r.x) <= r.w / 2 && Math.abs(y - r.y) <= r.h / 2) return k;
  }
  return -1;
}

/** The topmost rectangle whose bottom-right corner is within `reach` of (x, y), or −1. */
export function cornerAt(rects: Rect[], x: number, y: number, reach: number): number {
  for (let k = rects.length - 1; k >= 0; k--) {
    const r = rects[k];
    if (Math.hypot(x - (r.x + r.w / 2), y - (r.y + r.h / 2)) <= reach) return k;
  }
  return -1;
}

/** The rectangles and bones without rectangle `k` (its bones go too; later ones renumbered). */
export function withoutRect(rects: Rect[], bones: Bone[], k: number): { rects: Rect[]; bones: Bone[] } {
  return {
    rects: rects.filter((_, i) => i !== k),
    bones: bones
      .filter(([a, b]) => a !== k && b !== k)
      .map(([a, b]) => [a > k ? a - 1 : a, b > k ? b - 1 : b] as Bone),
  };
}

/** One square per rig joint: the rig's rest joints carried from `own` (the box around the
 * character the rig was made on, [x0, y0, x1, y1]; the joints' own box if empty) into `box` (the
 * figure in the first frame), scaled alike on both axes and centred, kept inside a `w`×`h`
 * picture. Boxes around silhouettes, not around joints: a rig's joints sit inside its character
 * (a hand joint short of the fingertips) as the figure's sit inside the figure. */
export function rectsFromRig(
  joints: [number, number][],
  own: number[],
  box: number[],
  [w, h]: [number, number],
): Rect[] {
  const [x0, y0, x1, y1] = box.length === 4 ? box : [0, 0, w - 1, h - 1];
  const xs = joints.map((j) => j[0]);
  const ys = joints.map((j) => j[1]);
  const [rx0, ry0, rx1, ry1] =
    own.length === 4 ? own : [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
  const s = Math.min((x1 - x0) / Math.max(1, rx1 - rx0), (y1 - y0) / Math.max(1, ry1 - ry0));
  const side = Math.max(7, Math.min(21, Math.round(Math.min(w, h) / 16)));
  const clamp = (v: number, hi: number) => Math.round(Math.min(Math.max(v, side / 2), hi - side / 2));
  return joints.map(([x, y]) => ({
    x: clamp((x0 + x1) / 2 + (x - (rx0 + rx1) / 2) * s, w),
    y: clamp((y0 + y1) / 2 + (y - (ry0 + ry1) / 2) * s, h),
    w: side,
    h: side,
  }));
}
