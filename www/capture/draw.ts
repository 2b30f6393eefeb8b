// §4.1 Drawing a captured frame: the picture fitted into the canvas, the first frame's curve
// skeleton as a guide, the joint rectangles and bones being marked (with the gesture under way),
// or the tracked skeleton with each joint coloured by confidence; and the strip of frames under
// the slider, red where a joint is unsure.
import type { Bone, Rect } from "./rects";

export interface TrackedFrame {
  joints: [number, number][];
  confidence: number[];
}

/** A joint this sure or less is unsure. */
export const UNSURE = 0.35;

export interface Fit {
  scale: number;
  ox: number;
  oy: number;
}

/** The picture (`w`×`h`) centred in a `cw`×`ch` canvas with a small margin. */
export function fitPicture(cw: number, ch: number, w: number, h: number): Fit {
  const scale = Math.min(cw / w, ch / h) * 0.96;
  return { scale, ox: (cw - w * scale) / 2, oy: (ch - h * scale) / 2 };
}

export type Preview = { kind: "draw"; x0: number; y0: number; x1: number; y1: number } | { kind: "bone"; from: number; x: number; y: number } | null;

export interface Scene {
  picture: HTMLCanvasElement | null;
  size: [number, number];
  /** Guide polylines as x, y pairs with NaN between lines (empty for none). */
  guide: number[];
  /** The tracked joints at this frame, or null to show the rectangles. */
  tracked: TrackedFrame | null;
  rects: Rect[] | null;
  bones: Bone[];
  selected: number;
  preview: Preview;
}

function line(g: CanvasRenderingContext2D, a: [number, number], b: [number, number]): void {
  g.beginPath();
  g.moveTo(a[0], a[1]);
  g.lineTo(b[0], b[1]);
  g.stroke();
}

export function drawScene(canvas: HTMLCanvasElement, s: Scene): void {
  const dpr = window.devicePixelRatio || 1;
  canvas.width = Math.max(1, Math.round(canvas.clientWidth * dpr));
  canvas.height = Math.max(1, Math.round(canvas.clientHeight * dpr));
  const g = canvas.getContext("2d");
  if (!g) return;
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, canvas.clientWidth, canvas.clientHeight);
  const [w, h] = s.size;
  const { scale, ox, oy } = fitPicture(canvas.clientWidth, canvas.clientHeight, w, h);
  if (s.picture) {
    g.imageSmoothingEnabled = scale < 1;
    g.drawImage(s.picture, ox, oy, w * scale, h * scale);
  }
  const at = (x: number, y: number): [number, number] => [ox + x * scale, oy + y * scale];
  if (s.guide.length > 0) {
    g.strokeStyle = "rgba(20, 160, 70, 0.9)";
    g.lineWidth = 2;
    g.beginPath();
    let pen = false;
    for (let i = 0; i + 1 < s.guide.length; i += 2) {
      if (Number.isNaN(s.guide[i])) {
        pen = false;
        continue;
      }
      const [x, y] = at(s.guide[i], s.guide[i + 1]);
      if (pen) g.lineTo(x, y);
      else g.moveTo(x, y);
      pen = true;
    }
    g.stroke();
  }
  const t = s.tracked;
  if (t) {
    g.strokeStyle = "rgba(30, 40, 60, 0.85)";
    g.lineWidth = 3;
    for (const [a, b] of s.bones) {
      const [p, q] = [t.joints[a], t.joints[b]];
      if (p && q) line(g, at(p[0], p[1]), at(q[0], q[1]));
    }
    t.joints.forEach(([x, y], j) => {
      const c = t.confidence[j] ?? 1;
      g.fillStyle = `hsl(${Math.round(120 * c)}, 85%, 45%)`;
      g.beginPath();
      g.arc(...at(x, y), 6, 0, Math.PI * 2);
      g.fill();
      g.strokeStyle = c <= UNSURE ? "#d0021b" : "#fff";
      g.lineWidth = 2;
      g.stroke();
    });
    return;
  }
  const rects = s.rects ?? [];
  g.strokeStyle = "rgba(30, 40, 60, 0.8)";
  g.lineWidth = 2;
  for (const [a, b] of s.bones) line(g, at(rects[a].x, rects[a].y), at(rects[b].x, rects[b].y));
  rects.forEach((r, k) => {
    const [x, y] = at(r.x - r.w / 2, r.y - r.h / 2);
    g.strokeStyle = k === s.selected ? "#e8590c" : "#1c7ed6";
    g.lineWidth = k === s.selected ? 3 : 2;
    g.strokeRect(x, y, r.w * scale, r.h * scale);
    // The resize handle, and the joint's number.
    g.fillStyle = g.strokeStyle;
    g.fillRect(x + r.w * scale - 4, y + r.h * scale - 4, 8, 8);
    g.font = "12px system-ui, sans-serif";
    g.fillText(String(k + 1), x + 2, y - 3);
  });
  const p = s.preview;
  g.setLineDash([4, 3]);
  if (p?.kind === "draw") {
    const [x0, y0] = at(p.x0, p.y0);
    const [x1, y1] = at(p.x1, p.y1);
    g.strokeStyle = "#1c7ed6";
    g.strokeRect(Math.min(x0, x1), Math.min(y0, y1), Math.abs(x1 - x0), Math.abs(y1 - y0));
  } else if (p?.kind === "bone" && rects[p.from]) {
    line(g, at(rects[p.from].x, rects[p.from].y), at(p.x, p.y));
  }
  g.setLineDash([]);
}

/** The strip: a cell per frame, grey before it is tracked, red where a joint is unsure, green
 * otherwise, with the current frame marked. Returns the unsure frames. */
export function drawStrip(strip: HTMLCanvasElement, frames: (TrackedFrame | undefined)[], current: number): number[] {
  const n = frames.length;
  strip.width = Math.max(1, strip.clientWidth);
  const g = strip.getContext("2d");
  const unsure: number[] = [];
  if (!g || n === 0) return unsure;
  g.clearRect(0, 0, strip.width, strip.height);
  const cell = strip.width / n;
  frames.forEach((t, f) => {
    const least = t ? Math.min(...t.confidence) : 1;
    if (t && least <= UNSURE) unsure.push(f);
    g.fillStyle = !t ? "#d9dce3" : least <= UNSURE ? "#d0021b" : "#8fd19e";
    g.fillRect(f * cell, 2, Math.max(1, cell - 1), strip.height - 2);
  });
  g.fillStyle = "#1c2333";
  g.fillRect(current * cell, 0, Math.max(2, cell - 1), 2);
  return unsure;
}
