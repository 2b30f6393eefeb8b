// Pointer input like a drawing tool: pointer events with capture (mouse, pen, touch), coalesced
// events for smooth strokes, wheel and pinch zoom, pan with Space-drag, the middle button or two
// fingers. Positions reach the tools in image pixels.
import type { Engine } from "./engine";
import type { Store } from "./store";
import { tool } from "./tools";
import type { Pointer, ToolContext } from "./tools/tool";

export class Input {
  private spaceDown = false;
  private panning: { x: number; y: number } | null = null;
  private touches = new Map<number, { x: number; y: number }>();
  private pinch: { d: number; zoom: number } | null = null;
  private active: number | null = null;

  constructor(
    private readonly stage: HTMLElement,
    private readonly store: Store,
    private readonly engine: () => Engine | null,
    private readonly ctx: () => ToolContext | null,
    private readonly camera: () => void,
  ) {
    stage.addEventListener("pointerdown", (e) => this.down(e));
    stage.addEventListener("pointermove", (e) => this.move(e));
    stage.addEventListener("pointerup", (e) => this.up(e));
    stage.addEventListener("pointercancel", (e) => this.cancel(e));
    stage.addEventListener("lostpointercapture", (e) => this.cancel(e));
    stage.addEventListener("wheel", (e) => this.wheel(e), { passive: false });
    stage.addEventListener("contextmenu", (e) => e.preventDefault());
    window.addEventListener("keydown", (e) => {
      if (e.code === "Space" && !(e.target instanceof HTMLInputElement)) {
        this.spaceDown = true;
        stage.classList.add("pan-ready");
        e.preventDefault();
      }
    });
    window.addEventListener("keyup", (e) => {
      if (e.code === "Space") {
        this.spaceDown = false;
        stage.classList.remove("pan-ready");
      }
    });
  }

  /** Device pixels on the canvas for a pointer event. */
  private device(e: { clientX: number; clientY: number }): [number, number] {
    const r = this.stage.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    return [(e.clientX - r.left) * dpr, (e.clientY - r.top) * dpr];
  }

  private pointer(e: PointerEvent): Pointer | null {
    const engine = this.engine();
    if (!engine || engine.isBroken) return null;
    const [x, y] = this.device(e);
    try {
      return { image: engine.toImage(x, y), shift: e.shiftKey, alt: e.altKey };
    } catch {
      return null;
    }
  }

  private run(f: (ctx: ToolContext) => void): void {
    const ctx = this.ctx();
    if (!ctx) return;
    try {
      f(ctx);
    } catch (e) {
      ctx.fail(e);
    }
  }

  private down(e: PointerEvent): void {
    if (e.pointerType === "touch") this.touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
    this.stage.setPointerCapture(e.pointerId);
    if (this.touches.size === 2) {
      // A second finger: the first one's gesture becomes a pinch.
      this.cancelActive();
      const [a, b] = [...this.touches.values()];
      this.pinch = { d: Math.hypot(a.x - b.x, a.y - b.y), zoom: this.store.state.zoom };
      this.panning = { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 };
      return;
    }
    if (this.spaceDown || e.button === 1) {
      this.panning = { x: e.clientX, y: e.clientY };
      return;
    }
    if (e.button !== 0 || this.active !== null) return;
    const p = this.pointer(e);
    if (!p) return;
    this.active = e.pointerId;
    this.run((ctx) => tool(this.store.state.tool).down(p, ctx));
  }

  private move(e: PointerEvent): void {
    if (e.pointerType === "touch" && this.touches.has(e.pointerId)) {
      this.touches.set(e.pointerId, { x: e.clientX, y: e.clientY });
    }
    if (this.pinch && this.touches.size === 2 && this.panning) {
      const [a, b] = [...this.touches.values()];
      const mid = { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2 };
      this.panBy(mid.x - this.panning.x, mid.y - this.panning.y);
      this.panning = mid;
      const d = Math.hypot(a.x - b.x, a.y - b.y);
      this.zoomAt(this.device({ clientX: mid.x, clientY: mid.y }), (this.pinch.zoom * d) / Math.max(1, this.pinch.d));
      return;
    }
    if (this.panning) {
      this.panBy(e.clientX - this.panning.x, e.clientY - this.panning.y);
      this.panning = { x: e.clientX, y: e.clientY };
      return;
    }
    if (this.active !== e.pointerId) return;
    // Every sample since the last event, so fast strokes stay smooth.
    const events = typeof e.getCoalescedEvents === "function" ? e.getCoalescedEvents() : [];
    const t = tool(this.store.state.tool);
    const samples = events.length > 0 ? events : [e];
    if (t.id === "sketch" || t.id === "curve" || t.id === "bone") {
      for (const s of samples) {
        const p = this.pointer(s);
        if (p) this.run((ctx) => t.move(p, ctx));
      }
    } else {
      // Drags only need where the pointer is now: one solve per event.
      const p = this.pointer(e);
      if (p) this.run((ctx) => t.move(p, ctx));
    }
  }

  private up(e: PointerEvent): void {
    this.touches.delete(e.pointerId);
    if (this.touches.size < 2) this.pinch = null;
    if (this.panning && this.active === null) {
      if (this.touches.size === 0) this.panning = null;
      return;
    }
    if (this.active !== e.pointerId) return;
    this.active = null;
    const p = this.pointer(e);
    if (p) this.run((ctx) => tool(this.store.state.tool).up(p, ctx));
  }

  private cancel(e: PointerEvent): void {
    this.touches.delete(e.pointerId);
    if (this.active === e.pointerId) this.cancelActive();
    if (this.touches.size === 0) {
      this.panning = null;
      this.pinch = null;
    }
  }

  cancelActive(): void {
    if (this.active === null) return;
    this.active = null;
    this.run((ctx) => tool(this.store.state.tool).cancel(ctx));
  }

  private panBy(dx: number, dy: number): void {
    const dpr = window.devicePixelRatio || 1;
    const [px, py] = this.store.state.pan;
    this.store.set({ pan: [px + dx * dpr, py + dy * dpr] });
    this.camera();
  }

  /** Zooms so the image point under `at` (device pixels) stays under it. */
  zoomAt(at: [number, number], zoom: number): void {
    const engine = this.engine();
    if (!engine) return;
    const z = Math.min(64, Math.max(0.2, zoom));
    const img = engine.toImage(at[0], at[1]);
    this.store.set({ zoom: z });
    this.camera();
    const origin = engine.toImage(0, 0);
    const k = engine.imagePxPerDevicePx();
    const now: [number, number] = [(img[0] - origin[0]) / k, (img[1] - origin[1]) / k];
    const [px, py] = this.store.state.pan;
    this.store.set({ pan: [px + at[0] - now[0], py + at[1] - now[1]] });
    this.camera();
  }

  private wheel(e: WheelEvent): void {
    e.preventDefault();
    const factor = Math.exp(-e.deltaY * (e.deltaMode === 1 ? 0.05 : 0.0015));
    this.zoomAt(this.device(e), this.store.state.zoom * factor);
  }
}
