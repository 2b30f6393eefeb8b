// Motion capture (§4): Capture motion… opens an animated GIF (or several images) over the stage.
// The user marks each joint with a rectangle on the first frame — drag to draw one, drag inside
// to move it, drag its corner to resize, Shift-drag from one to another for a bone — or starts
// from the character's rig (Joints from rig). Track runs in a worker with a progress bar and
// Cancel; the tracked skeleton is drawn over every frame, coloured by confidence, and frames
// where a joint is unsure are marked on the strip. Dragging a tracked joint corrects it and
// tracking resumes from that frame. Apply to character retargets the motion onto the rig as keys.
// The built-in motions (walk, run, jump, wave) are applied from the Motion panel in one click.
// The gestures are the capture tool's states (`capture/tools`); this panel opens and closes the
// capture, runs the tracker, forwards the pointer and draws.
import { drawScene, drawStrip, fitPicture } from "../capture/draw";
import { rectsFromRig, withoutRect, type Bone } from "../capture/rects";
import { CaptureTool, type CaptureContext, type CaptureDoc, type CapturePointer } from "../capture/tools";
import type { TrackReply, TrackRequest } from "../capture/worker";
import type { CaptureHandle, Engine } from "../engine";
import type { Store } from "../store";
import { byId, errorText, watchdogMs } from "./dom";
import { follow } from "./motions";
import type { BackdropSeen } from "../api/BackdropSeen";
import type { Track } from "../api/Track";

/** What the figure mode took the backdrop to be, as the hint says it (§4.1). */
const BACKDROP_SAID: Record<BackdropSeen, string> = {
  plain: " against a plain backdrop, subtracted",
  still: " against a still backdrop (the frames' median), subtracted",
  unknown: " against a moving backdrop, not subtracted",
};

export interface CaptureActions {
  engine(): Engine | null;
  /** The motion went onto the character: refresh the page. */
  applied(what: string): void;
}

const MAX_FILE_BYTES = 64 * 1024 * 1024;
/** A tracking worker silent this long (ms) is taken for dead: it posts every 150 ms of work, and
 * decoding the largest sequence accepted and reading its backdrop take some seconds. */
const SILENT_MS = watchdogMs(60_000);


