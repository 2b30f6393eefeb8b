// §4.1 What the capture's pointer states share: the capture being marked (its rectangles, bones
// and track, the frame on screen), what a state may ask of the panel, and the state interface
// itself. Each gesture is one state in its own file; `idle` decides which one a press starts.
import type { Track } from "../../api/Track";
import type { Preview } from "../draw";
import type { Bone, Rect } from "../rects";

/** The capture as the user marks it: what the panel draws and the states change. */
export interface CaptureDoc {
  rects: Rect[];
  bones: Bone[];
  track: Track | null;
  /** The frame on screen. */
  frame: number;
  /** The selected rectangle, or −1. */
  selected: number;
}

/** A press, a move or a release, in picture pixels (clamped to the picture but on a press). */
export interface CapturePointer {
  x: number;
  y: number;
  shift: boolean;
}

export interface CaptureContext {
  doc: CaptureDoc;
  /** Screen pixels per picture pixel: handles and a click's rectangle are sized on screen. */
  scale(): number;
  /** Shows frame `f`. */
  show(f: number): void;
  /** Says one line in the capture's hint. */
  say(text: string): void;
  /** The joints of frame `from` were corrected: track again from there. */
  retrack(from: number, joints: [number, number][]): void;
}

export interface CaptureState {
  /** A press; the state to go on in (`null` for a press that starts nothing). */
  down?(p: CapturePointer, ctx: CaptureContext): CaptureState | null;
  move?(p: CapturePointer, ctx: CaptureContext): void;
  /** The release: back to idle after it. */
  up?(p: CapturePointer, ctx: CaptureContext): void;
  /** What the gesture under way shows over the picture. */
  preview?(): Preview;
}
