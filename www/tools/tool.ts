// What every pointer tool is: a mode (rig or pose), a key, a hint, and down/move/up handlers that
// turn pointer events (already in image pixels) into calls on the engine.
import type { Engine, MaskMode } from "../engine";
import type { Store, ToolId } from "../store";
import type { SketchLayer } from "../sketch-layer";

export interface Pointer {
  /** Where the pointer is, in image pixels. */
  image: [number, number];
  shift: boolean;
  alt: boolean;
}

export interface ToolContext {
  engine: Engine;
  store: Store;
  layer: SketchLayer;
  /** The document changed: refresh what the panels show and redraw. */
  changed(): void;
  /** Only the picture on screen changed (a preview): redraw and refresh the live readouts. */
  redraw(): void;
  /** Shows an error from a failed call. */
  fail(e: unknown): void;
  /** A pick radius of about 14 CSS pixels, in image pixels. */
  pickRadius(): number;
  /** Image pixels per CSS pixel at the current zoom. */
  imagePxPerCssPx(): number;
  /** Keys out a background colour, re-meshing off the page's thread. */
  setMask(mode: MaskMode): void;
  /** Paints a stroke over the mask (adding or erasing), re-meshing off the page's thread;
   * `settled` is called once it is in or refused. */
  paintMask(add: boolean, radius: number, points: [number, number][], settled: () => void): void;
}

export interface Tool {
  id: ToolId;
  label: string;
  key: string;
  mode: "rig" | "pose";
  /** One line: what the tool does and what to try next. */
  hint(ctx: ToolContext): string;
  down(p: Pointer, ctx: ToolContext): void;
  move(p: Pointer, ctx: ToolContext): void;
  up(p: Pointer, ctx: ToolContext): void;
  /** The gesture was interrupted (Escape, lost capture). */
  cancel(ctx: ToolContext): void;
}

export function distance(a: [number, number], b: [number, number]): number {
  return Math.hypot(a[0] - b[0], a[1] - b[1]);
}
