// The page: starts the engine (WebGPU, else WebGL2), builds the panels and tools, and keeps them
// in step with the document: every edit ends in `changed()`, which reads the document's summary
// into the store and asks for a frame. Keyboard shortcuts for every tool and for undo live here.
import { Autosave } from "./autosave";
import { Engine, EngineBroken, type EngineEvents } from "./engine";
import { bannerPanel, showBanner } from "./panels/banner";
import { SavesPanel } from "./panels/saves";
import { capturePanel } from "./panels/capture";
import { motionPanel } from "./panels/motions";
import { byId, errorText, watchdogMs } from "./panels/dom";
import { exportPanel } from "./panels/export";
import { files } from "./panels/files";
import { meshPanel } from "./panels/mesh";
import { statusPanel } from "./panels/status";
import { timelinePanel, type Playback } from "./panels/timeline";
import { toolbar } from "./panels/toolbar";
import { viewPanel } from "./panels/view";
import { Input } from "./input";
import { Modelling, Superseded, type Remesh } from "./model/client";
import { keepOffline, keepWasm } from "./offline";
import { SketchLayer } from "./sketch-layer";
import { defaultView, Store, type ToolId } from "./store";
import { tool, tools } from "./tools";
import { chosenPart, roleNames } from "./tools/parts";
import { partsPanel } from "./panels/parts";
import type { ToolContext } from "./tools/tool";
import type { MaskMode, ModelParams } from "./engine";
import type { MaskStroke } from "./api/MaskStroke";

const store = new Store({
  tool: "pose",
  view: defaultView,
  zoom: 1,
  pan: [0, 0],
  dragRadius: 30,
  brushRadius: 6,
  busy: null,
  hint: "",
  message: null,
  summary: null,
  stats: null,
  label: "Sample character",
  backend: "",
});

const stage = byId<HTMLElement>("stage");
let engine: Engine | null = null;
const layer = new SketchLayer(byId<HTMLCanvasElement>("sketch"), () => engine);

let frameQueued = false;
let firstFrame = false;
function redraw(): void {
  if (frameQueued || !engine) return;
  frameQueued = true;
  requestAnimationFrame(() => {
    frameQueued = false;
    if (engine?.render()) redraw();
    else if (!firstFrame && document.body.dataset.ready === "1") {
      // The first frame with everything drawn (scripts/start-bench.mjs reads it).
      firstFrame = true;
      performance.mark("skelanim-first-frame");
    }
    showParts();
  });
}

let partsShown = false;

/** While the Parts tool is on, every chain's name is written on it (the layer is the tool's). */
function showParts(): void {
  if (store.state.tool !== "parts" || !engine) {
    if (partsShown) layer.clear();
    partsShown = false;
    return;
  }
  const e = engine;
  attempt(() => layer.parts(e.parts(), e.joints(), chosenPart()?.joints ?? null, roleNames));
  partsShown = true;
}

/** Runs an engine call; its error becomes the message line and the work stays. */
function attempt(f: () => void, prefix = ""): boolean {
  try {
    f();
    return true;
  } catch (e) {
    if (!(e instanceof EngineBroken)) store.set({ message: `${prefix}${errorText(e)}` });
    return false;
  }
}

function hintFor(id: ToolId): string {
  const s = store.state.summary;
  const t = tool(id);
  if (t.mode === "pose" && !s?.rigged) {
    return (s?.joints ?? 0) > 0
      ? "Join the joints with bones (Bone, B) before posing — or press Auto rig."
      : "No rig yet: press Auto rig, or place joints (J) on the red and blue dots and join them (B).";
  }
  const base = ctx ? t.hint(ctx) : "";
  // What to try next, once the basics are done.
  if ((id === "pose" || id === "sketch") && s?.posed) {
    if (s.overlaps > 0) return `${base} Parts now overlap: Depth (D) picks which is in front.`;
    if (s.preserve_area) return `${base} Untick “Keep the area” to see the area change under squash and stretch.`;
  }
  return base;
}

