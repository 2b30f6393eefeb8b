// Export (§3.5): the timeline as a looping GIF, a sprite sheet with its atlas, PNG frames in a
// zip or a WebM video, at a chosen size over transparency or a colour. The work is done a frame at a time between
// animation frames, so the page keeps drawing; a progress bar shows how far it is and Cancel
// stops it.
import type { Engine } from "../engine";
import type { Store } from "../store";
import { encodeWebM, videoPath } from "../video";
import { byId, download as save, errorText } from "./dom";

/** Lets the browser draw and handle input (and resolve GPU readbacks) before the next step. */
const yieldToPage = () => new Promise<void>((resolve) => setTimeout(resolve, 0));

export function exportPanel(store: Store, engine: () => Engine | null): void {
  const width = byId<HTMLInputElement>("export-width");
  const height = byId<HTMLInputElement>("export-height");
  const transparent = byId<HTMLInputElement>("export-transparent");
  const colour = byId<HTMLInputElement>("export-colour");
  const progress = byId<HTMLElement>("export-progress");
  const bar = byId<HTMLProgressElement>("export-bar");
  const video = byId<HTMLButtonElement>("export-video");
  const buttons = [byId<HTMLButtonElement>("export-gif"), byId<HTMLButtonElement>("export-sheet"), byId<HTMLButtonElement>("export-frames"), video];
  // Whether this browser can make video at all, found once; the button says so if it cannot.
  let videoOk = true;
  void videoPath(512, 512).then((p) => {
    videoOk = p !== null;
    if (!videoOk) {
      video.textContent = "Video: not in this browser";
      video.title = "This browser has neither WebCodecs nor MediaRecorder for WebM video";
      video.disabled = true;
    } else {
      video.title = `Download a WebM video (${p === "webcodecs" ? "WebCodecs" : "MediaRecorder, in real time"}; over the colour, or white when transparent is ticked)`;
    }
  });
  let cancelled = false;
  let running = false;

  const background = (): [number, number, number] | null => {
    if (transparent.checked) return null;
    const hex = colour.value.replace("#", "");
    return [0, 2, 4].map((i) => parseInt(hex.slice(i, i + 2), 16) || 0) as [number, number, number];
  };

  const run = async (kind: "gif" | "sheet" | "frames" | "video") => {
    const e = engine();
    if (!e || running) return;
    running = true;
    cancelled = false;
    buttons.forEach((b) => (b.disabled = true));
    progress.hidden = false;
    bar.value = 0;
    const t0 = performance.now();
    try {
      let [w, h] = [Math.round(Number(width.value)), Math.round(Number(height.value))];
      // Video frames have even sides (VP8/VP9 store colour at half resolution) and no alpha.
      if (kind === "video") [w, h] = [Math.max(2, w - (w % 2)), Math.max(2, h - (h % 2))];
      const bg = background() ?? (kind === "video" ? ([255, 255, 255] as [number, number, number]) : null);
      e.exportBegin(kind === "video" ? "pixels" : kind, w, h, bg);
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
        const path = await videoPath(w, h);
        if (!path) throw new Error("this browser cannot make WebM video");
        const fps = store.state.summary?.timeline.fps ?? 12;
        const count = store.state.summary?.timeline.length ?? 0;
        const file = await encodeWebM(
          {
            count,
            width: w,
            height: h,
            fps,
            frame: (k) => e.exportFrame(k),
            background: bg ?? [255, 255, 255],
            cancelled: () => cancelled,
            progress: (q) => (bar.value = 0.5 + 0.5 * q),
          },
          path,
        );
        if (!file) {
          store.set({ message: "Export cancelled." });
          return;
        }
        save("animation.webm", file, "video/webm");
        const ms = performance.now() - t0;
        document.body.dataset.exportMs = ms.toFixed(0);
        store.set({ message: null, hint: `Exported the video (${path === "webcodecs" ? "WebCodecs" : "MediaRecorder"}) in ${(ms / 1000).toFixed(1)} s.` });
        return;
      }
      const file = e.exportFile();
      if (!file) throw new Error("the export produced no file");
      if (kind === "gif") {
        save("animation.gif", file, "image/gif");
      } else if (kind === "frames") {
        save("frames.zip", file, "application/zip");
      } else {
        save("sheet.png", file, "image/png");
        save("sheet.json", e.exportAtlas() ?? "{}", "application/json");
      }
      const ms = performance.now() - t0;
      document.body.dataset.exportMs = ms.toFixed(0);
      const what = { gif: "the GIF", sheet: "the sprite sheet and its atlas", frames: "the PNG frames" }[kind];
      store.set({ message: null, hint: `Exported ${what} in ${(ms / 1000).toFixed(1)} s.` });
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
  buttons[0].addEventListener("click", () => void run("gif"));
  buttons[1].addEventListener("click", () => void run("sheet"));
  buttons[2].addEventListener("click", () => void run("frames"));
  video.addEventListener("click", () => void run("video"));
  byId("export-cancel").addEventListener("click", () => (cancelled = true));
  transparent.addEventListener("change", () => (colour.disabled = transparent.checked));
  colour.disabled = transparent.checked;
  store.subscribe((s) => {
    if (!running) buttons.forEach((b) => (b.disabled = !(s.summary?.rigged ?? false)));
    if (!videoOk) video.disabled = true;
  });
}
