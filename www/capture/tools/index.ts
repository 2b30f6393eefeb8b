// §4.1 The capture's pointer tool: one state at a time, idle until a press starts a gesture,
// back to idle on release or cancel. The panel forwards pointer events and draws what the state
// previews; the states change the capture and say what happened.
import type { Preview } from "../draw";
import { idle } from "./idle";
import type { CaptureContext, CapturePointer, CaptureState } from "./state";

export type { CaptureContext, CaptureDoc, CapturePointer } from "./state";

export class CaptureTool {
  private state: CaptureState = idle;

  /** Whether a gesture is under way. */
  busy(): boolean {
    return this.state !== idle;
  }

  /** A press: whether it started a gesture (the panel then captures the pointer). */
  down(p: CapturePointer, ctx: CaptureContext): boolean {
    this.state = idle.down?.(p, ctx) ?? idle;
    return this.busy();
  }

  move(p: CapturePointer, ctx: CaptureContext): void {
    this.state.move?.(p, ctx);
  }

  up(p: CapturePointer, ctx: CaptureContext): void {
    const s = this.state;
    this.state = idle;
    s.up?.(p, ctx);
  }

  /** The gesture is dropped (Escape, a lost pointer, another sequence opened). */
  cancel(): void {
    this.state = idle;
  }

  preview(): Preview {
    return this.state.preview?.() ?? null;
  }
}