/** The document changed: read its summary, refresh the hint and draw. */
function changed(): void {
  if (!engine) return;
  try {
    store.set({ summary: engine.summary(), stats: engine.stats() });
    store.set({ hint: hintFor(store.state.tool) });
  } catch (e) {
    if (!(e instanceof EngineBroken)) store.set({ message: errorText(e) });
  }
  document.body.dataset.revision = String(store.state.summary?.revision ?? 0);
  autosave?.schedule();
  redraw();
}

let ctx: ToolContext | null = null;
const modelling = new Modelling(() => engine, watchdogMs(60_000));

/** Re-meshes off the page's thread (see `model/client.ts`); a refusal becomes the message line
 * (prefixed), and the work stays. */
function remesh(
  kind: Remesh["kind"],
  target: Remesh["target"],
  apply: Remesh["apply"],
  prefix: string,
  settled: () => void = () => {},
): void {
  store.set({ busy: "Building the mesh…" });
  modelling.remesh({
    kind,
    target,
    apply,
    done: (err) => {
      if (!modelling.busy) store.set({ busy: null });
      settled();
      if (err instanceof Superseded || err instanceof EngineBroken) return;
      store.set({ message: err ? `${prefix}${errorText(err)}` : null });
      changed();
    },
  });
}

/** A settings change to re-mesh with: the document's settings with `patch`, its strokes. */
function withParams(patch: Partial<ModelParams>): Remesh["target"] {
  return (e) => ({ params: { ...e.params(), ...patch }, strokes: e.maskStrokes() });
}

function setMask(m: MaskMode): void {
  remesh("mask", withParams({ mask: m }), (e) => e.setMask(m), "Cannot find the character that way: ");
}

function paintMask(add: boolean, radius: number, points: [number, number][], settled: () => void): void {
  const pts = points.map(([x, y]) => [Math.fround(x), Math.fround(y)] as [number, number]);
  remesh(
    "stroke",
    (e) => {
      const strokes = JSON.parse(e.maskStrokes()) as MaskStroke[];
      strokes.push({ add, radius: Math.fround(radius), points: pts });
      return { params: e.params(), strokes: JSON.stringify(strokes) };
    },
    (e) => e.paintMask(add, radius, pts.flat()),
    add ? "Cannot add that to the mask: " : "Cannot erase that from the mask: ",
    settled,
  );
}

/** Opens a picture file: decoded and modelled in the worker (the page keeps drawing), then
 * entered; the sync call where there is no worker. A newer picture supersedes it. */
async function openPicture(name: string, bytes: Uint8Array): Promise<boolean> {
  const e = engine;
  if (!e) return false;
  store.set({ busy: `Opening ${name}…`, message: null });
  try {
    const opened = await modelling.open(bytes);
    if (opened) {
      try {
        e.openBuilt(bytes, opened.rgba, opened.width, opened.height, opened.model);
        modelling.holds(e.pictureSerial());
      } catch (err) {
        modelling.holds(-1);
        throw err;
      }
    } else {
      e.openFile(bytes);
    }
    store.set({ busy: null });
    return true;
  } catch (err) {
    if (err instanceof Superseded) return false;
    store.set({ busy: null });
    if (!(err instanceof EngineBroken)) store.set({ message: `Could not open “${name}”: ${errorText(err)}. Your work is kept.` });
    changed();
    return false;
  }
}

/** A picture rather than a project or a JSON file: anything that does not start with `{`. */
function isPicture(bytes: Uint8Array): boolean {
  for (const b of bytes) {
    if (b === 0x7b) return false;
    if (![0x20, 0x09, 0x0a, 0x0d].includes(b)) return true;
  }
  return true;
}

function pick(id: ToolId): void {
  if (!engine) return;
  const t = tool(id);
  input?.cancelActive();
  attempt(() => engine?.setMode(t.mode));
  store.set({ tool: id, message: null });
  store.set({ hint: hintFor(id) });
  redraw();
}

