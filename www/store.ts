// UI state — mode, tool, view toggles, camera, message, hint — in one small store. The document's
// state (picture, rig, pose, undo) lives in Rust; panels read its summary from here after every
// change, so they never keep copies of their own.
import type { ModelStats, Summary, ViewOptions } from "./engine";

export type ToolId = "joint" | "bone" | "parts" | "pose" | "sketch" | "depth" | "curve" | "drag" | "eyedropper" | "brush" | "eraser";

export interface UiState {
  tool: ToolId;
  view: ViewOptions;
  /** Zoom about the canvas centre, and pan in device pixels. */
  zoom: number;
  pan: [number, number];
  /** Falloff radius of the point-drag tool, in image pixels. */
  dragRadius: number;
  /** Radius of the mask brush and eraser, in CSS pixels on screen. */
  brushRadius: number;
  /** What the model worker is doing ("Opening photo.jpg…"), or null when it is idle. */
  busy: string | null;
  /** What the current tool does and what to try next. */
  hint: string;
  /** An error or notice for the user; null hides it. */
  message: string | null;
  summary: Summary | null;
  stats: ModelStats | null;
  /** Name of what is open ("Sample character" or the file name). */
  label: string;
  backend: string;
}

type Listener = (s: UiState) => void;

export class Store {
  private listeners: Listener[] = [];
  constructor(public state: UiState) {}

  set(patch: Partial<UiState>): void {
    this.state = { ...this.state, ...patch };
    for (const l of this.listeners) l(this.state);
  }

  subscribe(l: Listener): void {
    this.listeners.push(l);
    l(this.state);
  }
}

export const defaultView: ViewOptions = {
  texture: true,
  wireframe: false,
  silhouette: true,
  skeleton: true,
  backdrop: false,
  regions: false,
  needles: false,
  rig: true,
};
