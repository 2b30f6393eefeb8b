// The picture panel: mesh density, and a background the user can fix — automatic, alpha, a
// drawing on paper, or a colour key picked with the eyedropper — with its tolerance, and the mask
// brush and eraser with their size. Each change re-meshes at once, off the page's thread.
import type { MaskMode, ModelParams } from "../engine";
import type { Store } from "../store";
import { byId } from "./dom";

export interface MeshActions {
  params(): ModelParams | null;
  setDensity(d: number): void;
  setTolerance(t: number): void;
  setMask(m: MaskMode): void;
  pickColour(): void;
  /** Picks the mask brush (`add`) or the eraser. */
  pickBrush(add: boolean): void;
}

/** Runs `f` at most once per animation frame with the latest value. */
function perFrame(f: () => void): () => void {
  let queued = false;
  return () => {
    if (queued) return;
    queued = true;
    requestAnimationFrame(() => {
      queued = false;
      f();
    });
  };
}

export function meshPanel(store: Store, act: MeshActions): void {
  const density = byId<HTMLInputElement>("density");
  const densityValue = byId<HTMLOutputElement>("density-value");
  const tolerance = byId<HTMLInputElement>("tolerance");
  const toleranceValue = byId<HTMLOutputElement>("tolerance-value");
  const mode = byId<HTMLSelectElement>("mask-mode");
  const swatch = byId<HTMLElement>("key-swatch");
  density.addEventListener("input", () => {
    densityValue.textContent = `${density.value} px`;
  });
  density.addEventListener("input", perFrame(() => act.setDensity(Number(density.value))));
  tolerance.addEventListener("input", () => {
    toleranceValue.textContent = tolerance.value;
  });
  tolerance.addEventListener("input", perFrame(() => act.setTolerance(Number(tolerance.value))));
  mode.addEventListener("change", () => {
    const m: MaskMode =
      mode.value === "alpha"
        ? { mode: "alpha" }
        : mode.value === "key"
          ? { mode: "key", colour: null }
          : mode.value === "paper"
            ? { mode: "paper" }
            : { mode: "auto" };
    act.setMask(m);
  });
  byId("pick-key").addEventListener("click", act.pickColour);
  const brush = byId<HTMLButtonElement>("tool-brush");
  const eraser = byId<HTMLButtonElement>("tool-eraser");
  const size = byId<HTMLInputElement>("brush-size");
  const sizeValue = byId<HTMLOutputElement>("brush-size-value");
  brush.addEventListener("click", () => act.pickBrush(true));
  eraser.addEventListener("click", () => act.pickBrush(false));
  size.addEventListener("input", () => store.set({ brushRadius: Number(size.value) / 2 }));
  store.subscribe((s) => {
    brush.setAttribute("aria-pressed", String(s.tool === "brush"));
    eraser.setAttribute("aria-pressed", String(s.tool === "eraser"));
    sizeValue.textContent = `${Math.round(s.brushRadius * 2)} px`;
    const p = act.params();
    // While a change is being built the document still has the settings before it: the
    // controls keep what the user set.
    if (p && s.busy === null) {
      mode.value = p.mask.mode;
      density.value = String(p.density);
      densityValue.textContent = `${p.density} px`;
      tolerance.value = String(p.tolerance);
      toleranceValue.textContent = String(p.tolerance);
    }
    const c = s.stats?.key_colour;
    swatch.style.background = c ? `rgb(${c[0]}, ${c[1]}, ${c[2]})` : "repeating-conic-gradient(#ccc 0 25%, #fff 0 50%) 50% / 8px 8px";
    swatch.title = c ? `Keyed out: rgb(${c.join(", ")})` : "The background comes from the picture's transparency";
  });
}