function camera(): void {
  const [px, py] = store.state.pan;
  attempt(() => engine?.setCamera(store.state.zoom, px, py));
  redraw();
}

function sizeCanvases(): [number, number, number] {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(stage.clientWidth * dpr));
  const h = Math.max(1, Math.round(stage.clientHeight * dpr));
  const view = byId<HTMLCanvasElement>("view");
  view.width = w;
  view.height = h;
  layer.resize(w, h);
  return [w, h, dpr];
}

let input: Input | null = null;
let playback: Playback | null = null;
let autosave: Autosave | null = null;
let capture: { isOpen(): boolean } | null = null;
let motions: { opened(name: string): void } | null = null;

function keyboard(): void {
  window.addEventListener("keydown", (e) => {
    // Text fields and menus keep their keys; after a checkbox or slider the shortcuts still work.
    const target = e.target;
    const typing =
      (target instanceof HTMLInputElement && ["text", "number", "search"].includes(target.type)) ||
      target instanceof HTMLSelectElement ||
      target instanceof HTMLTextAreaElement;
    // While capturing motion the capture layer has the keys.
    if (typing || !engine || capture?.isOpen()) return;
    const k = e.key.toLowerCase();
    const mod = e.ctrlKey || e.metaKey;
    if (mod && k === "z") {
      e.preventDefault();
      attempt(() => (e.shiftKey ? engine?.redo() : engine?.undo()));
      changed();
      return;
    }
    if (mod && k === "y") {
      e.preventDefault();
      attempt(() => engine?.redo());
      changed();
      return;
    }
    if (mod) return;
    if (k === "escape") {
      input?.cancelActive();
      return;
    }
    if (k === "delete" || k === "backspace") {
      // The selected joint goes, with its bones.
      if (store.state.tool === "joint") {
        const j = engine.selected();
        if (j >= 0) attempt(() => engine?.deleteJoint(j));
        changed();
      }
      return;
    }
    if (k === "a") {
      autoRig();
      return;
    }
    if (k === "r") {
      resetPose();
      return;
    }
    if (k === " ") {
      e.preventDefault();
      playback?.toggle();
      return;
    }
    if (k === "," || k === ".") {
      playback?.step(k === "," ? -1 : 1);
      return;
    }
    if (k === "k") {
      attempt(() => engine?.setKey());
      changed();
      return;
    }
    if (k === "0") {
      store.set({ zoom: 1, pan: [0, 0] });
      camera();
      return;
    }
    const t = tools.find((t) => t.key === k);
    if (t) pick(t.id);
  });
}

function autoRig(): void {
  if (attempt(() => engine?.autoRig())) {
    store.set({ message: null });
    pick("pose");
  }
  changed();
}

function resetPose(): void {
  attempt(() => engine?.resetPose());
  changed();
}

/** What the page does when the engine stops after a panic, or has replaced its renderer. */
function engineEvents(): EngineEvents {
  return {
    broken: (reason) => {
      console.error(`skelanim stopped: ${reason}`);
      showBanner(
        "skelanim hit an internal error and stopped, so that it cannot damage your work. " +
          "Your work as last saved is kept in this browser: reload the page to go on from it.",
      );
    },
    recovered: (backend, reason, moved) => {
      console.info(`renderer restarted on ${backend} after: ${reason}`);
      store.set({ backend, message: null });
      if (moved) {
        changed();
        store.set({ hint: `The GPU stopped answering, so skelanim now draws with ${backend}. Your work is kept; undo starts again from here.` });
        void keepWasm().catch(() => undefined);
      }
      document.body.dataset.renderer = backend;
      document.body.dataset.recoveries = String(Number(document.body.dataset.recoveries ?? "0") + 1);
      const [w2, h2, d2] = sizeCanvases();
      engine?.resize(w2, h2, d2);
      redraw();
    },
  };
}

