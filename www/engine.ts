// The one module of the page that talks to the wasm package (the capture worker loads its own). It owns the `App` handle (the document) and its
// `Viewport` (the GPU side), gives the rest of the page typed calls, and keeps the page alive:
// - a lost GPU device (driver reset, GPU process crash, a destroyed device) is noticed on every
//   frame and by a watchdog, and a lost WebGL2 context by its canvas's event; a new viewport is
//   attached — the same backend on the same canvas (a fresh one after a lost WebGL2 context,
//   which that canvas keeps), else WebGL2 on a fresh canvas — while the document is untouched;
// - the page starts on the WebGPU-only package where it can (`wasm.ts`); should it need WebGL2,
//   the document moves to the package that has it, as it is saved (the undo history stays
//   behind), and the view settings the page gave are given again;
// - a Rust panic is recorded by the wasm's own hook, which tells the engine at once: the handle is
//   marked broken, no call reaches it (or a capture sharing its instance) again, and the page is
//   told once so it can show its banner. A trap that is not a panic (a stack overflow) is taken
//   the same way.
import type { App, Capture } from "../pkg/skelanim.js";
import { choose, load, type Flavour, type Wasm } from "./wasm";
import type { MaskMode } from "./api/MaskMode";
import type { ModelParams } from "./api/ModelParams";
import type { ModelStats } from "./api/ModelStats";
import type { Follow } from "./api/Follow";
import type { Part } from "./api/Part";
import type { Role } from "./api/Role";
import type { Ease } from "./api/Ease";
import type { Summary } from "./api/Summary";
import type { Timings } from "./api/Timings";
import type { ViewOptions } from "./api/ViewOptions";
import type { Playback } from "./api/Playback";

export type { Ease, Follow, MaskMode, ModelParams, ModelStats, Part, Playback, Role, Summary, Timings, ViewOptions };

/** What an export makes. */
export type ExportKind = "gif" | "apng" | "sheet" | "frames" | "pixels";
/** The document's export settings (`export::settings::ExportSettings`). The Export panel reads
 * and writes every field by its name (its inputs' `data-setting`), so only the fields the panel
 * treats apart are spelled out here. */
export type ExportSettings = { [field: string]: unknown } & {
  width: number;
  height: number;
  transparent: boolean;
  colour: string;
  video: { format: "webm" | "mp4" };
};


export type Backend = "webgpu" | "webgl";
export type OpenedKind = "picture" | "rig" | "pose" | "keys" | "project";

/** The wasm timing page's functions, in the build `npm run bench` makes (the `bench` feature). */
export interface Timing {
  time_deform(size: number, density: number, runs: number, slender: boolean): unknown;
  time_model_build(size: number, density: number, runs: number): unknown;
  time_track(frames: number, mode: string, runs: number): unknown;
  time_bvh(frames: number, runs: number): unknown;
}

/** The wasm timing page's measurements (bench.html), loaded on their own. */
export async function timing(): Promise<Timing> {
  const t = (await load("full")) as unknown as Partial<Timing>;
  if (!t.time_deform || !t.time_model_build || !t.time_track || !t.time_bvh) {
    throw new Error("this build has no timing functions: make it with `bash scripts/build.sh bench`");
  }
  return t as Timing;
}

/** Thrown by every call once the handle has been given up after a panic. */
export class EngineBroken extends Error {
  constructor() {
    super("skelanim stopped after an internal error");
  }
}

