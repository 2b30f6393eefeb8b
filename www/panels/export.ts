// Export (§3.5): the timeline as a GIF, an animated PNG, a sprite sheet with its atlas, PNG frames
// in a zip or a video (MP4 or WebM), at a chosen size over transparency or a colour, played as
// the timeline plays (loop, ping-pong, once). The settings belong to the document (saved with
// the project, read by `skelanim animate`): every input of the panel with a `data-setting`
// names the field it holds, so an option is added in its encoder and in the panel's markup.
// The work is done a frame at a time between animation frames, so the page keeps drawing; a
// progress bar shows how far it is and Cancel stops it.
import type { Engine, ExportKind, ExportSettings } from "../engine";
import type { Store } from "../store";
import { encodeVideo, videoPlan, type VideoFormat } from "../video";
import { byId, download as save, errorText } from "./dom";

/** Lets the browser draw and handle input (and resolve GPU readbacks) before the next step. */
const yieldToPage = () => new Promise<void>((resolve) => setTimeout(resolve, 0));

type Field = HTMLInputElement | HTMLSelectElement;

/** The value at a dotted `path` of `settings`. */
function get(settings: ExportSettings, path: string): unknown {
  return path.split(".").reduce<unknown>((v, k) => (v && typeof v === "object" ? (v as Record<string, unknown>)[k] : undefined), settings);
}

/** `settings` with `value` at a dotted `path` (the objects on the way are the settings' own). */
function set(settings: ExportSettings, path: string, value: unknown): void {
  const keys = path.split(".");
  let o = settings as Record<string, unknown>;
  for (const k of keys.slice(0, -1)) {
    if (!o[k] || typeof o[k] !== "object") o[k] = {};
    o = o[k] as Record<string, unknown>;
  }
  o[keys[keys.length - 1]] = value;
}

function readField(f: Field): unknown {
  if (f instanceof HTMLInputElement && f.type === "checkbox") return f.checked;
  if (f instanceof HTMLInputElement && f.type === "number") return Math.round(Number(f.value));
  return f.value;
}

function showField(f: Field, value: unknown, all: boolean): void {
  if (value === undefined || (!all && document.activeElement === f)) return;
  if (f instanceof HTMLInputElement && f.type === "checkbox") f.checked = Boolean(value);
  else f.value = String(value);
}

const FILES: Record<Exclude<ExportKind, "pixels">, { name: string; type: string; what: string }> = {
  gif: { name: "animation.gif", type: "image/gif", what: "the GIF" },
  apng: { name: "animation.png", type: "image/png", what: "the animated PNG" },
  sheet: { name: "sheet.png", type: "image/png", what: "the sprite sheet and its atlas" },
  frames: { name: "frames.zip", type: "application/zip", what: "the PNG frames" },
};