/** Opens a file chosen or dropped: a picture in the model worker, anything else by its kind. */
/** A BVH motion-capture file, by its name or its first word. */
function isMotionFile(name: string, bytes: Uint8Array): boolean {
  if (name.toLowerCase().endsWith(".bvh")) return true;
  const head = new TextDecoder().decode(bytes.subarray(0, 64)).trimStart();
  return head.startsWith("HIERARCHY");
}

async function openDropped(e: Engine, name: string, bytes: Uint8Array): Promise<void> {
  if (isMotionFile(name, bytes)) {
    if (attempt(() => e.openMotion(name, bytes), `Could not open the motion “${name}”: `)) {
      changed();
      motions?.opened(name);
    } else {
      store.set({ message: `${store.state.message ?? ""}. Your work is kept.` });
    }
    return;
  }
  if (isPicture(bytes)) {
    const restarts = modelling.restarts;
    if (await openPicture(name, bytes)) {
      store.set({ label: name, zoom: 1, pan: [0, 0] });
      camera();
      pick("joint");
      changed();
      if (modelling.restarts > restarts) {
        store.set({ message: `The picture worker had stopped answering and was restarted: “${name}” is open.` });
      }
    }
    return;
  }
  let kind = "";
  if (attempt(() => (kind = e.openFile(bytes)), `Could not open “${name}”: `)) {
    store.set({ message: null });
    if (kind === "project") {
      store.set({ label: name, zoom: 1, pan: [0, 0] });
      camera();
      pick("pose");
      changed();
      const note = e.projectNote();
      store.set({ hint: `Opened the project ${name}: the picture, its rig and its keys.${note ? ` ${note}` : ""}` });
    } else if (kind === "picture") {
      store.set({ label: name, zoom: 1, pan: [0, 0] });
      camera();
      pick("joint");
      changed();
    } else {
      pick("pose");
      changed();
      store.set({
        hint:
          kind === "rig"
            ? `Opened the rig from ${name}: drag a joint or sketch a limb to pose.`
            : kind === "keys"
              ? `Opened the keys from ${name}: press Play (Space) to see them move.`
              : `Opened the pose from ${name}.`,
      });
    }
  } else {
    store.set({ message: `${store.state.message ?? ""}. Your work is kept.` });
    changed();
  }
}

/** Brings the last session back as it was. A save that cannot be restored is kept aside (never
 * written over) and said so apart from the message line; the next older one is tried. */
async function restoreSession(e: Engine): Promise<void> {
  const saves = new SavesPanel({ forget: (key) => autosave?.forget(key) ?? Promise.resolve() });
  autosave = new Autosave(e, () => store.state.label, {
    fail: (m) => saves.problem(m),
    saved: (at, recovered) => saves.saved(at, recovered),
  });
  try {
    const restored = await autosave.restore((s) => {
      try {
        e.restore(s.state, s.picture);
        return null;
      } catch (err) {
        return errorText(err);
      }
    });
    if (restored.open) {
      store.set({ label: restored.open.label || "Restored work", message: null });
      document.body.dataset.restored = "1";
    }
    saves.show(restored.aside, restored.open);
  } catch (err) {
    saves.problem(`Your work cannot be saved in this browser (${errorText(err)}). Save project downloads it instead.`);
  }
  // What is on screen now is what is stored (or the sample): nothing to write until it changes.
  autosave.markSaved();
  void navigator.storage?.persist?.().catch(() => false);
}