export function capturePanel(store: Store, act: CaptureActions): { isOpen(): boolean } {
  const layer = byId<HTMLElement>("capture");
  const canvas = byId<HTMLCanvasElement>("capture-canvas");
  const strip = byId<HTMLCanvasElement>("capture-strip");
  const slider = byId<HTMLInputElement>("capture-frame");
  const label = byId<HTMLElement>("capture-frame-label");
  const hint = byId<HTMLElement>("capture-hint");
  const bg = byId<HTMLSelectElement>("capture-bg");
  const tolerance = byId<HTMLInputElement>("capture-tolerance");
  const showMask = byId<HTMLInputElement>("capture-mask");
  const showGuide = byId<HTMLInputElement>("capture-guide");
  const mode = byId<HTMLSelectElement>("capture-mode");
  const radius = byId<HTMLInputElement>("capture-radius");
  const trackButton = byId<HTMLButtonElement>("capture-track");
  const applyButton = byId<HTMLButtonElement>("capture-apply");
  const progress = byId<HTMLProgressElement>("capture-progress");
  const cancel = byId<HTMLButtonElement>("capture-cancel");

  let cap: CaptureHandle | null = null;
  let files: Uint8Array[] = [];
  const doc: CaptureDoc = { rects: [], bones: [], track: null, frame: 0, selected: -1 };
  const tool = new CaptureTool();
  let worker: Worker | null = null;
  let guide: number[] = [];
  const pictures = new Map<string, HTMLCanvasElement>();

  const say = (text: string, error = false) => {
    hint.textContent = text;
    hint.classList.toggle("error", error);
  };
  const call = <T>(f: () => T): T | undefined => {
    try {
      return f();
    } catch (err) {
      say(errorText(err), true);
      return undefined;
    }
  };
  const size = (): [number, number] => call(() => (cap ? [cap.width(), cap.height()] : undefined)) ?? [1, 1];
  const count = () => call(() => cap?.frameCount()) ?? 0;

  // ---- where things are on screen ----
  const fit = () => fitPicture(canvas.clientWidth, canvas.clientHeight, ...size());
  const toImage = (e: PointerEvent): [number, number] => {
    const r = canvas.getBoundingClientRect();
    const { scale, ox, oy } = fit();
    return [(e.clientX - r.left - ox) / scale, (e.clientY - r.top - oy) / scale];
  };
  const clampToPicture = ([x, y]: [number, number]): [number, number] => {
    const [w, h] = size();
    return [Math.min(Math.max(x, 0), w - 1), Math.min(Math.max(y, 0), h - 1)];
  };

  /** Frame `f` (darkened outside its mask if asked) as a canvas of the picture's own size. */
  const picture = (f: number): HTMLCanvasElement | null => {
    const key = `${f}:${showMask.checked ? `${bg.value}:${tolerance.value}` : ""}`;
    const hit = pictures.get(key);
    if (hit) return hit;
    const rgba = call(() => cap?.frame(f));
    if (!rgba) return null;
    const [w, h] = size();
    const data = new Uint8ClampedArray(rgba);
    if (showMask.checked) {
      const mask = call(() => cap?.mask(f));
      if (mask) {
        for (let i = 0; i < w * h; i++) {
          if (mask[i] === 0) {
            for (let c = 0; c < 3; c++) data[4 * i + c] = data[4 * i + c] * 0.25;
          }
        }
      }
    }
    const c = document.createElement("canvas");
    c.width = w;
    c.height = h;
    c.getContext("2d")?.putImageData(new ImageData(data, w, h), 0, 0);
    if (pictures.size > 64) pictures.clear();
    pictures.set(key, c);
    return c;
  };

  const tracked = () => (doc.track && doc.track.frames[doc.frame] ? doc.track.frames[doc.frame] : null);
  const editingRects = () => !doc.track;

  // ---- drawing ----
  const draw = () => {
    if (!cap) return;
    const t = tracked();
    drawScene(canvas, {
      picture: picture(doc.frame),
      size: size(),
      guide: showGuide.checked && doc.frame === 0 ? guide : [],
      tracked: t,
      rects: editingRects() ? doc.rects : null,
      bones: doc.bones,
      selected: doc.selected,
      preview: tool.preview(),
    });
    const frames = Array.from({ length: count() }, (_, f) => doc.track?.frames[f]);
    strip.dataset.unsure = drawStrip(strip, frames, doc.frame).join(",");
    label.textContent = `Frame ${doc.frame + 1} / ${count()}${t ? "" : doc.track ? " · not tracked" : ""}`;
    const busy = worker !== null;
    trackButton.disabled = busy || doc.rects.length === 0;
    applyButton.disabled = busy || !doc.track || doc.track.frames.length < count();
    layer.dataset.rects = String(doc.rects.length);
    layer.dataset.rectList = JSON.stringify(doc.rects);
    layer.dataset.bones = String(doc.bones.length);
    layer.dataset.tracked = String(doc.track?.frames.length ?? 0);
    layer.dataset.joints = JSON.stringify(t?.joints ?? []);
    layer.dataset.busy = busy ? "1" : "0";
  };

  const show = (f: number) => {
    doc.frame = Math.min(Math.max(0, f), Math.max(0, count() - 1));
    slider.value = String(doc.frame);
    draw();
  };

  // ---- opening and closing ----
  const resume = byId<HTMLButtonElement>("capture-resume");
  /** Back to the character. The capture (its rectangles, bones and track) is kept until another
   * sequence is opened, so Back to the capture finds it as it was. */
  const hide = () => {
    if (worker) {
      finish();
      say("Tracking was cancelled when the capture was closed. The rectangles are kept.");
    }
    layer.hidden = true;
    resume.hidden = cap === null;
    document.body.dataset.capture = "closed";
  };
  const reveal = () => {
    if (!cap) return;
    layer.hidden = false;
    resume.hidden = true;
    document.body.dataset.capture = "open";
    draw();
  };

  const open = async (list: File[]) => {
    const e = act.engine();
    if (!e || list.length === 0) return;
    const big = list.find((f) => f.size > MAX_FILE_BYTES);
    if (big) {
      store.set({ message: `“${big.name}” is too large to capture from (over 64 MB). Your work is kept.` });
      return;
    }
    const bytes = await Promise.all(list.map(async (f) => new Uint8Array(await f.arrayBuffer())));
    let opened: CaptureHandle;
    try {
      opened = e.openCapture(bytes);
    } catch (err) {
      store.set({ message: `Could not capture motion from “${list[0].name}”: ${errorText(err)}. Your work is kept.` });
      return;
    }
    worker?.terminate();
    worker = null;
    cap?.free();
    cap = opened;
    files = bytes;
    doc.rects = [];
    doc.bones = [];
    doc.track = null;
    doc.selected = -1;
    tool.cancel();
    pictures.clear();
    slider.max = String(Math.max(0, count() - 1));
    reveal();
    bg.value = call(() => cap?.backgroundKind()) ?? "median";
    byId("capture-title").textContent = list.length === 1 ? list[0].name : `${list.length} images`;
    refreshBackground();
    show(0);
    say(
      "Mark every joint on the first frame: drag to draw a rectangle around it (or press Joints from rig), " +
        "Shift-drag from one rectangle to another to join them with a bone, then press Track.",
    );
  };

  const refreshBackground = () => {
    if (!cap) return;
    call(() => cap?.setBackground(bg.value, Number(tolerance.value)));
    guide = Array.from(call(() => cap?.guide()) ?? []);
    pictures.clear();
    draw();
  };

  // ---- rectangles and bones ----
  const removeRect = (k: number) => {
    ({ rects: doc.rects, bones: doc.bones } = withoutRect(doc.rects, doc.bones, k));
    doc.selected = -1;
    doc.track = null;
  };

  /** One rectangle per joint of the character's rig, its rest shape fitted onto the first
   * frame's figure, joined by the rig's bones. */
  const fromRig = () => {
    const e = act.engine();
    if (!e || !cap) return;
    let rig: { joints: [number, number][]; bones: Bone[] };
    try {
      rig = JSON.parse(e.rigJson()) as typeof rig;
    } catch (err) {
      say(`The character has no rig to take joints from: ${errorText(err)}`, true);
      return;
    }
    const box = Array.from(call(() => cap?.characterBox(0)) ?? []);
    let own: number[] = [];
    try {
      own = e.characterBox();
    } catch {
      // Fitted by the joints' own box instead.
    }
    doc.rects = rectsFromRig(rig.joints, own, box, size());
    doc.bones = rig.bones.map(([a, b]) => [a, b] as Bone);
    doc.track = null;
    doc.selected = -1;
    show(0);
    say(`${doc.rects.length} rectangles from the rig: drag each onto its joint in the first frame, then press Track.`);
  };

  // ---- tracking in the worker ----
  /** When the worker was last heard from; one silent for `SILENT_MS` is taken for dead. */
  let heard = 0;
  window.setInterval(() => {
    if (!worker || performance.now() - heard < SILENT_MS) return;
    finish();
    say("The tracker stopped answering and was stopped. The rectangles are kept: press Track to try again.", true);
  }, 1000);
  const finish = () => {
    worker?.terminate();
    worker = null;
    progress.hidden = true;
    cancel.hidden = true;
    draw();
  };

  const run = (from: number, joints: [number, number][]) => {
    if (!cap || worker) return;
    const init = JSON.stringify({ rects: doc.rects, bones: doc.bones });
    if (from === 0) {
      try {
        cap.checkInit(init);
      } catch (err) {
        say(`Cannot track yet: ${errorText(err)}`, true);
        return;
      }
    }
    const request: TrackRequest = {
      files,
      init,
      mode: mode.value === "paper" ? "paper" : mode.value === "figure" ? "figure" : "robust",
      radius: Math.round(Number(radius.value)),
      from,
      joints: joints.flat(),
      track: from > 0 && doc.track ? JSON.stringify({ frames: doc.track.frames.slice(0, from) }) : "",
      flavour: act.engine()?.flavour ?? "full",
    };
    worker = new Worker(new URL("../capture/worker.ts", import.meta.url), { type: "module" });
    progress.hidden = false;
    cancel.hidden = false;
    progress.value = from / Math.max(1, count());
    say(from === 0 ? "Tracking…" : `Tracking again from frame ${from + 1}…`);
    const t0 = performance.now();
    heard = t0;
    worker.onmessage = (ev: MessageEvent<TrackReply>) => {
      heard = performance.now();
      const m = ev.data;
      if ("progress" in m) {
        progress.value = m.progress;
      } else if ("done" in m) {
        doc.track = JSON.parse(m.done) as Track;
        finish();
        const unsure = strip.dataset.unsure ? strip.dataset.unsure.split(",").length : 0;
        const secs = ((performance.now() - t0) / 1000).toFixed(1);
        const backdrop = doc.track.backdrop ? BACKDROP_SAID[doc.track.backdrop] : "";
        say(
          `Tracked ${doc.track.frames.length} frames in ${secs} s${backdrop}` +
            (unsure > 0 ? `; ${unsure} are marked red where a joint is unsure — drag a joint there to correct it.` : ".") +
            " Then press Apply to character.",
        );
      } else {
        finish();
        say(`Tracking stopped: ${m.error}`, true);
      }
    };
    worker.onerror = (ev) => {
      finish();
      say(`Tracking stopped: ${ev.message || "the tracker failed"}. The rectangles are kept.`, true);
    };
    worker.postMessage(request);
    draw();
  };

  // ---- pointer ----
  for (const type of ["pointerdown", "pointermove", "pointerup", "wheel", "contextmenu", "dblclick"]) {
    // The character's tools underneath must not see the capture's gestures.
    layer.addEventListener(type, (e) => e.stopPropagation());
  }
  const context: CaptureContext = {
    doc,
    scale: () => fit().scale,
    show,
    say,
    retrack: (from, joints) => run(from, joints),
  };
  const at = (e: PointerEvent, clamp: boolean): CapturePointer => {
    const [x, y] = clamp ? clampToPicture(toImage(e)) : toImage(e);
    return { x, y, shift: e.shiftKey };
  };
  canvas.addEventListener("pointerdown", (e) => {
    if (!cap || worker || e.button !== 0) return;
    if (!tool.down(at(e, false), context)) return;
    canvas.setPointerCapture(e.pointerId);
    draw();
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!tool.busy() || !cap) return;
    tool.move(at(e, true), context);
    draw();
  });
  canvas.addEventListener("pointerup", (e) => {
    if (!tool.busy() || !cap) return;
    tool.up(at(e, true), context);
    draw();
  });
  canvas.addEventListener("pointercancel", () => {
    tool.cancel();
    draw();
  });

  // ---- controls ----
  const picker = byId<HTMLInputElement>("capture-file");
  picker.addEventListener("change", () => {
    const list = Array.from(picker.files ?? []).sort((a, b) => a.name.localeCompare(b.name, undefined, { numeric: true }));
    picker.value = "";
    void open(list);
  });
  slider.addEventListener("input", () => show(Number(slider.value)));
  bg.addEventListener("change", refreshBackground);
  tolerance.addEventListener("change", refreshBackground);
  showMask.addEventListener("change", () => draw());
  showGuide.addEventListener("change", () => draw());
  byId("capture-from-rig").addEventListener("click", fromRig);
  byId("capture-clear").addEventListener("click", () => {
    doc.rects = [];
    doc.bones = [];
    doc.track = null;
    doc.selected = -1;
    show(0);
    say("Cleared. Drag to draw a rectangle around each joint on the first frame.");
  });
  trackButton.addEventListener("click", () => {
    doc.track = null;
    show(0);
    run(0, []);
  });
  cancel.addEventListener("click", () => {
    finish();
    say("Tracking cancelled. The rectangles, and any frames tracked before, are kept.");
  });
  applyButton.addEventListener("click", () => {
    const e = act.engine();
    if (!e || !cap || !doc.track) return;
    try {
      e.applyMotion(JSON.stringify(doc.track), JSON.stringify(doc.bones), cap.fps(), follow());
    } catch (err) {
      say(`Cannot put this motion on the character: ${errorText(err)}`, true);
      return;
    }
    const n = doc.track.frames.length;
    hide();
    act.applied(`The captured motion is on the character: ${n} keys. Press Play (Space) to see it.`);
  });
  byId("capture-close").addEventListener("click", hide);
  resume.addEventListener("click", reveal);
  window.addEventListener(
    "keydown",
    (e) => {
      if (layer.hidden) return;
      const k = e.key.toLowerCase();
      if ((k === "delete" || k === "backspace") && doc.selected >= 0 && editingRects() && !worker) {
        e.preventDefault();
        removeRect(doc.selected);
        draw();
      } else if (k === "arrowleft" || k === ",") {
        show(doc.frame - 1);
      } else if (k === "arrowright" || k === ".") {
        show(doc.frame + 1);
      } else if (k === "escape") {
        tool.cancel();
        draw();
      } else {
        return;
      }
      e.stopPropagation();
    },
    true,
  );
  new ResizeObserver(() => draw()).observe(canvas);

  return { isOpen: () => !layer.hidden };
}
