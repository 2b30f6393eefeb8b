// A 2D canvas over the GPU canvas for what a gesture draws before it is committed: the stroke
// being sketched, the curve being drawn, the bone being dragged out. It maps image pixels to the
// screen the way the renderer does, by asking the engine.
import type { Engine, Part } from "./engine";

export class SketchLayer {
  private ctx: CanvasRenderingContext2D | null;

  constructor(
    private readonly canvas: HTMLCanvasElement,
    private readonly engine: () => Engine | null,
  ) {
    this.ctx = canvas.getContext("2d");
    canvas.hidden = true;
  }

  resize(width: number, height: number): void {
    this.canvas.width = width;
    this.canvas.height = height;
  }

  private toScreen(p: [number, number]): [number, number] {
    const e = this.engine();
    if (!e) return p;
    const origin = e.toImage(0, 0);
    const k = e.imagePxPerDevicePx();
    return [(p[0] - origin[0]) / k, (p[1] - origin[1]) / k];
  }

  /** Clears and hides the layer: an empty layer over the canvas still costs compositing. */
  clear(): void {
    this.ctx?.clearRect(0, 0, this.canvas.width, this.canvas.height);
    this.canvas.hidden = true;
  }

  stroke(points: [number, number][]): void {
    const c = this.ctx;
    if (!c || points.length === 0) return;
    this.ctx?.clearRect(0, 0, this.canvas.width, this.canvas.height);
    this.canvas.hidden = false;
    c.lineWidth = 3 * (window.devicePixelRatio || 1);
    c.lineCap = "round";
    c.lineJoin = "round";
    c.strokeStyle = "rgba(230, 40, 140, 0.85)";
    c.beginPath();
    points.forEach((p, i) => {
      const [x, y] = this.toScreen(p);
      if (i === 0) c.moveTo(x, y);
      else c.lineTo(x, y);
    });
    c.stroke();
  }

  /** Brush strokes as painted: round, as wide as the brush, green where they add to the mask
   * and red where they erase. Radii are in image pixels. */
  brush(strokes: { add: boolean; radius: number; points: [number, number][] }[]): void {
    const c = this.ctx;
    const e = this.engine();
    if (!c || !e) return;
    c.clearRect(0, 0, this.canvas.width, this.canvas.height);
    this.canvas.hidden = false;
    const k = e.imagePxPerDevicePx();
    c.lineCap = "round";
    c.lineJoin = "round";
    for (const s of strokes) {
      c.lineWidth = (2 * s.radius) / k;
      c.strokeStyle = s.add ? "rgba(40, 180, 90, 0.55)" : "rgba(220, 50, 50, 0.55)";
      c.beginPath();
      // One point is a dab: a zero-length line with round caps.
      [...s.points, s.points[s.points.length - 1]].forEach((p, i) => {
        const [x, y] = this.toScreen(p);
        if (i === 0) c.moveTo(x, y);
        else c.lineTo(x, y);
      });
      c.stroke();
    }
  }

  /** The rig's parts named on their chains, the chosen chain drawn over in the stroke colour.
   * `joints` are the joints as shown, in image pixels. */
  parts(parts: Part[], joints: [number, number][], chosen: number[] | null, names: Record<string, string>): void {
    const c = this.ctx;
    if (!c) return;
    c.clearRect(0, 0, this.canvas.width, this.canvas.height);
    this.canvas.hidden = false;
    const dpr = window.devicePixelRatio || 1;
    if (chosen) {
      c.lineWidth = 6 * dpr;
      c.lineCap = "round";
      c.lineJoin = "round";
      c.strokeStyle = "rgba(230, 40, 140, 0.7)";
      c.beginPath();
      chosen.forEach((j, i) => {
        const [x, y] = this.toScreen(joints[j] ?? [0, 0]);
        if (i === 0) c.moveTo(x, y);
        else c.lineTo(x, y);
      });
      c.stroke();
    }
    c.font = `${12 * dpr}px system-ui, sans-serif`;
    c.textAlign = "center";
    c.textBaseline = "middle";
    c.lineWidth = 3 * dpr;
    c.strokeStyle = "rgba(255, 255, 255, 0.9)";
    for (const p of parts) {
      const [x, y] = this.toScreen(p.at);
      const text = p.role ? names[p.role] : "(no part)";
      c.fillStyle = p.role ? "rgb(20, 40, 120)" : "rgb(150, 40, 40)";
      c.strokeText(text, x, y);
      c.fillText(text, x, y);
    }
  }

  line(a: [number, number], b: [number, number]): void {
    this.stroke([a, b]);
  }
}