async function main(): Promise<void> {
  bannerPanel();
  const [w, h, dpr] = sizeCanvases();
  engine = await Engine.start(byId<HTMLCanvasElement>("view"), engineEvents());
  const e = engine;
  e.resize(w, h, dpr);
  ctx = {
    engine: e,
    store,
    layer,
    changed,
    redraw: () => {
      // The area readout follows a preview too: squash and stretch is shown live.
      attempt(() => store.set({ summary: e.summary() }));
      redraw();
    },
    fail: (err) => {
      if (!(err instanceof EngineBroken)) store.set({ message: errorText(err) });
      changed();
    },
    pickRadius: () => 14 * (window.devicePixelRatio || 1) * e.imagePxPerDevicePx(),
    imagePxPerCssPx: () => (window.devicePixelRatio || 1) * e.imagePxPerDevicePx(),
    setMask,
    paintMask,
  };
  store.set({ backend: e.backend });
  document.body.dataset.renderer = e.backend;
  statusPanel(store);
  partsPanel(store, () => engine, changed);
  toolbar(store, {
    pick,
    autoRig,
    undo: () => {
      attempt(() => e.undo());
      changed();
    },
    redo: () => {
      attempt(() => e.redo());
      changed();
    },
    resetPose,
  });
  files(store, stage, {
    open: (name, bytes) => openDropped(e, name, bytes),
    rigJson: () => e.rigJson(),
    poseJson: () => e.poseJson(),
    keysJson: () => e.keysJson(),
    projectFile: () => e.projectFile(),
    fail: (err) => store.set({ message: errorText(err) }),
  });
  meshPanel(store, {
    params: () => {
      try {
        return e.params();
      } catch {
        return null;
      }
    },
    setDensity: (d) => remesh("density", withParams({ density: d }), (en) => en.setDensity(d), `Cannot re-mesh at ${d} px: `),
    setTolerance: (t) => remesh("tolerance", withParams({ tolerance: t }), (en) => en.setTolerance(t), "Cannot key the background: "),
    setMask,
    pickColour: () => pick("eyedropper"),
    pickBrush: (add) => pick(add ? "brush" : "eraser"),
  });
  viewPanel(
    store,
    (v) => {
      attempt(() => e.setView(v));
      redraw();
    },
    (on) => {
      attempt(() => e.setPreserveArea(on));
      changed();
    },
  );
  const timelineCall = (f: () => void) => {
    attempt(f);
    changed();
  };
  playback = timelinePanel(store, {
    goTo: (f) => timelineCall(() => e.goTo(f)),
    setKey: () => timelineCall(() => e.setKey()),
    deleteKey: (f) => timelineCall(() => e.deleteKey(f)),
    moveKey: (a, b, copy) => timelineCall(() => e.moveKey(a, b, copy)),
    setEase: (f, ease) => timelineCall(() => e.setEase(f, ease)),
    setTimeline: (fps, n, playback) => timelineCall(() => e.setTimeline(fps, n, playback)),
    setOnion: (n) => {
      attempt(() => e.setOnion(n));
      redraw();
    },
  });
  exportPanel(store, () => engine, changed);
  const applied = (hint: string): void => {
    pick("pose");
    changed();
    store.set({ hint, message: null });
  };
  capture = capturePanel(store, { engine: () => engine, applied });
  motions = motionPanel(store, { engine: () => engine, applied });
  byId("open-sample").addEventListener("click", () => {
    if (attempt(() => e.openSample())) {
      store.set({ label: "Sample character", zoom: 1, pan: [0, 0], message: null });
      camera();
      pick("pose");
    }
    changed();
  });
  attempt(() => e.setView(store.state.view));
  await restoreSession(e);
  input = new Input(stage, store, () => engine, () => ctx, camera);
  keyboard();
  new ResizeObserver(() => {
    const [w2, h2, d2] = sizeCanvases();
    attempt(() => e.resize(w2, h2, d2));
    redraw();
  }).observe(stage);
  changed();
  pick("pose");
  if (new URLSearchParams(location.search).has("test")) {
    // The browser tests' window into the page: where joints are on screen, and a way to make
    // the handle panic. Pointer input still goes through the real events.
    Object.assign(window, { skelanim: { engine: e, store, autosave } });
  }
  modelling.warm();
  keepOffline();
  document.body.dataset.ready = "1";
}

main().catch((e) => {
  store.set({ backend: "", message: `skelanim could not start: ${errorText(e)}` });
  byId<HTMLElement>("status").textContent = "";
});
