// Export (§3.5): the timeline as a looping GIF, a sprite sheet with its atlas or PNG frames in a
// zip, at a chosen size over transparency or a colour. The work is done a frame at a time between
// animation frames, so the page keeps drawing; a progress bar shows how far it is and Cancel
// stops it.
import type { Engine } from "../engine";
import type { Store } from "../store";
import { byId, errorText } from "./dom";

function save(name: string, data: Uint8Array | string, type: string): void {
  const part: BlobPart = typeof data === "string" ? data : new Uint8Array(data);
  const url = URL.createObjectURL(new Blob([part], { type }));
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 30_000);
}

/** Lets the browser draw and handle input (and resolve GPU readbacks) before the next step. */
const yieldToPage = () => new Promise<void>((resolve) => setTimeout(resolve, 0));

export function exportPanel(store: Store, engine: () => Engine | null): void {
  const width = byId<HTMLInputElement>("export-width");
  const height = byId<HTMLInputElement>("export-height");
  const transparent = byId<HTMLInputElement>("export-transparent");
  const colour = byId<HTMLInputElement>("export-colour");
  const progress = byId<HTMLElement>("export-progress");
  const bar = byId<HTMLProgressElement>("export-bar");
  const buttons = [byId<HTMLButtonElement>("export-gif"), byId<HTMLButtonElement>("export-sheet"), byId<HTMLButtonElement>("export-frames")];
  let cancelled = false;
  let running = false;

  const background = (): [number, number, number] | null => {
    if (transparent.checked) return null;
    const hex = colour.value.replace("#", "");
    return [0, 2, 4].map((i) => parseInt(hex.slice(i, i + 2), 16) || 0) as [number, number, number];
  };

  const run = async (kind: "gif" | "sheet" | "frames") => {
    const e = engine();
    if (!e || running) return;
    running = true;
    cancelled = false;
    buttons.forEach((b) => (b.disabled = true));
    progress.hidden = false;
    bar.value = 0;
    const t0 = performance.now();
    try {
      e.exportBegin(kind, Math.round(Number(width.value)), Math.round(Number(height.value)), background());
      let p = 0;
      while (p < 1) {
        if (cancelled) {
          store.set({ message: "Export cancelled." });
          return;
        }
        // A few steps at a time, then the page gets its turn.
        const slice = performance.now();
        do p = e.exportStep();
        while (p < 1 && performance.now() - slice < 30);
        bar.value = p;
        await yieldToPage();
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
    }
  };
  buttons[0].addEventListener("click", () => void run("gif"));
  buttons[1].addEventListener("click", () => void run("sheet"));
  buttons[2].addEventListener("click", () => void run("frames"));
  byId("export-cancel").addEventListener("click", () => (cancelled = true));
  transparent.addEventListener("change", () => (colour.disabled = transparent.checked));
  colour.disabled = transparent.checked;
  store.subscribe((s) => {
    if (!running) buttons.forEach((b) => (b.disabled = !(s.summary?.rigged ?? false)));
  });
}