function errorText(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

/** A canvas that has held a WebGPU context cannot be given a WebGL2 one: replace it. */
function freshCanvas(old: HTMLCanvasElement): HTMLCanvasElement {
  const c = document.createElement("canvas");
  c.id = old.id;
  c.className = old.className;
  c.width = old.width;
  c.height = old.height;
  c.setAttribute("aria-label", old.getAttribute("aria-label") ?? "");
  old.replaceWith(c);
  return c;
}

export interface EngineEvents {
  /** The handle panicked: show the banner; nothing more can be done without a reload. */
  broken(reason: string): void;
  /** The renderer was replaced after a lost device (the pointer is read off the stage, so a
   * replaced canvas needs nothing more); `moved`: the document went to the other package, and
   * its undo history starts again. */
  recovered(backend: string, reason: string, moved: boolean): void;
}

export class Engine {
  private broken = false;
  private recovering = false;
  private lostAt: number[] = [];
  /** Why the WebGL2 context went, once its canvas said so. */
  private glLost: string | null = null;
  backend = "";
  /** The last view settings given, which are not part of the document: given again after a move. */
  private settings = new Map<string, (app: App) => void>();

  private constructor(
    private wasm: Wasm,
    /** Which package `wasm` is: the workers load the same one. */
    public flavour: Flavour,
    private app: App,
    public canvas: HTMLCanvasElement,
    private readonly events: EngineEvents,
  ) {
    // The device can be lost while nothing is drawn: look now and then.
    window.setInterval(() => void this.checkDevice(), 1000);
  }

  static async start(canvas: HTMLCanvasElement, events: EngineEvents): Promise<Engine> {
    const flavour = await choose();
    const wasm = await load(flavour);
    let engine: Engine | null = null;
    // Called from inside the panicking call, before its trap: nothing here may call the wasm.
    wasm.on_panic((message: string) => engine?.markBroken(message));
    engine = new Engine(wasm, flavour, new wasm.App(), canvas, events);
    // `pkg/` is chosen where the browser gave no WebGPU adapter: asking again would fail as well
    // (or wait as long).
    await engine.attachViewport(flavour === "full");
    return engine;
  }

  /** A view setting: given now, and again to the document after a move. */
  private setting(name: string, f: (app: App) => void): void {
    this.guard(f);
    this.settings.set(name, f);
  }

  /** Moves the document to the package that draws with WebGL2, as a reload would bring it back
   * (its project state and picture); on failure the document stays where it was. */
  private async moveToFull(): Promise<void> {
    const wasm = await load("full");
    // From here on nothing waits, so no edit made meanwhile is left behind.
    const state = this.guard((app) => app.project_state());
    const picture = this.guard((app) => app.picture_file());
    wasm.on_panic((message: string) => this.markBroken(message));
    const app = new wasm.App();
    try {
      app.restore(state, picture);
      for (const f of this.settings.values()) f(app);
    } catch (e) {
      app.free();
      throw e;
    }
    const old = this.app;
    [this.wasm, this.flavour, this.app] = [wasm, "full", app];
    this.guard(() => old.free());
  }

  get isBroken(): boolean {
    return this.broken;
  }

  /** Marks the handle broken and tells the page, once. */
  private markBroken(reason: string): void {
    if (this.broken) return;
    this.broken = true;
    // After the trap has unwound out of the call that panicked.
    queueMicrotask(() => this.events.broken(reason));
  }

  /** Every call goes through here: after a panic (or any trap) no call reaches the wasm again;
   * other errors pass on. */
  private guard<T>(f: (app: App) => T): T {
    if (this.broken) throw new EngineBroken();
    try {
      return f(this.app);
    } catch (e) {
      if (this.broken || e instanceof WebAssembly.RuntimeError) {
        this.markBroken(errorText(e));
        throw new EngineBroken();
      }
      throw e;
    }
  }

  /** Opens a viewport: WebGPU where the browser offers it (unless `webglOnly`), else WebGL2. */
  private async attachViewport(webglOnly: boolean): Promise<void> {
    const tries: Backend[] = !webglOnly && "gpu" in navigator ? ["webgpu", "webgl"] : ["webgl"];
    let lastError: unknown = null;
    for (const backend of tries) {
      try {
        if (backend === "webgl" && this.flavour === "webgpu") await this.moveToFull();
        // A canvas that held a WebGPU context, or a WebGL2 context now lost, takes no other.
        if (backend === "webgl" && (this.canvas.dataset.context === "webgpu" || this.canvas.dataset.context === "lost")) {
          this.canvas = freshCanvas(this.canvas);
        }
        const vp = await this.wasm.Viewport.create(this.canvas, backend);
        this.canvas.dataset.context = backend;
        this.backend = vp.backend;
        this.guard((app) => app.attach(vp));
        if (backend === "webgl") this.watchContext(this.canvas);
        return;
      } catch (e) {
        // A panic while the viewport was made stops everything, as anywhere else.
        if (e instanceof EngineBroken || this.broken) throw new EngineBroken();
        lastError = e;
        console.info(`${backend} unavailable: ${errorText(e)}`);
        // A failed WebGPU attempt may still have claimed the canvas.
        if (backend === "webgpu") this.canvas.dataset.context = "webgpu";
      }
    }
    throw new Error(`no renderer could start: ${errorText(lastError)}`);
  }

  /** A WebGL2 context is lost with an event on its canvas (a GPU reset, too many contexts): the
   * renderer does not report it, so the event starts the recovery. */
  private watchContext(canvas: HTMLCanvasElement): void {
    canvas.addEventListener(
      "webglcontextlost",
      () => {
        if (canvas !== this.canvas) return;
        canvas.dataset.context = "lost";
        this.glLost = "the WebGL2 context was lost";
        void this.checkDevice();
      },
      { once: true },
    );
  }

  /** If the device is gone, attach a new viewport; after two losses within 10 s, use WebGL2. */
  async checkDevice(): Promise<boolean> {
    if (this.broken || this.recovering) return false;
    let reason: string | undefined | null = this.glLost;
    try {
      reason ??= this.guard((app) => app.device_lost());
    } catch {
      return false;
    }
    if (reason === undefined || reason === null) return false;
    this.glLost = null;
    this.recovering = true;
    try {
      const now = performance.now();
      this.lostAt = [...this.lostAt.filter((t) => now - t < 10_000), now];
      this.guard((app) => app.detach());
      const was = this.flavour;
      await this.attachViewport(this.lostAt.length >= 2);
      this.events.recovered(this.backend, reason, this.flavour !== was);
      return true;
    } catch (e) {
      if (!(e instanceof EngineBroken)) this.events.broken(`the renderer could not be restarted: ${errorText(e)}`);
      return false;
    } finally {
      this.recovering = false;
    }
  }

  /** Draws a frame; a lost device starts the recovery instead. True while a new picture is
   * still being sent to the GPU: draw again next frame. */
  render(): boolean {
    try {
      return this.guard((app) => app.render());
    } catch (e) {
      if (!(e instanceof EngineBroken)) void this.checkDevice();
      return false;
    }
  }

  resize(width: number, height: number, dpr: number): void {
    this.setting("size", (app) => app.resize(width, height, dpr));
  }
  setCamera(zoom: number, panX: number, panY: number): void {
    this.setting("camera", (app) => app.set_camera(zoom, panX, panY));
  }
  toImage(x: number, y: number): [number, number] {
    const p = this.guard((app) => app.to_image(x, y));
    return [p[0], p[1]];
  }
  imagePxPerDevicePx(): number {
    return this.guard((app) => app.image_px_per_device_px());
  }

  // files
  openFile(bytes: Uint8Array): OpenedKind {
    return this.guard((app) => app.open_file(bytes)) as OpenedKind;
  }
  /** Opens a picture the model worker decoded and modelled (see `model/client.ts`). */
  openBuilt(source: Uint8Array, rgba: Uint8Array, width: number, height: number, model: string): void {
    this.guard((app) => app.open_built(source, rgba, width, height, model));
  }
  /** A model the worker built for picture `serial` under these settings and strokes. */
  offerModel(serial: number, params: ModelParams, strokes: string, model: string): void {
    this.guard((app) => app.offer_model(serial, params, strokes, model));
  }
  /** The brush strokes painted over the mask (JSON). */
  maskStrokes(): string {
    return this.guard((app) => app.mask_strokes());
  }
  /** What the model on screen is built from besides the picture: its settings and strokes. */
  modelBasis(): string {
    return JSON.stringify(this.params()) + this.maskStrokes();
  }
  paintMask(add: boolean, radius: number, stroke: number[]): void {
    this.guard((app) => app.paint_mask(add, radius, new Float32Array(stroke)));
  }
  pictureRgba(): Uint8Array {
    return this.guard((app) => app.picture_rgba());
  }
  pictureWidth(): number {
    return this.guard((app) => app.picture_width());
  }
  pictureHeight(): number {
    return this.guard((app) => app.picture_height());
  }
  rigJson(): string {
    return this.guard((app) => app.rig_json());
  }
  /** The box around the character at rest, [x0, y0, x1, y1] (empty without one). */
  characterBox(): number[] {
    return Array.from(this.guard((app) => app.character_box()));
  }
  poseJson(): string {
    return this.guard((app) => app.pose_json());
  }

  // settings
  params(): ModelParams {
    return this.guard((app) => app.params()) as ModelParams;
  }
  setDensity(d: number): void {
    this.guard((app) => app.set_density(d));
  }
  setTolerance(t: number): void {
    this.guard((app) => app.set_tolerance(t));
  }
  setMask(mode: MaskMode): void {
    this.guard((app) => app.set_mask(mode));
  }
  colourAt(x: number, y: number): [number, number, number] | null {
    const c = this.guard((app) => app.colour_at(x, y));
    return c ? [c[0], c[1], c[2]] : null;
  }
  setView(view: ViewOptions): void {
    this.setting("view", (app) => app.set_view(view));
  }
  setPreserveArea(on: boolean): void {
    this.guard((app) => app.set_preserve_area(on));
  }
  setMode(mode: "rig" | "pose"): void {
    this.setting("mode", (app) => app.set_mode(mode));
  }

  // reading
  summary(): Summary {
    return this.guard((app) => app.summary()) as Summary;
  }
  stats(): ModelStats {
    return this.guard((app) => app.stats()) as ModelStats;
  }
  timings(): Timings {
    return this.guard((app) => app.timings()) as Timings;
  }
  jointAt(x: number, y: number, radius: number): number {
    return this.guard((app) => app.joint_at(x, y, radius));
  }
  boneAt(x: number, y: number, radius: number): number {
    return this.guard((app) => app.bone_at(x, y, radius));
  }
  /** Every chain of bones with its role and where to write its name. */
  parts(): Part[] {
    return this.guard((app) => app.parts()) as Part[];
  }
  /** The chain of the bone under an image point, or null. */
  chainAt(x: number, y: number, radius: number): Part | null {
    return this.guard((app) => app.chain_at(x, y, radius)) as Part | null;
  }
  /** Gives a chain a role ("" for none): one undo step. */
  setChainRole(joints: number[], role: Role | ""): void {
    this.guard((app) => app.set_chain_role(new Uint32Array(joints), role));
  }
  /** For the browser tests: a real Rust panic inside the handle (only in the tests' build). */
  panicForTest(): void {
    this.guard((app) => {
      const hook = (app as unknown as { panic_for_test?: () => void }).panic_for_test;
      if (!hook) throw new Error("this build has no test panic");
      hook.call(app);
    });
  }
  /** The joints shown now, in image pixels. */
  joints(): [number, number][] {
    const flat = this.guard((app) => app.joints());
    const out: [number, number][] = [];
    for (let i = 0; i + 1 < flat.length; i += 2) out.push([flat[i], flat[i + 1]]);
    return out;
  }
  /** An image point in CSS pixels from the canvas's top-left corner. */
  toCss(p: [number, number]): [number, number] {
    const origin = this.toImage(0, 0);
    const k = this.imagePxPerDevicePx();
    const dpr = window.devicePixelRatio || 1;
    return [(p[0] - origin[0]) / k / dpr, (p[1] - origin[1]) / k / dpr];
  }
  selected(): number {
    return this.guard((app) => app.selected());
  }
  select(joint: number): void {
    this.guard((app) => app.select(joint));
  }

  // undo
  undo(): boolean {
    return this.guard((app) => app.undo());
  }
  redo(): boolean {
    return this.guard((app) => app.redo());
  }

  // rigging
  autoRig(): void {
    this.guard((app) => app.auto_rig());
  }
  clearRig(): void {
    this.guard((app) => app.clear_rig());
  }
  addJoint(x: number, y: number, snap: number): number {
    return this.guard((app) => app.add_joint(x, y, snap));
  }
  dragRestJoint(j: number, x: number, y: number, snap: number): void {
    this.guard((app) => app.drag_rest_joint(j, x, y, snap));
  }
  commitRigDrag(): void {
    this.guard((app) => app.commit_rig_drag());
  }
  addBone(a: number, b: number): void {
    this.guard((app) => app.add_bone(a, b));
  }
  connect(a: [number, number], b: [number, number], radius: number): void {
    this.guard((app) => app.connect(a[0], a[1], b[0], b[1], radius));
  }
  deleteJoint(j: number): void {
    this.guard((app) => app.delete_joint(j));
  }
  deleteBone(b: number): void {
    this.guard((app) => app.delete_bone(b));
  }

  // posing
  beginPose(): void {
    this.guard((app) => app.begin_pose());
  }
  dragJoint(j: number, x: number, y: number, keepLength: boolean): void {
    this.guard((app) => app.drag_joint(j, x, y, keepLength));
  }
  sketchPreview(stroke: number[], snap: number): void {
    this.guard((app) => app.sketch_preview(new Float32Array(stroke), snap));
  }
  commitPose(kind: "drag" | "sketch"): void {
    this.guard((app) => app.commit_pose(kind));
  }
  cancelGesture(): void {
    this.guard((app) => app.cancel_gesture());
  }
  resetPose(): void {
    this.guard((app) => app.reset_pose());
  }

  // depth and fine tuning
  bringToFront(x: number, y: number): void {
    this.guard((app) => app.bring_to_front(x, y));
  }
  tuneDrag(from: [number, number], to: [number, number], radius: number, commit: boolean): void {
    this.guard((app) => app.tune_drag(from[0], from[1], to[0], to[1], radius, commit));
  }
  tuneCurve(curve: number[], commit: boolean): void {
    this.guard((app) => app.tune_curve(new Float32Array(curve), commit));
  }

  // the timeline
  keysJson(): string {
    return this.guard((app) => app.keys_json());
  }

  /** Retargets a tracked motion (track.json and its bones) onto the character: keys at `fps`. */
  applyMotion(track: string, bones: string, fps: number, follow: Follow): void {
    this.guard((app) => app.apply_motion(track, bones, fps, follow));
  }

  /** Opens a sequence to capture motion from (one GIF, or several images in order). */
  openCapture(files: Uint8Array[]): CaptureHandle {
    const raw = this.guard(() => new this.wasm.Capture(files));
    return new CaptureHandle((f) => this.guard(() => f(raw)));
  }

  /** Keeps a motion-capture (BVH) file in the project; returns its description (JSON). */
  openMotion(name: string, bytes: Uint8Array): string {
    return this.guard((app) => app.open_motion(name, bytes));
  }
  /** A motion file described for the Motion panel (JSON, `web::motions::Info`). */
  motionInfo(name: string): string {
    return this.guard((app) => app.motion_info(name));
  }
  /** Puts a motion file on the character with the panel's choices (JSON, `Choices`); returns
   * JSON `{summary, resting}`. */
  applyMotionFile(name: string, choices: string): string {
    return this.guard((app) => app.apply_motion_file(name, choices));
  }

  /** Puts a built-in motion on the character; returns the parts it had nothing for. */
  applyLibraryMotion(name: string, follow: Follow): string {
    return this.guard((app) => app.apply_library_motion(name, follow));
  }
  goTo(frame: number): void {
    this.guard((app) => app.go_to(frame));
  }
  setKey(): void {
    this.guard((app) => app.set_key());
  }
  deleteKey(frame: number): void {
    this.guard((app) => app.delete_key(frame));
  }
  moveKey(from: number, to: number, copy: boolean): void {
    this.guard((app) => app.move_key(from, to, copy));
  }
  setEase(frame: number, ease: Ease): void {
    this.guard((app) => app.set_ease(frame, ease));
  }
  setTimeline(fps: number, length: number, playback: Playback): void {
    this.guard((app) => app.set_timeline(fps, length, playback));
  }
  setOnion(count: number): void {
    this.setting("onion", (app) => app.set_onion(count));
  }

  // the project
  openSample(): void {
    this.guard((app) => app.open_sample());
  }
  projectFile(): string {
    return this.guard((app) => app.project_file());
  }
  projectState(): string {
    return this.guard((app) => app.project_state());
  }
  pictureFile(): Uint8Array | undefined {
    return this.guard((app) => app.picture_file());
  }
  pictureSerial(): number {
    return this.guard((app) => app.picture_serial());
  }
  restore(state: string, picture: Uint8Array | null): void {
    this.guard((app) => app.restore(state, picture ?? undefined));
  }

  // export
  /** Starts an export with `settings` (`ExportSettings`, as the Export panel holds them). */
  exportBegin(kind: ExportKind, settings: ExportSettings): void {
    this.guard((app) => app.export_begin(kind, settings));
  }
  /** What to tell the user about the project just opened (one from a newer skelanim). */
  projectNote(): string | undefined {
    return this.guard((app) => app.project_note());
  }
  exportSettings(): ExportSettings {
    return this.guard((app) => app.export_settings()) as ExportSettings;
  }
  setExportSettings(settings: ExportSettings): void {
    this.guard((app) => app.set_export_settings(settings));
  }
  /** The timeline's frames in playback order (a ping-pong there and back). */
  playOrder(): number[] {
    return Array.from(this.guard((app) => app.play_order()));
  }
  exportStep(): number {
    return this.guard((app) => app.export_step());
  }
  exportFile(): Uint8Array | undefined {
    return this.guard((app) => app.export_file());
  }
  exportAtlas(): string | undefined {
    return this.guard((app) => app.export_atlas());
  }
  exportFrame(k: number): Uint8Array {
    const f = this.guard((app) => app.export_frame(k));
    if (!f) throw new Error(`frame ${k} was not rendered`);
    return f;
  }
  exportEnd(): void {
    this.guard((app) => app.export_end());
  }
}

/** A sequence opened to capture motion from. It shares the wasm instance with the document, so
 * every call on it goes through the engine's guard: a panic in either stops both. */
export class CaptureHandle {
  constructor(private readonly guard: <T>(f: (c: Capture) => T) => T) {}
  width(): number {
    return this.guard((c) => c.width());
  }
  height(): number {
    return this.guard((c) => c.height());
  }
  frameCount(): number {
    return this.guard((c) => c.frame_count());
  }
  fps(): number {
    return this.guard((c) => c.fps());
  }
  frame(i: number): Uint8Array | undefined {
    return this.guard((c) => c.frame(i));
  }
  mask(i: number): Uint8Array | undefined {
    return this.guard((c) => c.mask(i));
  }
  setBackground(kind: string, tolerance: number): void {
    this.guard((c) => c.set_background(kind, tolerance));
  }
  backgroundKind(): string {
    return this.guard((c) => c.background_kind());
  }
  characterBox(i: number): Float32Array {
    return this.guard((c) => c.character_box(i));
  }
  guide(): Float32Array {
    return this.guard((c) => c.guide());
  }
  checkInit(init: string): void {
    this.guard((c) => c.check_init(init));
  }
  /** Frees the sequence; nothing to do once the instance is broken. */
  free(): void {
    try {
      this.guard((c) => c.free());
    } catch {
      // A broken instance keeps its memory until the reload.
    }
  }
}