/** The panel; `changed` tells the page the document changed (its summary, the autosave). */
export function exportPanel(store: Store, engine: () => Engine | null, changed: () => void): void {
  const panel = byId<HTMLElement>("export-panel");
  const fields = Array.from(panel.querySelectorAll<Field>("[data-setting]"));
  const transparent = byId<HTMLInputElement>("export-transparent");
  const colour = byId<HTMLInputElement>("export-colour");
  const progress = byId<HTMLElement>("export-progress");
  const bar = byId<HTMLProgressElement>("export-bar");
  const video = byId<HTMLButtonElement>("export-video");
  const buttons = Array.from(panel.querySelectorAll<HTMLButtonElement>("[data-export]"));
  // Whether this browser can make video at all, found once; the button says so if it cannot.
  let videoOk = true;
  void videoPlan("mp4", 512, 512).then((p) => {
    videoOk = p !== null;
    if (!p) {
      video.textContent = "Video: not in this browser";
      video.title = "This browser has neither WebCodecs nor MediaRecorder for video";
      video.disabled = true;
    } else {
      video.title = `Download a video: MP4 (H.264) ${p.format === "mp4" ? "can be made here" : "cannot be made in this browser, so WebM"}, or WebM as the options say (over the colour, or white when transparent is ticked)`;
    }
  });
  let cancelled = false;
  let running = false;

  /** The document's settings with the panel's fields laid over them. */
  const read = (e: Engine): ExportSettings => {
    const s = e.exportSettings();
    for (const f of fields) set(s, f.dataset.setting ?? "", readField(f));
    return s;
  };
  /** The fields show the document's settings (the one being typed in only when `all`). */
  const show = (e: Engine, all = false) => {
    const s = e.exportSettings();
    for (const f of fields) showField(f, get(s, f.dataset.setting ?? ""), all);
    colour.disabled = transparent.checked;
  };
  // A change is kept with the document at once (the autosave takes it); a refused one is said
  // and the fields go back to what the document holds.
  const edited = () => {
    const e = engine();
    if (!e) return;
    try {
      e.setExportSettings(read(e));
      changed();
    } catch (err) {
      store.set({ message: `Export settings: ${errorText(err)}. The last good ones are kept.` });
    }
    show(e, true);
  };
  for (const f of fields) f.addEventListener("change", edited);

  const run = async (kind: ExportKind | "video") => {
    const e = engine();
    if (!e || running) return;
    running = true;
    cancelled = false;
    buttons.forEach((b) => (b.disabled = true));
    progress.hidden = false;
    bar.value = 0;
    const t0 = performance.now();
    try {
      e.setExportSettings(read(e));
      const settings = e.exportSettings();
      if (kind === "video") {
        // Video frames have even sides (the codecs store colour at half resolution) and no alpha.
        settings.width = Math.max(2, settings.width - (settings.width % 2));
        settings.height = Math.max(2, settings.height - (settings.height % 2));
        if (settings.transparent) [settings.transparent, settings.colour] = [false, "#ffffff"];
      }
      e.exportBegin(kind === "video" ? "pixels" : kind, settings);
      const share = kind === "video" ? 0.5 : 1;
      let p = 0;
      while (p < 1) {
        if (cancelled) {
          store.set({ message: "Export cancelled." });
          return;
        }
        // A few steps at a time, then the page gets its turn — at once when a step only waited
        // for the GPU, since a browser hands back mapped buffers between tasks.
        const slice = performance.now();
        let before;
        do {
          before = p;
          p = e.exportStep();
        } while (p < 1 && p !== before && performance.now() - slice < 30);
        bar.value = p * share;
        await yieldToPage();
      }
      if (kind === "video") {
        const asked = settings.video.format as VideoFormat;
        const plan = await videoPlan(asked, settings.width, settings.height);
        if (!plan) throw new Error("this browser cannot make video");
        const hex = settings.colour.replace("#", "");
        const bg = [0, 2, 4].map((i) => parseInt(hex.slice(i, i + 2), 16) || 0) as [number, number, number];
        const file = await encodeVideo(
          {
            order: e.playOrder(),
            width: settings.width,
            height: settings.height,
            fps: store.state.summary?.timeline.fps ?? 12,
            frame: (k) => e.exportFrame(k),
            background: bg,
            cancelled: () => cancelled,
            progress: (q) => (bar.value = 0.5 + 0.5 * q),
          },
          plan,
        );
        if (!file) {
          store.set({ message: "Export cancelled." });
          return;
        }
        save(`animation.${plan.format}`, file, `video/${plan.format}`);
        const ms = performance.now() - t0;
        document.body.dataset.exportMs = ms.toFixed(0);
        document.body.dataset.videoMade = plan.format;
        const how = `${plan.format === "mp4" ? "MP4, H.264" : `WebM, ${plan.codec?.toUpperCase() ?? "MediaRecorder"}`}`;
        const instead = asked !== plan.format ? " — this browser cannot encode MP4, so it is WebM" : "";
        store.set({ message: null, hint: `Exported the video (${how}${instead}) in ${(ms / 1000).toFixed(1)} s.` });
        return;
      }
      const file = e.exportFile();
      if (!file) throw new Error("the export produced no file");
      const out = FILES[kind as Exclude<ExportKind, "pixels">];
      save(out.name, file, out.type);
      if (kind === "sheet") save("sheet.json", e.exportAtlas() ?? "{}", "application/json");
      const ms = performance.now() - t0;
      document.body.dataset.exportMs = ms.toFixed(0);
      store.set({ message: null, hint: `Exported ${out.what} in ${(ms / 1000).toFixed(1)} s.` });
    } catch (err) {
      store.set({ message: `Could not export: ${errorText(err)}. Your work is kept.` });
    } finally {
      try {
        e.exportEnd();
      } catch {
        // The handle is gone; nothing to free.
      }
      running = false;
      progress.hidden = true;
      buttons.forEach((b) => (b.disabled = !(store.state.summary?.rigged ?? false)));
      video.disabled ||= !videoOk;
    }
  };
  for (const b of buttons) b.addEventListener("click", () => void run(b.dataset.export as ExportKind | "video"));
  byId("export-cancel").addEventListener("click", () => (cancelled = true));
  let revision = -1;
  store.subscribe((s) => {
    if (!running) buttons.forEach((b) => (b.disabled = !(s.summary?.rigged ?? false)));
    if (!videoOk) video.disabled = true;
    // A project opened or an undo: the fields show the document's settings.
    const e = engine();
    if (e && s.summary && s.summary.revision !== revision) {
      revision = s.summary.revision;
      show(e);
    }
  });
}
