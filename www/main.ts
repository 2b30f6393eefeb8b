// The page: opens the renderer (WebGPU, else WebGL2 on a fresh canvas), shows the built-in
// character, and wires the file input, drag and drop, the density slider and the view toggles.
import init, { App } from "../pkg/skelanim.js";

/** Pictures larger than this are refused before reading (the decoder also checks pixel size). */
const MAX_FILE_BYTES = 64 * 1024 * 1024;

interface Stats {
  vertices: number;
  triangles: number;
  boundary_loops: number;
  build_ms: number;
  mask_source: string;
  components: number;
}

function byId<T extends HTMLElement>(id: string): T {
  const el = document.getElementById(id);
  if (!el) throw new Error(`the page is missing #${id}`);
  return el as T;
}

const stage = byId<HTMLElement>("stage");
const statusLine = byId<HTMLElement>("status");
const message = byId<HTMLElement>("message");
const rendererBadge = byId<HTMLElement>("renderer");
const density = byId<HTMLInputElement>("density");
const densityValue = byId<HTMLOutputElement>("density-value");
const openFile = byId<HTMLInputElement>("open-file");
const toggles = {
  texture: byId<HTMLInputElement>("show-texture"),
  wireframe: byId<HTMLInputElement>("show-wireframe"),
  silhouette: byId<HTMLInputElement>("show-silhouette"),
  skeleton: byId<HTMLInputElement>("show-skeleton"),
};

function showMessage(text: string | null): void {
  message.hidden = text === null;
  message.textContent = text ?? "";
}

function errorText(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

function sizeCanvas(canvas: HTMLCanvasElement): [number, number, number] {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(1, Math.round(stage.clientWidth * dpr));
  const h = Math.max(1, Math.round(stage.clientHeight * dpr));
  canvas.width = w;
  canvas.height = h;
  return [w, h, dpr];
}

/** A canvas that has held a WebGPU context cannot be given a WebGL2 one: replace it. */
function freshCanvas(old: HTMLCanvasElement): HTMLCanvasElement {
  const c = document.createElement("canvas");
  c.id = old.id;
  c.setAttribute("aria-label", old.getAttribute("aria-label") ?? "");
  old.replaceWith(c);
  return c;
}

async function openRenderer(): Promise<App> {
  let canvas = byId<HTMLCanvasElement>("view");
  if ("gpu" in navigator) {
    sizeCanvas(canvas);
    try {
      return await App.create(canvas, "webgpu");
    } catch (e) {
      console.info(`WebGPU unavailable, using WebGL2: ${errorText(e)}`);
      canvas = freshCanvas(canvas);
    }
  }
  sizeCanvas(canvas);
  return await App.create(canvas, "webgl");
}

function report(app: App, what: string): void {
  const s = app.stats() as Stats;
  const extra = s.components > 1 ? ` · kept the largest of ${s.components} pieces` : "";
  statusLine.textContent =
    `${what}: ${s.vertices} vertices · ${s.triangles} triangles · ` +
    `${s.boundary_loops} boundary loop${s.boundary_loops === 1 ? "" : "s"} · ` +
    `built in ${s.build_ms.toFixed(1)} ms (${s.mask_source})${extra}`;
}

async function main(): Promise<void> {
  await init();
  const app = await openRenderer();
  rendererBadge.textContent = app.backend;
  document.body.dataset.renderer = app.backend;
  let label = "Sample character";
  let frameQueued = false;
  const draw = (): void => {
    if (frameQueued) return;
    frameQueued = true;
    requestAnimationFrame(() => {
      frameQueued = false;
      try {
        app.render();
      } catch (e) {
        showMessage(`Drawing failed: ${errorText(e)}`);
      }
    });
  };
  const resize = (): void => {
    const canvas = byId<HTMLCanvasElement>("view");
    const [w, h, dpr] = sizeCanvas(canvas);
    app.resize(w, h, dpr);
    draw();
  };
  new ResizeObserver(resize).observe(stage);
  resize();
  report(app, label);

  const applyView = (): void => {
    app.set_view({
      texture: toggles.texture.checked,
      wireframe: toggles.wireframe.checked,
      silhouette: toggles.silhouette.checked,
      skeleton: toggles.skeleton.checked,
      backdrop: false,
    });
    draw();
  };
  Object.values(toggles).forEach((t) => t.addEventListener("change", applyView));

  let densityQueued = false;
  density.addEventListener("input", () => {
    densityValue.textContent = `${density.value} px`;
    if (densityQueued) return;
    densityQueued = true;
    // Re-mesh at most once per frame while the slider moves.
    requestAnimationFrame(() => {
      densityQueued = false;
      try {
        app.set_density(Number(density.value));
        showMessage(null);
        report(app, label);
      } catch (e) {
        showMessage(`Cannot re-mesh at ${density.value} px: ${errorText(e)}`);
      }
      draw();
    });
  });

  const open = async (file: File): Promise<void> => {
    if (file.size > MAX_FILE_BYTES) {
      showMessage(`“${file.name}” is too large to open (over 64 MB). The current character is kept.`);
      return;
    }
    statusLine.textContent = `Opening ${file.name}…`;
    try {
      const bytes = new Uint8Array(await file.arrayBuffer());
      app.open_image(bytes);
      label = file.name;
      showMessage(null);
    } catch (e) {
      showMessage(`Could not open “${file.name}”: ${errorText(e)}. The current character is kept.`);
    }
    report(app, label);
    draw();
  };
  openFile.addEventListener("change", () => {
    const file = openFile.files?.[0];
    openFile.value = "";
    if (file) void open(file);
  });
  stage.addEventListener("dragover", (e) => {
    e.preventDefault();
    stage.classList.add("dragging");
  });
  stage.addEventListener("dragleave", () => stage.classList.remove("dragging"));
  stage.addEventListener("drop", (e) => {
    e.preventDefault();
    stage.classList.remove("dragging");
    const file = e.dataTransfer?.files?.[0];
    if (file) void open(file);
  });
  document.body.dataset.ready = "1";
}

main().catch((e) => {
  rendererBadge.textContent = "no renderer";
  showMessage(`skelanim could not start: ${errorText(e)}`);
  statusLine.textContent = "";
});
